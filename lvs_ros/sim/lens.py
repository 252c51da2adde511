"""Lens distortion of the simulated cameras: a pinhole rendering warped into the image a lens
with OpenCV's distortion coefficients (plumb_bob: k1, k2, p1, p2, k3) would take.

No ROS import. The scene renders an ideal pinhole with the camera's focal lengths (wider than
the camera's image where the lens, barrel-shaped, sees more than the pinhole would, so that
no corner of the distorted image is empty); Lens.apply moves every pixel by cv2.remap with
maps computed once: the pixel (u, v) of the distorted image shows the point the ideal pinhole
sees at undistortPoints((u, v)), the inverse of the lens model OpenCV calibrates, so that
cv2.calibrateCamera on rendered views finds the coefficients given here.
"""
from __future__ import annotations

import math

import cv2
import numpy as np

from ..core.calibration import undistort_points
from ..core.camera import Intrinsics

MARGIN = 2   # [px] rendered beyond the furthest point the lens needs, for the bilinear taps


def _ideal_points(K: Intrinsics, d) -> np.ndarray:
    """H x W x 2: the ideal pinhole pixel of every pixel of the camera K with distortion d."""
    u, v = np.meshgrid(np.arange(K.width, dtype=float), np.arange(K.height, dtype=float))
    lensed = Intrinsics.from_k(K.width, K.height, K.k, d)
    return undistort_points(np.stack([u, v], axis=-1).reshape(-1, 2), lensed).reshape(K.height, K.width, 2)


def render_intrinsics(K: Intrinsics, distortions) -> Intrinsics:
    """The pinhole to render for the camera K under each lens of `distortions` (both eyes):
    K's focal lengths, its image grown on each side as far as the lenses look past it."""
    lo, hi = np.zeros(2), np.array([K.width - 1.0, K.height - 1.0])
    for d in distortions:
        if any(d):
            ideal = _ideal_points(K, d).reshape(-1, 2)
            lo, hi = np.minimum(lo, ideal.min(axis=0)), np.maximum(hi, ideal.max(axis=0))
    if not np.all(np.isfinite(lo)) or not np.all(np.isfinite(hi)):
        raise ValueError(f"lens distortion {list(distortions)}: the undistorted image is not finite")
    left, top = (int(math.ceil(-x)) + MARGIN if x < 0 else 0 for x in lo)
    right = int(math.ceil(hi[0] - (K.width - 1))) + MARGIN if hi[0] > K.width - 1 else 0
    bottom = int(math.ceil(hi[1] - (K.height - 1))) + MARGIN if hi[1] > K.height - 1 else 0
    return Intrinsics(K.width + left + right, K.height + top + bottom, K.fx, K.fy, K.cx + left, K.cy + top)


class Lens:
    """The distortion d (OpenCV order) of the camera K, applied to images rendered through the
    pinhole `rendered` (render_intrinsics: K's focal lengths, a larger image)."""

    def __init__(self, K: Intrinsics, d, rendered: Intrinsics):
        self.K, self.d, self.rendered = K, tuple(float(x) for x in d), rendered
        ideal = _ideal_points(K, self.d)
        self.map_u = (ideal[..., 0] - K.cx + rendered.cx).astype(np.float32)
        self.map_v = (ideal[..., 1] - K.cy + rendered.cy).astype(np.float32)

    def apply(self, image: np.ndarray) -> np.ndarray:
        """The K-sized image the lens makes of an image rendered through `rendered`."""
        if image.shape[:2] != (self.rendered.height, self.rendered.width):
            raise ValueError(f"image of {image.shape[1]}x{image.shape[0]} px, the lens expects "
                             f"{self.rendered.width}x{self.rendered.height}")
        return cv2.remap(image, self.map_u, self.map_v, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


class LensedScene:
    """Renders of a StereoScene through a lens per eye: each image warped by its eye's Lens
    (an eye without distortion: the K-sized middle of the render, the render itself when the
    scene renders K). The scene must have been built with render_intrinsics(K, ...)."""

    def __init__(self, scene, K: Intrinsics, distortion: dict[str, tuple[float, ...]]):
        self.scene, self.K = scene, K
        self.lenses = {side: Lens(K, d, scene.intrinsics) for side, d in distortion.items() if any(d)}
        x0, y0 = int(round(scene.intrinsics.cx - K.cx)), int(round(scene.intrinsics.cy - K.cy))
        self.crop = (slice(y0, y0 + K.height), slice(x0, x0 + K.width))

    def apply(self, side: str, image: np.ndarray) -> np.ndarray:
        if side in self.lenses:
            return self.lenses[side].apply(image)
        if image.shape[:2] == (self.K.height, self.K.width):
            return image
        return np.ascontiguousarray(image[self.crop])

    def render(self, q=None, q_right=None, t=None, t_right=None) -> tuple[np.ndarray, np.ndarray]:
        """(left, right) of the robot posed by q at sim time t [s] (StereoScene.render); with
        q_right, the right eye sees the robot posed by q_right at t_right instead (an eye that
        takes its frame later: capture skew; the scene is rendered once per eye then)."""
        if q_right is None:
            left, right = self.scene.render(q, t=t)
            return self.apply("left", left), self.apply("right", right)
        left = self.scene.render(q, t=t)[0]
        right = self.scene.render(q_right, t=t_right)[1]
        return self.apply("left", left), self.apply("right", right)
