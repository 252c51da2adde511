"""An in-process closed loop of the servo (no ROS, no rendering), for the sweep and benchmarks.

Truth: the leg's joints j0..j2 and j3, the camera angles (fixating the midpoint of the start
tip and the target, held still), the tip and target imaged by core.camera.project. The
controller sees measurements: truth + a camera-angle bias + joint offsets, and image points
with optional Gaussian pixel noise and rounding to whole pixels. The command computed from
frame k acts during frame k+1 (one frame of delay, as in the node graph), integrated over the
frame period T, cut short of the URDF's joint limits by core.joint_guard.limit_velocity with
hoap1_bridge's margin and braking deceleration (SimConfig.joint_limit_margin).

A run ends
  converged       the true image error is below converge_px in both images for converge_hold s;
                  time_to_converge_s is when that hold began,
  left_image      the tip leaves an image,
  diverged        the 3-D error exceeds diverge_factor x its initial value,
  command_error   the method cannot compute a command (or it is not finite),
  no_progress     LVS: the error does not fall or the saturated command oscillates
                  (lvs_controller's HALTED_NO_PROGRESS, core.control.ProgressMonitor),
  not_visible     the tip or the target is not in both images at the start,
  timeout         time_limit passed first.

j3 under control: a command of four values is j0..j2 and j3's velocity; j3 then
moves too (integrated like j0..j2, cut at its URDF limits), and the observation carries the
new j3. J3Servo is the model of lvs_controller with j3_control on. With continue_after > 0 a
converged run goes on that long after the hold was reached (on_converged is called once
then, e.g. to set a new j3 goal); it still reports the first convergence.

Active gaze (`gaze=GazeParams(...)`): the camera angles move too, by core.gaze's law
on the measured image points (a point is seen in an image when it projects inside it), with the
same one frame of delay, cut short of the camera joints' URDF limits as hoap1_bridge cuts them.
A point out of an image is then no end of the run: the servo holds the leg still (as the graph's
HALTED_FEATURE_LOST) until both points are in both images again, and the start need not see them.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Callable

import numpy as np

from .baselines import LvsModel, Observation, TriangulationError
from .camera import Intrinsics, project
from .control import NoProgress, ServoParams
from .gaze import GazeParams, SeenPoint, gaze_goal, gaze_velocity
from .joint_guard import DEFAULT_DECELERATION, DEFAULT_MARGIN, limit_velocity
from .kinematics import LegEyeModel, WorkspaceError
from .lvs_table import LvsTable, TableError

FRAME_PERIOD = 1.0 / 30.0


def default_intrinsics() -> Intrinsics:
    """The graph's default camera: 320 x 240, vertical field of view 1 rad."""
    return Intrinsics.from_vertical_fov(320, 240, 1.0)


@dataclasses.dataclass(frozen=True)
class Errors:
    """Calibration and measurement errors; angles in rad."""
    camera_bias: tuple = (0.0, 0.0, 0.0)        # added to (alpha_L, alpha_R, alpha_D)
    joint_offsets: tuple = (0.0, 0.0, 0.0, 0.0)  # added to j0, j1, j2, j3
    pixel_noise: float = 0.0                    # Gaussian sigma [px] on every image coordinate
    round_pixels: bool = False                  # measured pixels rounded to whole pixels


@dataclasses.dataclass(frozen=True)
class SimConfig:
    frame_period: float = FRAME_PERIOD      # [s]
    substeps: int = 1                       # integration steps per frame
    delay_frames: int = 1                   # frames between an image and its command's action
    time_limit: float = 10.0                # [s]
    converge_px: float = 0.5                # [px], in both images
    converge_hold: float = 0.3              # [s]
    diverge_factor: float = 3.0             # 3-D error / initial 3-D error
    # hoap1_bridge's joint guard (its joint_limit_margin [rad] and limit_deceleration
    # [rad/s^2] defaults): the leg stops short of its position limits in the model as in the
    # graph (a target within the margin of a limit is out of reach in both)
    joint_limit_margin: float = DEFAULT_MARGIN
    limit_deceleration: float = DEFAULT_DECELERATION


