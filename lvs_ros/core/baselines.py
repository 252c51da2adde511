"""The classical alternatives to LVS, through one interface with the inputs a real controller has.

Every method maps an Observation (image points of the tip and the target, the camera angles and
joint angles as *measured*, the intrinsics) to a joint velocity command u = (j0, j1, j2) [rad/s]:

  pbvs_command  calibrated position-based servo: triangulate tip and target in base_link from
                the measured camera angles, e = p_tip - p_target, u = -lambda J(j_meas)^-1 e.
  ibvs_command  classical image-based servo: the 4x3 image Jacobian dI/dj of the calibrated
                model at the measured joints and camera angles, recomputed at every step (as
                ViSP's vpServo does with its current interaction matrix),
                u = -lambda pinv(J_I) (I_tip - I_target).
  lvs_command   linear visual servoing (eq. 2 and 10): u = -lambda R(j3_meas) (V - V_d), by
                lvs_controller's own LinearVisualServo.step (LvsModel).

Gains are in 1/s for all three. With an exact model the PBVS and IBVS loop matrices are the
identity (J J^-1 = 1; J_I pinv(J_I) = 1 on the 3-D range of J_I), so the sampled-loop argument
of docs/control.md (one frame of delay, lambda T mu <= 1/4 for no oscillation) with mu = 1
gives lambda <= 0.25 / T = 7.5 1/s at 30 Hz: we use 7.0. LVS keeps ServoParams' 4.0, chosen by
the same rule for its largest eigenvalue mu = 1.74 of R dV/dj.

No rclpy here: core code.
"""
from __future__ import annotations

import dataclasses
import functools

import numpy as np

from .binocular import binocular_from_image
from .camera import Intrinsics
from .control import (LinearVisualServo, NoProgress, ProgressMonitor, ServoInputs, ServoParams, ServoState,
                      saturate)
from .kinematics import LEG_JOINTS, LegEyeModel, WorkspaceError
from .lvs_table import LvsTable, TableError

LVS_GAIN = ServoParams().gain       # [1/s], docs/control.md
IBVS_GAIN = 7.0                     # [1/s], loop matrix ~ identity: 0.25 / T at 30 Hz = 7.5
PBVS_GAIN = 7.0                     # [1/s], same argument
MAX_VELOCITY = ServoParams().max_velocity   # [rad/s] per joint j0..j2
J3_MARGIN = ServoParams().j3_margin         # [rad], lvs_controller's rule
METHODS = ("lvs", "ibvs", "pbvs")
DEFAULT_GAINS = {"lvs": LVS_GAIN, "ibvs": IBVS_GAIN, "pbvs": PBVS_GAIN}
SIDES = ("left", "right")


class TriangulationError(ValueError):
    """The two viewing rays are (nearly) parallel: no 3-D point can be triangulated."""


@dataclasses.dataclass(frozen=True)
class Observation:
    """What a controller sees at one frame.

    I_tip, I_target: (X^L, X^R, Y^L, Y^R) [px], each relative to its camera's principal point
    (X right, Y down). camera_angles: (alpha_L, alpha_R, alpha_D) [rad] of eq. 1 (pans positive
    to the right, alpha_D positive up) as measured (they may carry a bias). joints: j0..j2 [rad]
    as measured (may carry offsets); j3 likewise.
    intrinsics: both cameras' (the graph's two cameras are identical)."""
    I_tip: np.ndarray
    I_target: np.ndarray
    camera_angles: np.ndarray
    joints: np.ndarray
    j3: float
    intrinsics: Intrinsics
    neck: tuple = (0.0, 0.0)


# ---------- the calibrated model's cameras ----------
@functools.lru_cache(maxsize=256)
def _camera_poses(model: LegEyeModel, angles: tuple, neck: tuple) -> dict:
    q = model.camera_angles(*angles, neck=neck)
    return {side: model.camera_pose(side, q) for side in SIDES}


def camera_poses(model: LegEyeModel, camera_angles, neck=(0.0, 0.0)) -> dict[str, np.ndarray]:
    """base_link -> optical frame of both cameras at the given camera angles (cached: the
    camera angles stay put while the leg is servoed). The arrays must not be modified."""
    return _camera_poses(model, tuple(float(a) for a in camera_angles), tuple(float(n) for n in neck))


def pixel_ray(T_base_optical: np.ndarray, K: Intrinsics, X: float, Y: float) -> tuple[np.ndarray, np.ndarray]:
    """Origin and unit direction (base_link) of the viewing ray through image point (X, Y) [px
    from the principal point]."""
    d = T_base_optical[:3, :3] @ np.array([X / K.fx, Y / K.fy, 1.0])
    return T_base_optical[:3, 3].copy(), d / np.linalg.norm(d)


