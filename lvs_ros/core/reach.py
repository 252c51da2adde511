"""Whether a point seen by both eyes is one the leg can reach: a target must be. No ROS import.

triangulate: a stereo pair of RAW image points (as the tracker finds them, with the lens's
distortion) -> base_link [m]. Each point is undistorted through its camera's K and D
(core.calibration.undistort_points, cv2.undistortPoints: the inverse of
core.tip_prior.project_distorted), its viewing ray taken from that camera's pose at the frame's
joint angles (LegEyeModel.camera_pose, the neck, the tilt and the pans, as the tip prior does)
and the point is the midpoint of the closest points of the two rays (core.baselines.ray_midpoint).
epipolar_distance: how far such a pair is from being one point (each point's distance from
the image of the other's ray), the tracker's stereo row test with the frame's cameras.

LegReach: the set of tip positions the leg reaches with j0..j2 within their URDF limits and the
redundant joint j3 anywhere within its own, and a point's distance from it: once, the forward
kinematics (LegEyeModel.tip_positions) of a joint grid of `step` [rad] over the four limits,
into a scipy cKDTree; a point's distance is that of the nearest grid tip. Its resolution error
is the grid's covering radius (how far a reachable tip can be from the nearest grid tip, so how
much the distance may overstate the true one), measured at construction over random joint
angles within the limits: `resolution` [m] (hoap1 at the default 5 deg: some 7-8 mm, against
decoys 41-82 mm beyond the reach in docs/sweep.md). A margin on the distance must be at least
`resolution` for every reachable point to pass.
"""
from __future__ import annotations

import math

import numpy as np

from .baselines import SIDES, TriangulationError, pixel_ray, ray_midpoint
from .calibration import undistort_points
from .camera import Intrinsics
from .kinematics import LEG_JOINTS, REDUNDANT_JOINT, LegEyeModel

REACH_JOINTS = LEG_JOINTS + (REDUNDANT_JOINT,)
GRID_STEP = math.radians(5.0)   # [rad] between the grid's joint angles


def camera_poses(model: LegEyeModel, q: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """base_link -> optical frame of the (left, right) cameras at the joint angles q (names ->
    rad: the camera chains' joints, the neck's, the tilt's and the pans')."""
    return tuple(model.camera_pose(side, q) for side in SIDES)


def triangulate(poses, intrinsics, uv) -> np.ndarray:
    """base_link point [m] of the raw image points uv = ((u_L, v_L), (u_R, v_R)) [px] of the
    cameras intrinsics = (K_L, K_R) (with their lens distortion) at poses = (T_L, T_R)
    (camera_poses). TriangulationError for (nearly) parallel viewing rays."""
    return ray_midpoint(*(ray for _, ray in _viewing_rays(poses, intrinsics, uv)))


def _viewing_rays(poses, intrinsics, uv) -> list:
    """[((u, v) undistorted [px], (origin, unit direction) in base_link), ...] of each eye's
    raw image point."""
    out = []
    for T, point, K in zip(poses, uv, intrinsics):
        u, v = undistort_points(point, K)[0]
        out.append(((u, v), pixel_ray(T, K, u - K.cx, v - K.cy)))
    return out


def epipolar_distance(poses, intrinsics, uv) -> float:
    """[px] how far a stereo pair of raw image points uv = ((u_L, v_L), (u_R, v_R)) is from
    being one point of the cameras intrinsics = (K_L, K_R) at poses = (T_L, T_R): the larger of
    each undistorted point's distance from the other's epipolar line (the image of the other
    point's viewing ray). 0 for the images of one point; the cameras' own error adds to it."""
    rays = _viewing_rays(poses, intrinsics, uv)
    out = 0.0
    for ((u, v), _), (_, (origin, direction)), T, K in zip(rays, rays[::-1], poses, intrinsics):
        to_camera, K3 = T[:3, :3].T, np.reshape(K.k, (3, 3))
        epipole = K3 @ (to_camera @ (origin - T[:3, 3]))     # the other camera's centre, in this image
        vanishing = K3 @ (to_camera @ direction)             # the other ray's point at infinity
        line = np.cross(epipole, vanishing)
        norm = math.hypot(line[0], line[1])
        if not norm > 0:
            return math.inf
        out = max(out, abs(line @ (u, v, 1.0)) / norm)
    return float(out)


class LegReach:
    """The leg's reachable set (tip positions within the URDF's joint limits, j3 free within
    its own) and the distance of a base_link point from it."""

    def __init__(self, model: LegEyeModel, step: float = GRID_STEP, samples: int = 20000, seed: int = 0):
        if not step > 0:
            raise ValueError(f"grid step {step} rad must be positive")
        self.model = model
        self.limits = np.vstack([model.leg_limits, model.j3_limits])   # (4, 2) [rad], REACH_JOINTS
        axes = [np.linspace(lo, hi, max(2, math.ceil((hi - lo) / step) + 1)) for lo, hi in self.limits]
        self.angles = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 4)
        from scipy.spatial import cKDTree
        self.tree = cKDTree(self.tips(self.angles))
        # the covering radius, measured: reachable tips at random angles, their nearest grid tip
        random = np.random.default_rng(seed).uniform(self.limits[:, 0], self.limits[:, 1], (samples, 4))
        self.resolution = float(self.tree.query(self.tips(random))[0].max())   # [m]

    def tips(self, angles: np.ndarray) -> np.ndarray:
        """Tip positions (n, 3) [m] of joint angles (n, 4) [rad] in REACH_JOINTS order."""
        return self.model.tip_positions(angles[:, :3], angles[:, 3])

    def distance(self, point) -> float:
        """[m] from a base_link point to the nearest grid tip: at most `resolution` more than
        its true distance from the reach (so at most `resolution` for a reachable point)."""
        p = np.asarray(point, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ValueError(f"point {point!r} is not 3 finite coordinates")
        return float(self.tree.query(p)[0])


def reach_check(reach: LegReach, poses, intrinsics: tuple[Intrinsics, Intrinsics], margin: float,
                kind: str = "ring"):
    """One stereo frame's test of a feature (StereoTracker.track's `reach`): a callable taking
    a candidate pair's raw image points ((u_L, v_L), (u_R, v_R)) [px] that returns '' when
    their point, triangulated with the cameras at poses = (T_L, T_R) (camera_poses of the
    frame's joint angles), is within `margin` [m] of the leg's reach, else why not ("a ring at
    (x, y, z) m, d m beyond the leg's reach")."""
    def check(uv) -> str:
        try:
            p = triangulate(poses, intrinsics, uv)
        except TriangulationError as exc:
            return f"a {kind} that cannot be triangulated ({exc})"
        d = reach.distance(p)
        if d <= margin:
            return ""
        x, y, z = (float(c) for c in p)
        return (f"a {kind} at ({x:.3f}, {y:.3f}, {z:.3f}) m, {d:.3f} m beyond the leg's reach "
                f"(target_reach_margin {margin:g} m)")
    return check