@dataclasses.dataclass
class SimResult:
    converged: bool
    reason: str                 # one of the codes in the module docstring
    detail: str
    final_error_px: float       # true image error, max over both images, at the end [px]
    final_error_mm: float       # true 3-D tip-target distance at the end [mm]
    time_to_converge_s: float | None
    duration_s: float
    initial_error_px: float
    initial_error_mm: float
    frames: int
    trajectory: dict | None = None   # t [s], joints [rad], tip [m], error_px, error_mm, command

    def summary(self) -> dict:
        d = dataclasses.asdict(self)
        d.pop("trajectory")
        return d


def _images(poses, K, point):
    """(u, v) in both cameras and whether the point is visible in both."""
    uv, found = _images_each(poses, K, point)
    return uv, all(found)


def _images_each(poses, K, point):
    """(u, v) in both cameras and, per camera (left, right), whether it is visible there."""
    seen = [project(poses[side], K, point) for side in ("left", "right")]
    return [(u, v) for u, v, _ in seen], tuple(ok for _, _, ok in seen)


def _image_error(uv_tip, uv_target) -> float:
    return max(math.hypot(a[0] - b[0], a[1] - b[1]) for a, b in zip(uv_tip, uv_target))


def simulate(model: LegEyeModel, command: Callable[[Observation], np.ndarray], start_joints,
             j3: float, target, errors: Errors | None = None, config: SimConfig | None = None,
             intrinsics: Intrinsics | None = None, camera_angles=None, seed: int = 0,
             record: bool = False, neck=(0.0, 0.0), continue_after: float = 0.0,
             on_converged: Callable[[float], None] | None = None,
             gaze: GazeParams | None = None) -> SimResult:
    """One closed-loop run from the true joints start_joints (j0..j2, with j3 held) toward the
    3-D target (base_link, m). command: Observation -> u [rad/s] (baselines.controller), or
    4 values: j0..j2 and j3 [rad/s] (J3Servo). camera_angles: the true camera angles
    (default: fixate the midpoint of start tip and target). continue_after [s]: run on that
    long after convergence, calling on_converged(t) once when it is reached. gaze: the cameras
    move by core.gaze's law (the module's docstring); camera_angles is then where they start."""
    getattr(command, "reset", lambda: None)()     # LvsModel, J3Servo: a new run
    loop = _Loop(model, command, start_joints, j3, target, errors or Errors(), config or SimConfig(),
                 intrinsics or default_intrinsics(), seed, record, neck, gaze)
    ended = loop.start(camera_angles)
    if ended is not None:
        return ended
    for k in range(loop.n_frames + 1):
        t = k * loop.cfg.frame_period
        ended = (loop.observe(t, k) if k > 0 else None) or loop.judge(t, k, continue_after, on_converged)
        if ended is not None:
            return ended
        if k == loop.n_frames:
            break
        u = loop.servo_command(t, k)
        if isinstance(u, SimResult):
            return u
        loop.act(u)
    return loop.timed_out()


