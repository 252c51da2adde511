"""Pinhole cameras with sensor_msgs/CameraInfo-style intrinsics, and the lens distortion
CameraInfo reports (applied to image points by core.calibration.undistort_points)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np


@dataclasses.dataclass(frozen=True)
class Intrinsics:
    """Pixel coordinates: u right, v down, the centre of the top-left pixel at (0, 0)."""
    width: int
    height: int
    fx: float  # [px]
    fy: float  # [px]
    cx: float  # [px]
    cy: float  # [px]
    # CameraInfo.d in OpenCV's order (plumb_bob: k1, k2, p1, p2, k3); empty or all zero: none
    d: tuple[float, ...] = ()
    distortion_model: str = "plumb_bob"

    @classmethod
    def from_vertical_fov(cls, width: int, height: int, vfov: float) -> "Intrinsics":
        """Square pixels, principal point at the image centre, vertical field of view [rad]."""
        f = (height / 2.0) / math.tan(vfov / 2.0)
        return cls(width, height, f, f, (width - 1) / 2.0, (height - 1) / 2.0)

    @classmethod
    def from_k(cls, width: int, height: int, k, d=(), distortion_model: str = "plumb_bob") -> "Intrinsics":
        """From CameraInfo.k, the row-major 3x3 matrix [fx 0 cx; 0 fy cy; 0 0 1], and .d."""
        k = [float(v) for v in k]
        if len(k) != 9 or not all(math.isfinite(v) for v in k) or k[0] <= 0 or k[4] <= 0:
            raise ValueError(f"CameraInfo.k is not a valid camera matrix: {k}")
        return cls(int(width), int(height), k[0], k[4], k[2], k[5], tuple(float(v) for v in d),
                   distortion_model)

    @property
    def distorted(self) -> bool:
        """Whether the camera reports any lens distortion (a non-zero coefficient)."""
        return any(self.d)

    @property
    def k(self) -> list[float]:
        return [self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0]

    @property
    def p(self) -> list[float]:
        """CameraInfo.p for a monocular (unrectified, undistorted) camera."""
        return [self.fx, 0.0, self.cx, 0.0, 0.0, self.fy, self.cy, 0.0, 0.0, 0.0, 1.0, 0.0]

    @property
    def vertical_fov(self) -> float:
        return 2.0 * math.atan((self.height / 2.0) / self.fy)


def stereo_focal(left: Intrinsics, right: Intrinsics) -> tuple[float, float]:
    """(f, f_y) [px] of eq. 2 for a camera pair: the mean of the two cameras' fx and the mean of
    their fy (eq. 2 has one focal length for both cameras; for the simulated pair they are equal)."""
    return (left.fx + right.fx) / 2, (left.fy + right.fy) / 2


def project(T_base_optical: np.ndarray, K: Intrinsics, point) -> tuple[float, float, bool]:
    """Pixel (u, v) of a base_link point in a camera whose optical frame (z forward, x right,
    y down) has pose T_base_optical; the flag says whether the point is in front of the camera
    and inside the image."""
    pc = np.linalg.solve(T_base_optical, np.append(np.asarray(point, dtype=float), 1.0))
    if pc[2] <= 0:
        return float("nan"), float("nan"), False
    u = K.fx * pc[0] / pc[2] + K.cx
    v = K.fy * pc[1] / pc[2] + K.cy
    visible = -0.5 <= u <= K.width - 0.5 and -0.5 <= v <= K.height - 0.5
    return float(u), float(v), bool(visible)