def triangulate(model: LegEyeModel, camera_angles, I, K: Intrinsics, neck=(0.0, 0.0)) -> np.ndarray:
    """3-D point (base_link) [m] of image point I = (X^L, X^R, Y^L, Y^R) [px]: the midpoint of
    the closest points of the two viewing rays from cameras at camera_angles. A point where the
    rays meet behind the cameras (diverging rays, e.g. under a large vergence error) is
    returned as it is: a calibrated PBVS has no better estimate."""
    poses = camera_poses(model, camera_angles, neck)
    XL, XR, YL, YR = (float(v) for v in I)
    return ray_midpoint(pixel_ray(poses["left"], K, XL, YL), pixel_ray(poses["right"], K, XR, YR))


def ray_midpoint(left: tuple[np.ndarray, np.ndarray], right: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """The midpoint [m] of the closest points of two rays, each (origin, unit direction);
    TriangulationError when they are (nearly) parallel."""
    (o1, d1), (o2, d2) = left, right
    w = o1 - o2
    b, d, e = d1 @ d2, d1 @ w, d2 @ w
    den = 1.0 - b * b
    if den < 1e-12:
        raise TriangulationError("the viewing rays are parallel: cannot triangulate")
    s = (b * e - d) / den
    t = (e - b * d) / den
    return 0.5 * ((o1 + s * d1) + (o2 + t * d2))


# ---------- PBVS ----------
def damped_solve(J: np.ndarray, e: np.ndarray, eps: float = 0.01, damping: float = 0.01) -> np.ndarray:
    """x ~ J^-1 e: the exact inverse away from singularities, damped least squares near one
    (damping^2 (1 - (s_min/eps)^2) when the smallest singular value s_min < eps, the usual
    adaptive scheme). eps and damping are in J's units (m/rad for the tip Jacobian)."""
    U, s, Vt = np.linalg.svd(J)
    lam2 = 0.0 if s[-1] >= eps else damping ** 2 * (1.0 - (s[-1] / eps) ** 2)
    return Vt.T @ ((s / (s * s + lam2)) * (U.T @ e))


def pbvs_command(model: LegEyeModel, obs: Observation, gain: float = PBVS_GAIN,
                 max_velocity=MAX_VELOCITY) -> np.ndarray:
    """Calibrated position-based servo: u = -gain J(j_meas, j3_meas)^-1 (p_tip - p_target),
    both points triangulated with the measured camera angles; saturated."""
    K = obs.intrinsics
    p_tip = triangulate(model, obs.camera_angles, obs.I_tip, K, obs.neck)
    p_target = triangulate(model, obs.camera_angles, obs.I_target, K, obs.neck)
    J = model.tip_jacobian(obs.joints, obs.j3)
    u = -gain * damped_solve(J, p_tip - p_target)
    return saturate(u, max_velocity)


# ---------- IBVS ----------
def model_image_and_jacobian(model: LegEyeModel, camera_angles, joints, j3: float, K: Intrinsics,
                             neck=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """The calibrated model's image I = (X^L, X^R, Y^L, Y^R) [px] of the tip at the given
    joints and camera angles, and its 4x3 Jacobian dI/d(j0, j1, j2) [px/rad]: the tip
    Jacobian through the pinhole projection's derivative dX = f (dx/z - x dz/z^2)."""
    p, Jp = model.leg.position_and_jacobian(model.leg_angles(joints, j3), LEG_JOINTS)
    poses = camera_poses(model, camera_angles, neck)
    I = np.zeros(4)
    J = np.zeros((4, 3))
    for col, side in enumerate(SIDES):
        T = poses[side]
        Rt = T[:3, :3].T
        x, y, z = Rt @ (p - T[:3, 3])
        if z <= 0:
            raise WorkspaceError(f"the model puts the tip behind the {side} camera")
        dx, dy, dz = Rt @ Jp
        I[col], I[2 + col] = K.fx * x / z, K.fy * y / z
        J[col] = K.fx * (dx / z - x * dz / z ** 2)
        J[2 + col] = K.fy * (dy / z - y * dz / z ** 2)
    return I, J


def image_jacobian(model: LegEyeModel, obs: Observation) -> np.ndarray:
    """dI/dj at the observation's measured joints and camera angles."""
    return model_image_and_jacobian(model, obs.camera_angles, obs.joints, obs.j3, obs.intrinsics, obs.neck)[1]


def ibvs_command(model: LegEyeModel, obs: Observation, gain: float = IBVS_GAIN,
                 max_velocity=MAX_VELOCITY) -> np.ndarray:
    """Classical IBVS: u = -gain pinv(J_I) (I_tip - I_target), J_I recomputed at every step
    from the calibrated model at the measured joints and camera angles; saturated."""
    J = image_jacobian(model, obs)
    e = np.asarray(obs.I_tip, float) - np.asarray(obs.I_target, float)
    return saturate(-gain * (np.linalg.pinv(J) @ e), max_velocity)


# ---------- LVS ----------
def binocular_of(obs: Observation) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 2: V of the tip and V_d of the target [rad] from the observation's image points and
    measured camera angles (what binocular_space publishes)."""
    K = obs.intrinsics
    return (binocular_from_image(obs.camera_angles, *obs.I_tip, f=K.fx, f_y=K.fy),
            binocular_from_image(obs.camera_angles, *obs.I_target, f=K.fx, f_y=K.fy))


class LvsModel:
    """The model of lvs_controller: obs -> u by the node's own LinearVisualServo.step, so the
    law, its saturation, the adaptive gain, the j3 task and the no-progress rule are the ones
    the node runs. Each call is one new frame (stamps one frame_period apart; the inputs are
    never stale). Returns u for j0..j2 [rad/s], or (j0, j1, j2, j3) with params.j3_control.

    The servo's halts become what the in-process model ends a run with (core.simulate):
    HALTED_NO_PROGRESS raises NoProgress, HALTED_LIMIT (j3 beyond the table and its margin)
    raises TableError (a command_error); any other state's command is returned as the node
    sends it (a non-finite V gives the node's zero command). One per run, or reset() between
    runs (core.simulate calls it)."""

    def __init__(self, table: LvsTable, params: ServoParams | None = None,
                 frame_period: float = 1.0 / 30.0):
        self.params = params or ServoParams()
        self.servo = LinearVisualServo(table, self.params)
        self.frame_period = float(frame_period)
        self._frames = 0

    @property
    def progress(self) -> ProgressMonitor:
        return self.servo.progress

    def reset(self) -> None:
        """A new run: the servo forgets its convergence hold and a no-progress halt."""
        self.servo.reset()

    def __call__(self, obs: Observation) -> np.ndarray:
        self._frames += 1
        stamp = self._frames * self.frame_period
        V, V_d = binocular_of(obs)
        out = self.servo.step(stamp, ServoInputs(V=V, V_d=V_d, tip_valid=True, target_valid=True,
                                                 visual_stamp=stamp, j3=float(obs.j3), j3_stamp=stamp))
        if out.state == ServoState.HALTED_NO_PROGRESS:
            raise NoProgress(out.detail)
        if out.state == ServoState.HALTED_LIMIT:
            raise TableError(out.detail)
        if self.params.j3_control:
            return np.array([*out.command, out.j3_command])
        return out.command


def lvs_params(gain: float = LVS_GAIN, max_velocity=MAX_VELOCITY, adaptive: bool = False,
               **others) -> ServoParams:
    """ServoParams for the model with a gain [1/s], limits [rad/s] (one or one per joint) and
    the adaptive gain on or off; others as ServoParams takes them."""
    return ServoParams(gain=gain, max_velocity=tuple(float(v) for v in np.broadcast_to(max_velocity, 3)),
                       adaptive=adaptive, **others)


def lvs_command(table: LvsTable, obs: Observation, gain: float = LVS_GAIN,
                max_velocity=MAX_VELOCITY, j3_margin: float = J3_MARGIN,
                adaptive: bool = False) -> np.ndarray:
    """LVS (eq. 2, 10) for one observation, by the controller's step (LvsModel):
    u = -gain R(j3_meas) (V - V_d), saturated, V and V_d from the image with the measured
    camera angles. The camera angles enter V and V_d alike, so a bias in them cancels in V - V_d.

    j3_margin: the controller's rule (ServoParams.j3_margin): a measured j3 up to this far
    outside the table's range uses the table's end value, further out TableError
    (lvs_controller halts there with HALTED_LIMIT; the in-process model ends the run as a
    command_error). adaptive: the controller's adaptive gain (ServoParams.gain_for)."""
    return LvsModel(table, lvs_params(gain, max_velocity, adaptive, j3_margin=j3_margin))(obs)


def controller(method: str, model: LegEyeModel, table: LvsTable | None = None,
               gain: float | None = None, max_velocity=MAX_VELOCITY, adaptive: bool = False):
    """obs -> u for one of METHODS, with its default gain unless given; adaptive: LVS with
    the controller's adaptive gain (ServoParams' defaults) instead of the constant one."""
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r} (one of {', '.join(METHODS)})")
    gain = DEFAULT_GAINS[method] if gain is None else gain
    if method == "lvs":
        if table is None:
            raise ValueError("LVS needs the R(j3) table")
        return LvsModel(table, lvs_params(gain, max_velocity, adaptive))
    if method == "ibvs":
        return lambda obs: ibvs_command(model, obs, gain, max_velocity)
    return lambda obs: pbvs_command(model, obs, gain, max_velocity)