class _Loop:
    """The state of one simulate() run, true and measured, and its steps: start (the first
    frame's images), observe (frame k's truth and images), judge (converged, diverged),
    servo_command (the command of frame k, with the eyes' one under gaze), act (one frame of
    motion with the delayed command) and timed_out."""

    def __init__(self, model: LegEyeModel, command, start_joints, j3: float, target, errors: Errors,
                 cfg: SimConfig, K: Intrinsics, seed: int, record: bool, neck, gaze: GazeParams | None):
        self.model, self.command, self.errors, self.cfg, self.K = model, command, errors, cfg, K
        self.neck, self.gaze = neck, gaze
        self.rng = np.random.default_rng(seed)
        self.j = np.array(start_joints, dtype=float)
        self.j3 = float(j3)
        self.target = np.asarray(target, dtype=float)
        self.lower, self.upper = model.leg_limits[:, 0], model.leg_limits[:, 1]
        self.j3_lower, self.j3_upper = model.j3_limits
        self.bias = np.asarray(errors.camera_bias, float)
        self.offsets = np.asarray(errors.joint_offsets, float)
        self.dt = cfg.frame_period / cfg.substeps
        self.n_frames = int(round(cfg.time_limit / cfg.frame_period))
        self.traj = {k: [] for k in ("t", "joints", "tip", "error_px", "error_mm", "command", "j3")} \
            if record else None
        self.restart = getattr(getattr(command, "progress", None), "restart", lambda: None)
        self.run = _Run(traj=self.traj)
        self.pending = [np.zeros(3) for _ in range(cfg.delay_frames)]   # commands not yet acting
        self.pending_gaze = [np.zeros(3) for _ in range(cfg.delay_frames)]
        self.w_gaze = np.zeros(3)
        self.below_since = None     # [s], while the image error is below converge_px
        self.converged_at = None    # (t_conv, t_hold) once the hold was reached with continue_after

    # ---------- the truth and what the controller measures ----------
    def look(self, angles) -> None:
        """The cameras' poses at the true camera angles, and the angles as measured."""
        q = self.model.camera_angles(*angles, neck=self.neck)
        self.poses = {side: self.model.camera_pose(side, q) for side in ("left", "right")}
        self.measured_angles = angles + self.bias

    def measure(self, uv) -> np.ndarray:
        """I = (X^L, X^R, Y^L, Y^R) [px from the principal point] as measured: noise, rounding."""
        K, errors = self.K, self.errors
        out = np.array([uv[0][0], uv[1][0], uv[0][1], uv[1][1]])
        if errors.pixel_noise > 0:
            out = out + self.rng.normal(0.0, errors.pixel_noise, 4)
        if errors.round_pixels:
            out = np.round(out)
        return out - np.array([K.cx, K.cx, K.cy, K.cy])

    def seen(self, point) -> SeenPoint:
        """SeenPoint of a point's measured image coordinates (found where it projects inside)."""
        K = self.K
        uv, found = _images_each(self.poses, K, point)
        I = self.measure([(u, v) if ok else (K.cx, K.cy) for (u, v), ok in zip(uv, found)])
        return SeenPoint(tuple(float(x) for x in I), found)

    # ---------- the steps ----------
    def start(self, camera_angles) -> SimResult | None:
        """The first frame: fix the cameras, image tip and target; the end of the run
        (not_visible) where they cannot be seen."""
        model, K = self.model, self.K
        self.tip = model.tip_position(self.j, self.j3)
        if camera_angles is None:
            try:
                camera_angles = model.fixation_angles(0.5 * (self.tip + self.target), neck=self.neck)
            except WorkspaceError as exc:
                return self.run.end("not_visible", f"cannot fixate the start-target midpoint: {exc}",
                                    math.nan, math.nan, 0.0, 0)
        self.true_angles = np.asarray(camera_angles, float)
        self.look(self.true_angles)
        self.uv_target, self.target_visible = _images(self.poses, K, self.target)
        self.uv_tip, self.tip_visible = _images(self.poses, K, self.tip)
        visible = self.target_visible and self.tip_visible
        self.e_px0 = _image_error(self.uv_tip, self.uv_target) if visible else math.nan
        self.e_mm0 = 1000.0 * float(np.linalg.norm(self.tip - self.target))
        self.e_px, self.e_mm = self.e_px0, self.e_mm0
        self.run = _Run(self.e_px0, self.e_mm0, self.traj)
        if self.gaze is not None:
            self.gaze_lower, self.gaze_upper = model.camera_angle_limits()
        elif not visible:
            what = " and ".join(n for n, ok in (("target", self.target_visible), ("tip", self.tip_visible)) if not ok)
            return self.run.end("not_visible", f"{what} not in both images at the start",
                                self.e_px0, self.e_mm0, 0.0, 0)
        noisy = self.errors.pixel_noise > 0 or self.gaze is not None
        self.I_target_clean = None if noisy else self.measure(self.uv_target)
        return None

    def observe(self, t: float, k: int) -> SimResult | None:
        """Frame k's true tip and images (the cameras' too under gaze); the end of the run
        (left_image) where the tip left an image without gaze."""
        K = self.K
        self.tip = self.model.tip_position(self.j, self.j3)
        if self.gaze is not None:
            self.look(self.true_angles)
            self.uv_target, self.target_visible = _images(self.poses, K, self.target)
        self.uv_tip, self.tip_visible = _images(self.poses, K, self.tip)
        self.e_mm = 1000.0 * float(np.linalg.norm(self.tip - self.target))
        if not self.tip_visible and self.gaze is None:
            side = "left" if not project(self.poses["left"], K, self.tip)[2] else "right"
            return self.run.end("left_image", f"the tip left the {side} image at t = {t:.2f} s",
                                math.nan, self.e_mm, t, k)
        visible = self.tip_visible and self.target_visible
        self.e_px = _image_error(self.uv_tip, self.uv_target) if visible else math.nan
        return None

    def judge(self, t: float, k: int, continue_after: float, on_converged) -> SimResult | None:
        """Record frame k; the end of the run where it converged (and ran on continue_after
        [s] past the hold) or diverged."""
        cfg, e_px, e_mm = self.cfg, self.e_px, self.e_mm
        if self.traj is not None:
            for key, value in (("t", t), ("joints", self.j.copy()), ("tip", self.tip.copy()),
                               ("error_px", e_px), ("error_mm", e_mm), ("j3", self.j3)):
                self.traj[key].append(value)
        if self.converged_at is not None:
            if t - self.converged_at[1] >= continue_after - 1e-9:
                return self.run.end("converged", f"converged at t = {self.converged_at[0]:.2f} s",
                                    e_px, e_mm, t, k, t_conv=self.converged_at[0])
        elif e_px < cfg.converge_px:
            self.below_since = t if self.below_since is None else self.below_since
            if t - self.below_since >= cfg.converge_hold - 1e-9:
                if continue_after <= 0:
                    return self.run.end("converged", f"converged at t = {self.below_since:.2f} s",
                                        e_px, e_mm, t, k, t_conv=self.below_since)
                self.converged_at = (self.below_since, t)
                if on_converged is not None:
                    on_converged(t)
        else:
            self.below_since = None
        if e_mm > cfg.diverge_factor * self.e_mm0 and e_mm > self.e_mm0 + 1.0:
            return self.run.end("diverged", f"3-D error {e_mm:.1f} mm > {cfg.diverge_factor:g} x the "
                                f"initial {self.e_mm0:.1f} mm at t = {t:.2f} s", e_px, e_mm, t, k)
        return None

    def servo_command(self, t: float, k: int) -> np.ndarray | SimResult:
        """The command computed from frame k (and under gaze the eyes' one, in effect from the
        next frame); the end of the run (no_progress, command_error) where there is none."""
        if self.gaze is not None:
            tip_seen, target_seen = self.seen(self.tip), self.seen(self.target)
            goal, _ = gaze_goal(tip_seen, target_seen, self.measured_angles, self.K.fx, self.K.fy)
            self.pending_gaze.append(gaze_velocity(self.measured_angles, goal, self.gaze,
                                                   self.gaze_lower, self.gaze_upper))
            self.w_gaze = self.pending_gaze.pop(0)
        e_px, e_mm = self.e_px, self.e_mm
        if self.gaze is not None and not (self.tip_visible and self.target_visible):
            u = np.zeros(3)         # the servo halts (the graph's HALTED_FEATURE_LOST)
            self.restart()
        else:
            obs = Observation(
                I_tip=self.measure(self.uv_tip),
                I_target=self.I_target_clean if self.I_target_clean is not None else self.measure(self.uv_target),
                camera_angles=self.measured_angles, joints=self.j + self.offsets[:3],
                j3=self.j3 + self.offsets[3], intrinsics=self.K, neck=tuple(self.neck))
            try:
                u = np.asarray(self.command(obs), dtype=float)
            except NoProgress as exc:
                return self.run.end("no_progress", f"t = {t:.2f} s: {exc}", e_px, e_mm, t, k)
            except (WorkspaceError, TriangulationError, TableError, np.linalg.LinAlgError) as exc:
                return self.run.end("command_error", f"t = {t:.2f} s: {exc}", e_px, e_mm, t, k)
        if u.shape not in ((3,), (4,)) or not np.all(np.isfinite(u)):
            return self.run.end("command_error", f"t = {t:.2f} s: command not finite: {u}", e_px, e_mm, t, k)
        return u

    def act(self, u: np.ndarray) -> None:
        """One frame of motion: the command of delay_frames ago, cut short of the joint limits
        (core.joint_guard), j3's too, and the cameras' under gaze."""
        cfg, dt = self.cfg, self.dt
        if self.traj is not None:
            self.traj["command"].append(u.copy())
        self.pending.append(u)
        u_now = self.pending.pop(0)
        w_now = float(u_now[3]) if len(u_now) == 4 else 0.0
        u_now = u_now[:3]
        guard = (cfg.joint_limit_margin, cfg.limit_deceleration)
        for _ in range(cfg.substeps):
            self.j = self.j + dt * limit_velocity(self.j, u_now, self.lower, self.upper, dt, *guard)
            if w_now != 0.0:
                self.j3 = self.j3 + dt * float(limit_velocity([self.j3], [w_now], [self.j3_lower],
                                                              [self.j3_upper], dt, *guard)[0])
            if self.gaze is not None:
                self.true_angles = self.true_angles + dt * limit_velocity(
                    self.true_angles, self.w_gaze, self.gaze_lower, self.gaze_upper, dt, *guard)

    def timed_out(self) -> SimResult:
        """The end of a run that reached time_limit: converged if it ran on continue_after past
        the hold, a timeout otherwise (with the joints at a limit named)."""
        cfg, j = self.cfg, self.j
        t_end = self.n_frames * cfg.frame_period
        if self.converged_at is not None:    # continue_after reached past time_limit
            return self.run.end("converged", f"converged at t = {self.converged_at[0]:.2f} s", self.e_px,
                                self.e_mm, t_end, self.n_frames, t_conv=self.converged_at[0])
        edge = cfg.joint_limit_margin + 1e-6
        at_limit = [f"j{i}" for i in range(3) if j[i] <= self.lower[i] + edge or j[i] >= self.upper[i] - edge]
        detail = f"not converged within {cfg.time_limit:g} s (image error {self.e_px:.2f} px)"
        if at_limit:
            detail += f", {', '.join(at_limit)} at a joint limit"
        return self.run.end("timeout", detail, self.e_px, self.e_mm, t_end, self.n_frames)


