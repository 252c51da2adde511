"""Active gaze: camera velocities that fixate the midpoint of the tip and
the target in binocular visual space, while the LVS loop servos the leg. No ROS import.

The eyes are driven in the same space the servo works in. A point seen in both images has
V = (gamma, theta, delta) from eq. 2; the cameras at (alpha_L, alpha_R, alpha_D) fixate
eq. 1's V_f = (alpha_L - alpha_R, (alpha_L + alpha_R) / 2, alpha_D). The gaze goal V_g is the
mean of the points' V, and eq. 1 inverted gives the camera angles that fixate it:

    alpha_L* = theta_g + gamma_g / 2,   alpha_R* = theta_g - gamma_g / 2,   alpha_D* = delta_g

    d(alpha)/dt = gain (alpha* - alpha),  scaled as a whole to max_velocity     (gaze_velocity)

A point seen in ONE image only has a known direction from that camera (its azimuth
alpha_c + atan(X_c / f) and elevation alpha_D - atan(Y_c / f_y)) but no vergence: the vergence
is guessed, from the other point when that one is seen in both images (tip and target are at
similar depths in the leg's workspace), else from the eyes' own vergence. Turning the other
camera toward that guess brings the point into its image when the guess is within half its
field of view: an epipolar search done by the control law itself (estimate_point).

Because binocular space adds the camera angles to the image term (eq. 2), V of a still point
does not change when the eyes move, up to eq. 2's approximations (docs/results.md measures how
much): the servo's V - V_d stays the servo's, whatever the eyes do.

All angles [rad] as core.binocular takes them (pans positive to the right, tilt positive up),
image coordinates from the principal point [px], X right, Y down.
"""
from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from .binocular import binocular_from_image


class GazeState(enum.IntEnum):
    """What the gaze law fixated on this step."""
    BOTH_SEEN = 0       # tip and target each in both images: their midpoint
    PARTLY_SEEN = 1     # a point is in one image only (or one point is missing): an estimate
    NOTHING_SEEN = 2    # neither point in any image: the eyes hold still


@dataclasses.dataclass(frozen=True)
class GazeParams:
    gain: float = 4.0                  # [1/s] of d(alpha)/dt = gain (alpha* - alpha)
    max_velocity: float = 1.0          # [rad/s], the camera velocity vector's largest element
    deadband: float = 0.002            # [rad] no motion while every |alpha* - alpha| is below

    def __post_init__(self):
        for name in ("gain", "max_velocity"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"gaze {name} = {value} must be finite and > 0")
        if not (math.isfinite(self.deadband) and self.deadband >= 0):
            raise ValueError(f"gaze deadband = {self.deadband} rad must be finite and >= 0")


@dataclasses.dataclass(frozen=True)
class SeenPoint:
    """One feature (tip or target): I = (X_L, X_R, Y_L, Y_R) [px from the principal point] and
    whether it was found in the left and the right image."""
    I: tuple
    found: tuple                       # (left, right)

    @property
    def both(self) -> bool:
        return bool(self.found[0] and self.found[1])

    @property
    def any(self) -> bool:
        return bool(self.found[0] or self.found[1])


def fixation_of(camera_angles) -> np.ndarray:
    """Eq. 1: V_f of the cameras' fixation point."""
    aL, aR, aD = (float(a) for a in camera_angles)
    return np.array([aL - aR, (aL + aR) / 2.0, aD])


def angles_fixating(V) -> np.ndarray:
    """Eq. 1 inverted: the camera angles (alpha_L, alpha_R, alpha_D) whose fixation point is V."""
    gamma, theta, delta = (float(v) for v in V)
    return np.array([theta + gamma / 2.0, theta - gamma / 2.0, delta])


def estimate_point(point: SeenPoint, camera_angles, f: float, f_y: float,
                   vergence_guess: float) -> np.ndarray | None:
    """V of a point: eq. 2 (exact arctangents) when it is in both images; from one image, its
    direction from that camera with the vergence guessed; None when it is in neither."""
    XL, XR, YL, YR = (float(x) for x in point.I)
    if point.both:
        return binocular_from_image(camera_angles, XL, XR, YL, YR, f=f, f_y=f_y, exact=True)
    aL, aR, aD = (float(a) for a in camera_angles)
    g = float(vergence_guess)
    if point.found[0]:      # the left camera's ray: azimuth alpha_L + atan(X_L / f) = theta + gamma / 2
        return np.array([g, aL + math.atan2(XL, f) - g / 2.0, aD - math.atan2(YL, f_y)])
    if point.found[1]:      # the right camera's: alpha_R + atan(X_R / f) = theta - gamma / 2
        return np.array([g, aR + math.atan2(XR, f) + g / 2.0, aD - math.atan2(YR, f_y)])
    return None


def gaze_goal(tip: SeenPoint, target: SeenPoint, camera_angles, f: float,
              f_y: float | None = None) -> tuple[np.ndarray | None, GazeState]:
    """V_g, the point to fixate: the midpoint (in V) of the tip and the target as far as they
    are seen, and what was seen. The vergence guess for a point in one image only: the other
    point's, when that one is in both images, else the eyes' own."""
    fy = f if f_y is None else f_y
    own = fixation_of(camera_angles)[0]
    known = {name: estimate_point(p, camera_angles, f, fy, own)
             for name, p in (("tip", tip), ("target", target)) if p.both}
    estimates = []
    for name, p, other in (("tip", tip, "target"), ("target", target, "tip")):
        if name in known:
            estimates.append(known[name])
        elif p.any:
            guess = known[other][0] if other in known else own
            estimates.append(estimate_point(p, camera_angles, f, fy, guess))
    if not estimates:
        return None, GazeState.NOTHING_SEEN
    state = GazeState.BOTH_SEEN if len(known) == 2 else GazeState.PARTLY_SEEN
    return np.mean(estimates, axis=0), state


def gaze_velocity(camera_angles, V_goal, params: GazeParams,
                  lower=None, upper=None) -> np.ndarray:
    """d(alpha)/dt [rad/s] toward the angles fixating V_goal: gain (alpha* - alpha), alpha*
    clipped to [lower, upper] (eq. 1 angles, when given), zero inside the deadband, the vector
    scaled as a whole so that no element exceeds max_velocity. Zero when V_goal is None or an
    input is not finite."""
    a = np.asarray(camera_angles, dtype=float)
    if V_goal is None or not (np.all(np.isfinite(a)) and np.all(np.isfinite(V_goal))):
        return np.zeros(3)
    goal = angles_fixating(V_goal)
    if lower is not None and upper is not None:
        goal = np.clip(goal, lower, upper)
    e = goal - a
    if np.all(np.abs(e) < params.deadband):
        return np.zeros(3)
    u = params.gain * e
    peak = float(np.max(np.abs(u)))
    if peak > params.max_velocity:
        u *= params.max_velocity / peak
    return u
