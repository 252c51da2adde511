"""Where the joint angles and the URDF put the tip marker in each eye: a prior for the tracker
(core.stereo_tracking.StereoTracker.track's `priors`), never the image point itself. No ROS
import.

The tip marker's centre (forward kinematics of the leg chain) is projected into each camera's
optical frame (the camera chains, with the pans, the tilt and the neck) through its K and, when
the camera reports one, its lens distortion D (cv2.projectPoints; the fisheye model's for
equidistant), so that the prior lies where the raw image shows the marker. The model is
approximate (encoder offsets, an uncalibrated head): only a prior with a search radius.
"""
from __future__ import annotations

import functools
import math

import numpy as np

from .camera import Intrinsics, project
from .history import StampedHistory
from .kinematics import TIP_LINK, LegEyeModel
from .reach import camera_poses

SIDES = ("left", "right")


def prior_joints(model: LegEyeModel) -> tuple[str, ...]:
    """The movable joints the prior reads: those of the leg chain and of both camera chains,
    each once, in chain order."""
    names: list[str] = []
    for chain in (model.leg, model.cameras["left"], model.cameras["right"]):
        names += [j.name for j in chain.joints if j.movable and j.name not in names]
    return tuple(names)


def project_distorted(T_base_optical: np.ndarray, K: Intrinsics, point) -> tuple[float, float] | None:
    """Pixel (u, v) of a base_link point in the raw image of camera K (with K.d applied);
    None when the point is not in front of the camera."""
    if not K.distorted:
        u, v, _ = project(T_base_optical, K, point)
        return None if math.isnan(u) else (u, v)
    pc = np.linalg.solve(T_base_optical, np.append(np.asarray(point, dtype=float), 1.0))[:3]
    if not pc[2] > 0:
        return None
    import cv2
    Km = np.array(K.k, dtype=float).reshape(3, 3)
    d = np.asarray(K.d, dtype=float)
    zero = np.zeros(3)
    if K.distortion_model == "equidistant":
        uv, _ = cv2.fisheye.projectPoints(pc.reshape(1, 1, 3), zero, zero, Km, d)
    else:
        uv, _ = cv2.projectPoints(pc.reshape(1, 3), zero, zero, Km, d)
    u, v = (float(x) for x in uv.reshape(2))
    return u, v


def angles_error(model: LegEyeModel, q: dict[str, float]) -> str:
    """Why the joint angles q (names -> rad) give no prior ('' when they do): a joint of
    prior_joints missing or not finite."""
    missing = [n for n in prior_joints(model) if n not in q]
    if missing:
        return f"no angle of {', '.join(missing)}"
    bad = [n for n in prior_joints(model) if not math.isfinite(float(q[n]))]
    if bad:
        return f"the angle of {', '.join(bad)} is not finite"
    return ""


class EyesAt:
    """The two cameras and the tip marker at one joint state q (names -> rad, every joint of
    prior_joints): each eye's camera pose (base_link -> its optical frame) and the tip's centre
    in base_link, each computed once, when first read, for everything that reads them in a
    stereo frame (the tip prior, the reach check; q itself: the target's camera moves)."""

    def __init__(self, model: LegEyeModel, q: dict[str, float]):
        self.model, self.q = model, q

    @functools.cached_property
    def poses(self) -> tuple[np.ndarray, np.ndarray]:
        """(T_L, T_R): base_link -> each eye's optical frame (reach.camera_poses)."""
        return camera_poses(self.model, self.q)

    @functools.cached_property
    def tip(self) -> np.ndarray:
        """The tip marker's centre in base_link [m] (forward kinematics of the leg chain)."""
        return self.model.leg.forward(self.q)[:3, 3]

    def image_points(self, left: Intrinsics,
                     right: Intrinsics) -> tuple[tuple[tuple[float, float], tuple[float, float]] | None, str]:
        """tip_image_points for these angles."""
        why = angles_error(self.model, self.q)
        if why:
            return None, why
        points = []
        for side, T, K in zip(SIDES, self.poses, (left, right)):
            uv = project_distorted(T, K, self.tip)
            if uv is None or not all(math.isfinite(x) for x in uv):
                return None, f"the tip is not in front of the {side} camera"
            points.append(uv)
        return (points[0], points[1]), ""

    def image_radii(self, left: Intrinsics, right: Intrinsics, radius: float) -> tuple[float, float] | None:
        """tip_image_radii for these angles."""
        out = []
        for T, K in zip(self.poses, (left, right)):
            pc = np.linalg.solve(T, np.append(self.tip, 1.0))[:3]
            d2 = float(pc @ pc) - radius * radius
            if not (pc[2] > 0 and d2 > 0):
                return None
            out.append(0.5 * (K.fx + K.fy) * radius / math.sqrt(d2))
        return out[0], out[1]