class J3Servo(LvsModel):
    """The model of lvs_controller with j3_control on: obs -> (j0, j1, j2, j3) [rad/s] by the
    node's LinearVisualServo.step (eq. 10 plus the j3 task and, with params.feed_forward,
    (R'(j3) V + C'(j3)) dj3/dt: core.control.lvs_j3_command). `goal` [rad] is the secondary
    task's posture (clipped to the table's range, as the controller does); set it between
    frames to move j3."""

    def __init__(self, table: LvsTable, params: ServoParams, goal: float | None = None):
        super().__init__(table, dataclasses.replace(params, j3_control=True))
        self.goal = params.j3_goal if goal is None else goal

    @property
    def goal(self) -> float:
        return self.servo.j3_goal

    @goal.setter
    def goal(self, value: float) -> None:
        self.servo.set_j3_goal(value)


@dataclasses.dataclass
class _Run:
    """What a run's result needs beyond how it ended: its initial errors and trajectory."""
    e_px0: float = math.nan
    e_mm0: float = math.nan
    traj: dict | None = None

    def end(self, reason: str, detail: str, e_px: float, e_mm: float, t: float, frames: int,
            t_conv: float | None = None) -> SimResult:
        traj = None if self.traj is None else {k: np.array(v) for k, v in self.traj.items()}
        return SimResult(reason == "converged", reason, detail, float(e_px), float(e_mm), t_conv,
                         float(t), float(self.e_px0), float(self.e_mm0), int(frames), traj)


