"""Can the cameras see the tip? The fraction of the tip marker that the robot's own links leave
visible to a camera, from the URDF's visuals (what PyBullet renders and a real camera sees).

LVS needs the tip marker in both images: the tracker measures the centroid (or the circle) of
what it sees, so a marker that the shank, the knee or the thigh partly hides is measured off the
tip, and V - V_d then converges to a point that is not the target (docs/sweep.md, j3 = 0 pair 8:
28 % of the marker visible, the tip 53 mm off with the image error at 1.85 px). The test here is
geometric: rays from the camera's optical centre spread evenly over the marker's apparent disc,
each tested against every other visual (box, sphere, cylinder) for a hit before the marker.
The visible fraction is the share of rays that reach the marker.
"""
from __future__ import annotations

import math

import numpy as np

from .kinematics import BASE_LINK, TIP_LINK, Chain, LegEyeModel
from .urdf_model import UrdfError

_EPS = 1e-12

# The share of the tip marker a target must leave in sight of each camera for `lvs sweep` to
# draw it: measured in the graph (docs/tracking.md), the servo converged within 1.0 mm at targets
# with 0.85-1.0 of the marker in sight, 0.7-2.0 mm at 0.55-0.78, and 7-53 mm off at 0.20-0.51.
MIN_VISIBLE = 0.9


def disc_pattern(n: int) -> np.ndarray:
    """n points spread evenly over the unit disc (a sunflower pattern), n x 2."""
    k = np.arange(n) + 0.5
    rho = np.sqrt(k / n)
    theta = k * math.pi * (3.0 - math.sqrt(5.0))
    return np.column_stack([rho * np.cos(theta), rho * np.sin(theta)])


def _sphere_entry(o, d, center, radius):
    """Ray parameter of the first hit of rays o + t d (d unit, rows) with a sphere (inf: none)."""
    oc = center - o
    b = d @ oc
    disc = b * b - (oc @ oc - radius * radius)
    t = np.full(d.shape[0], np.inf)
    ok = disc >= 0.0
    root = np.sqrt(np.where(ok, disc, 0.0))
    near, far = b - root, b + root
    hit = ok & (far > 0.0)
    t[hit] = np.maximum(near[hit], 0.0)
    return t


