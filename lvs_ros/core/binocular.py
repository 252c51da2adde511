"""Binocular visual space (paper section 2.2).

V = (gamma, theta, delta): vergence, horizontal and vertical viewing direction [rad].
Camera angles alpha_L, alpha_R (pan) are positive to the right, alpha_D (tilt) UPWARD, as the
paper's eq. 4 needs them (its third column, docs/model.md): so theta > 0 to the right and
delta > 0 above the eyes, delta < 0 for a point below them.
Image coordinates X, Y are measured from the principal point, X right and Y DOWN [px] (the
pixel v axis of sensor_msgs/CameraInfo), so the image-Y term of eq. 2 enters with a minus sign:
a point imaged below the centre (Y > 0) lies below the fixation point.
"""
from __future__ import annotations

import numpy as np


def binocular_from_camera_angles(alpha_L: float, alpha_R: float, alpha_D: float) -> np.ndarray:
    """Eq. 1: V of the fixation point of cameras at (alpha_L, alpha_R, alpha_D) [rad]."""
    return np.array([alpha_L - alpha_R, (alpha_L + alpha_R) / 2.0, alpha_D])


def binocular_from_image(camera_angles, X_L: float, X_R: float, Y_L: float, Y_R: float,
                         f: float, exact: bool = False, f_y: float | None = None) -> np.ndarray:
    """Eq. 2: V [rad] of a point seen at (X_L, Y_L) and (X_R, Y_R) [px, Y down] by cameras at
    camera_angles = (alpha_L, alpha_R, alpha_D) [rad, alpha_D up] with focal length f [px]
    (f_y, if given, for the vertical coordinates of non-square pixels):

        V = eq. 1 + ((X_L - X_R)/f, (X_L + X_R)/2f, -(Y_L + Y_R)/2f)

    (the paper's + sign on the Y term is for an image Y that grows upward; ours grows down).
    exact=False is the paper's small-angle form (tan^-1(X/f) ~ X/f); exact=True keeps the
    arctangents."""
    fy = f if f_y is None else f_y
    if exact:
        xl, xr, yl, yr = np.arctan2(X_L, f), np.arctan2(X_R, f), np.arctan2(Y_L, fy), np.arctan2(Y_R, fy)
    else:
        xl, xr, yl, yr = X_L / f, X_R / f, Y_L / fy, Y_R / fy
    aL, aR, aD = camera_angles
    # eq. 1 plus the image term, element by element (the same sums as adding the two vectors)
    return np.array([(aL - aR) + (xl - xr), (aL + aR) / 2.0 + (xl + xr) / 2.0,
                     aD + -(yl + yr) / 2.0], dtype=float)


def image_to_binocular_matrix(f: float) -> np.ndarray:
    """The matrix T of eq. 6, mapping I = (X^L, X^R, Y^L, Y^R) [px, Y down] to V offsets [rad]:
    the paper's T with its Y columns negated, because our image Y grows downward."""
    return np.array([
        [1.0 / f, -1.0 / f, 0.0, 0.0],
        [0.5 / f, 0.5 / f, 0.0, 0.0],
        [0.0, 0.0, -0.5 / f, -0.5 / f],
    ])


def image_vector(u_left: float, u_right: float, v_left: float, v_right: float,
                 cx_left: float, cx_right: float, cy_left: float, cy_right: float) -> np.ndarray:
    """I = (X^L, X^R, Y^L, Y^R) [px] from raw pixel coordinates and each camera's principal
    point: X right, Y down (v - cy)."""
    return np.array([u_left - cx_left, u_right - cx_right, v_left - cy_left, v_right - cy_right])