# ---------- start / target pairs ----------
@dataclasses.dataclass
class Pair:
    start_joints: np.ndarray    # j0..j2 [rad], IK of the start point
    start_xyz: np.ndarray       # base_link [m]
    target_xyz: np.ndarray      # base_link [m]
    target_joints: np.ndarray   # j0..j2 [rad] that reach the target (not given to any servo)
    start_rpp: tuple            # (r [m], phi [rad], psi [rad]) of the start
    target_rpp: tuple


def sample_pairs(model: LegEyeModel, j3: float, n: int, rng: np.random.Generator, region: dict,
                 min_distance: float = 0.020, intrinsics: Intrinsics | None = None,
                 max_tries: int = 100000, min_visible: float = 0.0,
                 rejections: dict | None = None) -> tuple[list[Pair], int]:
    """n start/target pairs sampled uniformly in (r, phi, psi) of region (fit.PAPER_SPHERICAL_REGION
    layout), both reachable by IK at j3, at least min_distance apart, both in both images when
    the cameras fixate their midpoint, and with the tip at the target leaving at least
    min_visible of the tip marker in sight of each camera (core.visibility: the leg's own
    links can hide it; 0 skips the test). Returns the pairs and the number of rejected draws;
    rejections, if given, is filled with the count per reason ("too_close", "unreachable",
    "out_of_view", "hidden")."""
    K = intrinsics or default_intrinsics()
    counts = rejections if rejections is not None else {}
    for reason in ("too_close", "unreachable", "out_of_view", "hidden"):
        counts.setdefault(reason, 0)
    sight = None
    if min_visible > 0.0:
        from .visibility import TipVisibility
        sight = TipVisibility(model)
    lo = np.array([region["r"][0], math.radians(region["phi_deg"][0]), math.radians(region["psi_deg"][0])])
    hi = np.array([region["r"][1], math.radians(region["phi_deg"][1]), math.radians(region["psi_deg"][1])])
    pairs, rejected = [], 0
    for _ in range(max_tries):
        if len(pairs) == n:
            break
        a, b = rng.uniform(lo, hi), rng.uniform(lo, hi)
        ps, pt = model.spherical_to_cartesian(*a), model.spherical_to_cartesian(*b)
        if np.linalg.norm(ps - pt) < min_distance:
            rejected += 1
            counts["too_close"] += 1
            continue
        try:
            js = model.inverse_kinematics(ps, j3)
            jt = model.inverse_kinematics(pt, j3)
            angles = model.fixation_angles(0.5 * (ps + pt))
        except WorkspaceError:
            rejected += 1
            counts["unreachable"] += 1
            continue
        q = model.camera_angles(*angles)
        poses = {side: model.camera_pose(side, q) for side in ("left", "right")}
        if not (_images(poses, K, ps)[1] and _images(poses, K, pt)[1]):
            rejected += 1
            counts["out_of_view"] += 1
            continue
        if sight is not None and min(sight.fractions(jt, j3, q)) < min_visible:
            rejected += 1
            counts["hidden"] += 1
            continue
        pairs.append(Pair(js, ps, pt, jt, tuple(a), tuple(b)))
    if len(pairs) < n:
        raise WorkspaceError(f"only {len(pairs)} of {n} pairs found in {max_tries} draws at "
                             f"j3 = {math.degrees(j3):.1f} deg")
    return pairs, rejected