def tip_image_points(model: LegEyeModel, q: dict[str, float], left: Intrinsics,
                     right: Intrinsics) -> tuple[tuple[tuple[float, float], tuple[float, float]] | None, str]:
    """((u_L, v_L), (u_R, v_R)) [px] of the tip marker's centre for the joint angles q (names ->
    rad, every joint of prior_joints), and '' ; or (None, why) when there is no prior: a joint
    missing or not finite, or the tip not in front of an eye. A point outside the image is a
    prior still (the marker is out of view there)."""
    return EyesAt(model, q).image_points(left, right)


def marker_radius(model: LegEyeModel) -> float:
    """[m] the radius of the tip marker's sphere visual in the URDF (kinematics.TIP_LINK).
    ValueError when that link has no sphere visual."""
    link = TIP_LINK
    spheres = [v for v in model.robot.visuals if v.link == link and v.shape == "sphere"]
    if not spheres:
        raise ValueError(f"{model.robot.path}: the tip link {link!r} has no sphere visual (the marker)")
    return float(spheres[0].size[0])


def tip_image_radii(model: LegEyeModel, q: dict[str, float], left: Intrinsics, right: Intrinsics,
                    radius: float) -> tuple[float, float] | None:
    """(r_L, r_R) [px]: the image radius of a sphere of `radius` [m] at the tip for the joint
    angles q (every joint of prior_joints, finite): f r / sqrt(d^2 - r^2), d its distance from
    each eye's optical centre (exact on the optical axis, within a few per cent across the
    image). None when the tip is not in front of an eye."""
    return EyesAt(model, q).image_radii(left, right, radius)


def reproject(model: LegEyeModel, left: Intrinsics, right: Intrinsics, points, q_then: dict[str, float],
              q_now: dict[str, float]) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """((u_L, v_L), (u_R, v_R)) [px]: where a point that stays still in base_link and was seen
    at `points` from the cameras at the joint angles q_then is seen from the cameras at q_now
    (the midpoint of the two viewing rays then, projected now; lens distortion is not undone,
    a fraction of a pixel near the image centre). None when the rays are parallel or the point
    is not in front of an eye now. What a target's last image position becomes when the eyes
    move (core.stereo_tracking, target_max_jump)."""
    from .baselines import pixel_ray
    rays = [pixel_ray(model.camera_pose(side, q_then), K, p[0] - K.cx, p[1] - K.cy)
            for side, K, p in zip(SIDES, (left, right), points)]
    (o1, d1), (o2, d2) = rays
    w, b = o1 - o2, float(d1 @ d2)
    if 1.0 - b * b < 1e-12:
        return None
    s = (b * (d2 @ w) - d1 @ w) / (1.0 - b * b)
    t = ((d2 @ w) - b * (d1 @ w)) / (1.0 - b * b)
    point = 0.5 * (o1 + s * d1 + o2 + t * d2)
    out = [project_distorted(model.camera_pose(side, q_now), K, point) for side, K in zip(SIDES, (left, right))]
    return None if None in out else (out[0], out[1])


def joint_state_at(history: StampedHistory, stamp: float, max_age: float) -> tuple[dict | None, str]:
    """(the joint angles in effect at `stamp` [s], '') or (None, why there are none): the newest
    joint state of `history` (stamp -> angles, or the reason a message was refused) at or before
    it, at most max_age [s] older."""
    found = history.at(stamp)
    if found is None:
        return None, "no joint_states yet"
    taken, q = found
    if taken > stamp:
        return None, f"every joint state kept is newer than the image (by {taken - stamp:.3f} s or more)"
    if stamp - taken > max_age:
        return None, (f"the joint state before the image is {stamp - taken:.3f} s older than it "
                      f"(tip_prior_max_age {max_age:g} s)")
    return (None, q) if isinstance(q, str) else (q, "")


def frame_eyes(model: LegEyeModel, history: StampedHistory, stamps: tuple[float, float],
               max_age: float) -> tuple[tuple[EyesAt | None, str], tuple[EyesAt | None, str]]:
    """For the left and the right image of a stereo frame, stamped `stamps` [s]: (the cameras and
    the tip at the joint state at its own stamp (joint_state_at), '') or (None, why there is
    none). One look-up per image; both images of one joint state share one EyesAt, so its poses
    are computed once for the frame."""
    out: list[tuple[EyesAt | None, str]] = []
    for stamp in stamps:
        q, why = joint_state_at(history, stamp, max_age)
        shared = next((e for e, _ in out if e is not None and e.q is q), None)
        out.append((None, why) if q is None else (shared or EyesAt(model, q), ""))
    return out[0], out[1]
