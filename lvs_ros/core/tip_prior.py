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

import math

import numpy as np

from .camera import Intrinsics, project
from .kinematics import LegEyeModel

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


def tip_image_points(model: LegEyeModel, q: dict[str, float], left: Intrinsics,
                     right: Intrinsics) -> tuple[tuple[tuple[float, float], tuple[float, float]] | None, str]:
    """((u_L, v_L), (u_R, v_R)) [px] of the tip marker's centre for the joint angles q (names ->
    rad, every joint of prior_joints), and '' ; or (None, why) when there is no prior: a joint
    missing or not finite, or the tip not in front of an eye. A point outside the image is a
    prior still (the marker is out of view there)."""
    missing = [n for n in prior_joints(model) if n not in q]
    if missing:
        return None, f"no angle of {', '.join(missing)}"
    bad = [n for n in prior_joints(model) if not math.isfinite(float(q[n]))]
    if bad:
        return None, f"the angle of {', '.join(bad)} is not finite"
    tip = model.leg.forward(q)[:3, 3]
    points = []
    for side, K in zip(SIDES, (left, right)):
        uv = project_distorted(model.camera_pose(side, q), K, tip)
        if uv is None or not all(math.isfinite(x) for x in uv):
            return None, f"the tip is not in front of the {side} camera"
        points.append(uv)
    return (points[0], points[1]), ""