def _slab(o, d, lo, hi):
    """Entry and exit parameters of rays through the slab lo <= o + t d <= hi (one axis)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - o) / d, (hi - o) / d
    parallel = np.abs(d) < _EPS
    inside = (o >= lo) & (o <= hi)
    t_in = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    t_out = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    return t_in, t_out


def _box_entry(o, d, half):
    t_in, t_out = np.full(d.shape[0], -np.inf), np.full(d.shape[0], np.inf)
    for axis in range(3):
        a, b = _slab(o[axis], d[:, axis], -half[axis], half[axis])
        t_in, t_out = np.maximum(t_in, a), np.minimum(t_out, b)
    hit = (t_in <= t_out) & (t_out > 0.0)
    return np.where(hit, np.maximum(t_in, 0.0), np.inf)


def _cylinder_entry(o, d, radius, half_length):
    """Solid cylinder along the local z axis, centred at the origin."""
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = o[0] * d[:, 0] + o[1] * d[:, 1]
    c = o[0] ** 2 + o[1] ** 2 - radius * radius
    disc = b * b - a * c
    axial = a < _EPS
    root = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        r_in = np.where(axial, np.where(c <= 0.0, -np.inf, np.inf), (-b - root) / a)
        r_out = np.where(axial, np.where(c <= 0.0, np.inf, -np.inf), (-b + root) / a)
    miss = ~axial & (disc < 0.0)
    r_in, r_out = np.where(miss, np.inf, r_in), np.where(miss, -np.inf, r_out)
    z_in, z_out = _slab(o[2], d[:, 2], -half_length, half_length)
    t_in, t_out = np.maximum(r_in, z_in), np.minimum(r_out, z_out)
    hit = (t_in <= t_out) & (t_out > 0.0)
    return np.where(hit, np.maximum(t_in, 0.0), np.inf)


class TipVisibility:
    """The tip marker's visible fraction in each camera, for given joint angles."""

    def __init__(self, model: LegEyeModel, rays: int = 256, marker_link: str = TIP_LINK):
        robot = model.robot
        self.model = model
        markers = [v for v in robot.visuals if v.link == marker_link]
        if len(markers) != 1 or markers[0].shape != "sphere":
            raise UrdfError(f"{robot.path}: the tip marker {marker_link!r} must have one sphere visual")
        self.marker = markers[0]
        self.marker_radius = float(self.marker.size[0])
        meshes = [v.link for v in robot.visuals if v.shape == "mesh"]
        if meshes:
            raise UrdfError(f"{robot.path}: mesh visuals ({', '.join(meshes)}) are not supported by "
                            "the occlusion test; use boxes, spheres and cylinders")
        self.occluders = [v for v in robot.visuals if v.link != marker_link]
        links = {v.link for v in robot.visuals}
        self.chains = {link: Chain(robot.chain(BASE_LINK, link)) for link in links}
        self.pattern = disc_pattern(rays)

    def link_pose(self, link: str, q: dict[str, float]) -> np.ndarray:
        return self.chains[link].forward(q)

    def fraction(self, q: dict[str, float], side: str) -> float:
        """Share of the tip marker's apparent disc that the camera `side` sees, 0..1, for the
        joint angles q (names -> rad; leg, j3, camera and neck joints). The field of view is
        not tested here."""
        poses = self._poses(q)
        center = (poses[self.marker.link] @ self.marker.origin)[:3, 3]
        return self._sphere_fraction(poses, self.model.camera_pose(side, q)[:3, 3], center,
                                     self.marker_radius, self.occluders)

    def sphere_fraction(self, q: dict[str, float], side: str, center, radius: float) -> float:
        """Share of a sphere outside the robot (e.g. a bead of the target ring) that the
        camera `side` sees past every robot visual, the tip marker included."""
        poses = self._poses(q)
        return self._sphere_fraction(poses, self.model.camera_pose(side, q)[:3, 3],
                                     np.asarray(center, float), float(radius),
                                     self.occluders + [self.marker])

    def _poses(self, q):
        return {link: self.link_pose(link, q) for link in self.chains}

    def _sphere_fraction(self, poses, o, center, radius, occluders) -> float:
        axis = center - o
        dist = float(np.linalg.norm(axis))
        if dist <= radius:
            return 0.0
        axis /= dist
        e1 = np.cross(axis, [0.0, 0.0, 1.0])
        if np.linalg.norm(e1) < 1e-6:
            e1 = np.cross(axis, [1.0, 0.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(axis, e1)
        spread = 0.999 * radius / math.sqrt(dist * dist - radius ** 2)
        d = axis + spread * (self.pattern[:, :1] * e1 + self.pattern[:, 1:] * e2)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        t_sphere = _sphere_entry(o, d, center, radius)
        blocked = np.zeros(d.shape[0], dtype=bool)
        for v in occluders:
            T = poses[v.link] @ v.origin
            R, p = T[:3, :3], T[:3, 3]
            if v.shape == "sphere":
                t = _sphere_entry(o, d, p, v.size[0])
            else:
                lo, ld = R.T @ (o - p), d @ R        # the rays in the shape's frame
                if v.shape == "box":
                    t = _box_entry(lo, ld, 0.5 * np.asarray(v.size))
                else:
                    t = _cylinder_entry(lo, ld, v.size[0], 0.5 * v.size[1])
            blocked |= t < t_sphere
        reach = np.isfinite(t_sphere)
        return float(np.count_nonzero(reach & ~blocked) / max(1, np.count_nonzero(reach)))

    def fractions(self, j, j3: float, camera_q: dict[str, float]) -> tuple[float, float]:
        """(left, right) visible fractions for leg angles j = (j0, j1, j2) [rad], j3 [rad] and
        the camera and neck joints camera_q (names -> rad)."""
        q = dict(camera_q)
        q.update(self.model.leg_angles(j, j3))
        return self.fraction(q, "left"), self.fraction(q, "right")
