"""Linear visual servoing, u = -lambda R(j3) (V - V_d) (eq. 6 and 10), and the servo's states.

LinearVisualServo is the pipeline: it knows nothing of topics. Feed it the newest inputs with
their timestamps at each control step; it returns the joint velocity command and a status.

Beyond the paper: the redundant axis j3 under control. A secondary task moves j3
toward a goal posture, rate-limited (j3_task_velocity), and the motion of j3 is compensated by
the feed-forward that holds the tip still under the table's model j' = R(j3) V + C(j3) (eq. 4-5
form): dj'/dt = (R'(j3) V + C'(j3)) dj3/dt (j3_feed_forward); docs/control.md."""
from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from .lvs_table import LvsTable, TableError

class ServoState(enum.IntEnum):
    """Mirrors the constants of lvs_interfaces/msg/ServoStatus."""
    WAITING = 0
    RUNNING = 1
    CONVERGED = 2
    HALTED_FEATURE_LOST = 3
    HALTED_STALE_INPUT = 4
    HALTED_NOT_FINITE = 5
    HALTED_LIMIT = 6
    HALTED_NO_PROGRESS = 7
    HALTED_ESTOP = 8
    HALTED_COMMAND_CONFLICT = 9

    @property
    def halted(self) -> bool:
        return self.name.startswith("HALTED")


class BridgeHold(enum.IntEnum):
    """Why the bridge holds the leg; mirrors the constants of lvs_interfaces/msg/BridgeHold.
    A reason the servo does not know is a hold as COMMAND_CONFLICT is (the leg is not free)."""
    NONE = 0
    ESTOP = 1
    DISARMED = 2
    COMMAND_CONFLICT = 3


def lvs_control_law(R: np.ndarray, V, V_d, gain: float) -> np.ndarray:
    """Eq. 10: u = -lambda R (V - V_d); V, V_d [rad], gain [1/s], u [rad/s]."""
    return -gain * (np.asarray(R) @ (np.asarray(V, dtype=float) - np.asarray(V_d, dtype=float)))


def lvs_control_law_image(R: np.ndarray, T: np.ndarray, I, I_d, gain: float) -> np.ndarray:
    """Eq. 6 in image form: u = -lambda R T (I - I_d), I = (X^L, X^R, Y^L, Y^R) [px]."""
    return -gain * (np.asarray(R) @ (np.asarray(T) @ (np.asarray(I, float) - np.asarray(I_d, float))))


def j3_task_velocity(j3: float, j3_goal: float, gain: float, max_velocity: float) -> float:
    """The secondary task: dj3/dt = -gain (j3 - j3_goal), clipped to +-max_velocity [rad/s];
    j3, j3_goal [rad], gain [1/s]. A first-order approach, at most max_velocity."""
    w = -gain * (float(j3) - float(j3_goal))
    return float(min(max(w, -max_velocity), max_velocity))


def j3_feed_forward(dR: np.ndarray, dC: np.ndarray, V, j3_rate: float) -> np.ndarray:
    """dj'/dt = (R'(j3) V + C'(j3)) dj3/dt [rad/s]: the j0..j2 velocities that keep the tip
    (V [rad]) where it is under j' = R(j3) V + C(j3) while j3 turns at j3_rate [rad/s]; dR, dC
    the derivatives of the table's interpolation (LvsTable.derivative) [1/rad of R, C]."""
    return (np.asarray(dR) @ np.asarray(V, dtype=float) + np.asarray(dC, dtype=float)) * float(j3_rate)


def saturate_with_j3(u, w: float, max_velocity) -> tuple[np.ndarray, float]:
    """saturate() for the command j0..j2 u [rad/s] with j3's w [rad/s]: scaled by the same
    factor, so that the feed-forward in u still matches w (w's own limit is j3_max_velocity,
    applied by j3_task_velocity)."""
    u = np.asarray(u, dtype=float)
    s = saturate(u, max_velocity)
    if not np.all(np.isfinite(u)) or not math.isfinite(w):
        return np.zeros_like(u), 0.0
    big = int(np.argmax(np.abs(u)))
    ratio = 1.0 if u[big] == 0.0 else s[big] / u[big]
    return s, float(w * ratio)


def lvs_j3_command(table: LvsTable, V, V_d, j3: float, j3_goal: float, gain: float,
                   params: "ServoParams") -> tuple[np.ndarray, float]:
    """Eq. 10 with j3 under control: w = j3_task_velocity(j3, j3_goal, lambda, j3_max_velocity),
    u = -lambda R(j3) (V - V_d) + (R'(j3) V + C'(j3)) w (the second term only with
    feed_forward), both saturated together (saturate_with_j3). j3 is the measured angle [rad];
    returns (u [rad/s] for j0..j2, w [rad/s] for j3). TableError where the table ends."""
    R, _ = table.interpolate(j3, margin=params.j3_margin)
    u = lvs_control_law(R, V, V_d, gain)
    w = j3_task_velocity(j3, j3_goal, params.gain, params.j3_max_velocity)
    if params.feed_forward and w != 0.0:
        dR, dC = table.derivative(j3, margin=params.j3_margin, direction=w)
        u = u + j3_feed_forward(dR, dC, V, w)
    return saturate_with_j3(u, w, params.max_velocity)


def adaptive_gain(x: float, gain_at_zero: float, gain_at_infinity: float, slope_at_zero: float) -> float:
    """ViSP's vpAdaptiveGain: lambda(x) = (l0 - linf) exp(-l0' x / (l0 - linf)) + linf, with
    x = |V - V_d| [rad], l0 = lambda(0) and linf = lambda(inf) [1/s], l0' = dlambda/dx at 0
    [1/(s rad)] in magnitude: a gain that grows as the error shrinks (l0 > linf)."""
    span = gain_at_zero - gain_at_infinity
    if span == 0.0:
        return float(gain_at_zero)
    return float(span * math.exp(-slope_at_zero * x / span) + gain_at_infinity)


class FramePeriod:
    """The camera period [s] as the inputs show it: the median interval between the newest
    distinct stamps (a missed or late frame does not move a median)."""

    def __init__(self, window: int = 15):
        self._stamps: list[float] = []
        self._window = window

    def add(self, stamp: float) -> None:
        if not self._stamps or stamp > self._stamps[-1]:
            self._stamps = (self._stamps + [stamp])[-(self._window + 1):]

    @property
    def seconds(self) -> float | None:
        if len(self._stamps) < 2:
            return None
        return float(np.median(np.diff(self._stamps)))


def check_velocity_limits(max_velocity, name: str = "max_velocity") -> np.ndarray:
    """The limits [rad/s] as an array; ValueError naming `name` unless every one is finite
    and > 0 (a limit <= 0 or NaN/Inf is a configuration error, not "no saturation")."""
    try:
        limits = np.asarray(max_velocity, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {max_velocity!r} is not a list of numbers [rad/s]") from None
    if limits.ndim > 1 or limits.size == 0 or not np.all(np.isfinite(limits)) or not np.all(limits > 0):
        raise ValueError(f"{name} = {np.atleast_1d(limits).tolist()} rad/s: every limit must be "
                         "finite and > 0")
    return limits


_CHECKED_LIMITS: dict = {}


def _checked_limits(max_velocity):
    """check_velocity_limits, remembered for limits given as a number or a list or tuple of
    numbers (what ServoParams and the baselines pass at every step): the limits as a tuple of
    floats, or None where they are not remembered (check_velocity_limits has the say)."""
    if isinstance(max_velocity, (list, tuple)):
        key = tuple(max_velocity)
    elif isinstance(max_velocity, (int, float)) and not isinstance(max_velocity, bool):
        key = (max_velocity,)
    else:
        return None
    try:
        hit = _CHECKED_LIMITS.get(key)
    except TypeError:       # an unhashable element
        return None
    if hit is None:
        limits = check_velocity_limits(max_velocity)    # raises on a bad limit, every time
        if len(_CHECKED_LIMITS) > 64:
            _CHECKED_LIMITS.clear()
        hit = _CHECKED_LIMITS[key] = tuple(float(v) for v in np.atleast_1d(limits))
    return hit


def saturate(u, max_velocity) -> np.ndarray:
    """Scale u [rad/s] down uniformly so that no joint exceeds its limit [rad/s] (a scalar or
    one per joint); the direction is kept. A u with a NaN or Inf gives zeros (hold still);
    a bad limit raises ValueError (check_velocity_limits)."""
    limits = _checked_limits(max_velocity)
    u = np.asarray(u, dtype=float)
    if limits is not None and u.shape == (3,) and len(limits) in (1, 3):
        # the same arithmetic on three floats, without the array machinery
        a, b, c = u.tolist()
        if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
            return np.zeros_like(u)
        la, lb, lc = limits * 3 if len(limits) == 1 else limits
        ratio = max(0.0, abs(a) / la, abs(b) / lb, abs(c) / lc)
        return u / ratio if ratio > 1.0 else u.copy()
    limits = check_velocity_limits(max_velocity)
    if not np.all(np.isfinite(u)):
        return np.zeros_like(u)
    ratio = float(np.max(np.abs(u) / limits, initial=0.0))
    return u / ratio if ratio > 1.0 else u.copy()


# The one statement of each servo parameter's range, (low, high, low_inclusive,
# high_inclusive) with None for unbounded: check_servo_params enforces it here, and the node's
# schema (ros/schemas.py SERVO) declares its parameters' ranges from it.
SERVO_BOUNDS = {
    "gain": (0.0, None, False, True), "max_velocity": (0.0, None, False, True),
    "converge_threshold": (0.0, None, False, True), "converge_hold": (0.0, None, True, True),
    # the newest frame is up to one period old by construction: below 1 every frame is stale
    "stale_frames": (1.0, None, True, True), "j3_margin": (0.0, None, True, True),
    "gain_at_zero": (0.0, None, False, True), "gain_at_infinity": (0.0, None, False, True),
    "slope_at_zero": (0.0, None, True, True), "j3_goal": (-math.pi, math.pi, True, True),
    "j3_max_velocity": (0.0, None, False, True), "progress_frames": (0, None, True, True),
    "progress_ratio": (0.0, 1.0, False, True), "oscillation_reversals": (1, None, True, True),
    # a confidence is the tracker's, in [0, 1]; 0: any found feature may end a run converged
    "min_converge_confidence": (0.0, 1.0, True, True),
}


def within(value: float, bounds) -> bool:
    """value lies in SERVO_BOUNDS-style bounds (low, high, low_inclusive, high_inclusive)."""
    low, high, low_in, high_in = bounds
    if low is not None and (value < low or (value == low and not low_in)):
        return False
    return high is None or value < high or (value == high and high_in)


def describe_bounds(bounds) -> str:
    """'> 0', '>= 1', 'in (0, 1]', ... of SERVO_BOUNDS-style bounds."""
    low, high, low_in, high_in = bounds
    if high is None:
        return f"{'>=' if low_in else '>'} {low:g}"
    return f"in {'[' if low_in else '('}{low:g}, {high:g}{']' if high_in else ')'}"


def check_servo_params(params) -> None:
    """ValueError naming the first parameter of a ServoParams that is out of its range
    (SERVO_BOUNDS)."""
    check_velocity_limits(params.max_velocity)
    if len(params.max_velocity) != 3:
        raise ValueError(f"max_velocity = {list(params.max_velocity)}: one limit per joint j0..j2")
    for name, bounds in SERVO_BOUNDS.items():
        value = getattr(params, name, None)
        if name == "max_velocity" or value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value) or not within(value, bounds):
            raise ValueError(f"{name} = {value!r} must be finite and {describe_bounds(bounds)}")
    if params.gain_at_zero < params.gain_at_infinity:
        raise ValueError(f"gain_at_zero = {params.gain_at_zero!r} must be >= gain_at_infinity = "
                         f"{params.gain_at_infinity!r} (the adaptive gain grows as the error shrinks)")


@dataclasses.dataclass
class ServoInputs:
    """The newest value of every input, with the time it was measured [s]."""
    V: np.ndarray | None = None         # tip (gamma, theta, delta) [rad]
    V_d: np.ndarray | None = None       # target [rad]
    tip_valid: bool = False
    target_valid: bool = False
    tip_detail: str = ""                # why the tip is not valid or unsure (the tracker's or binocular_space's reason)
    target_detail: str = ""
    tip_confidence: float = 1.0         # how sure the tracker is of the tip, in both images, 0..1
    target_confidence: float = 1.0      # the same for the target
    visual_stamp: float = -math.inf
    j3: float | None = None             # [rad]
    j3_stamp: float = -math.inf
    rejected: str = ""                  # why the newest binocular state was refused ("" if it was not)
    conflict: str = ""                  # another writer of the commands, a second bridge ... ("" if none)
    estop: bool = False                 # the emergency stop is pressed
    bridge_hold: int = BridgeHold.NONE  # why the bridge holds the leg (a BridgeHold; NONE: it does not)
    bridge_hold_detail: str = ""        # the bridge's words for it


@dataclasses.dataclass
class ServoOutput:
    command: np.ndarray                 # j0..j2 velocities [rad/s]
    state: ServoState
    error: np.ndarray                   # V - V_d [rad]
    error_norm: float
    j3: float
    detail: str = ""
    j3_command: float = 0.0             # j3 velocity [rad/s] (j3_control; 0 otherwise)


@dataclasses.dataclass
class ServoParams:
    gain: float = 4.0                                   # lambda [1/s], docs/control.md
    max_velocity: tuple = (1.5, 1.5, 1.5)               # [rad/s] per joint j0..j2, docs/control.md
    converge_threshold: float = 0.003                   # |V - V_d| [rad]
    converge_hold: float = 0.3                          # [s] of input time
    stale_frames: float = 8.0                           # camera periods
    j3_margin: float = 0.2                              # [rad] beyond the table's j3 range
    adaptive: bool = False                              # lambda(|V - V_d|) instead of gain
    gain_at_zero: float = 6.0                           # lambda(0) [1/s], docs/control.md
    gain_at_infinity: float = 5.0                       # lambda(inf) [1/s]
    slope_at_zero: float = 100.0                        # |dlambda/dx| at 0 [1/(s rad)]
    j3_control: bool = False                            # command j3 too
    j3_goal: float = 0.0                                # [rad], the secondary task's posture
    j3_max_velocity: float = 0.5                        # [rad/s]
    feed_forward: bool = True                           # (R' V + C') dj3/dt on j0..j2
    progress_frames: int = 90                           # frames; 0: no progress rule
    progress_ratio: float = 0.95                        # the error must fall below this x its value
    oscillation_reversals: int = 4                      # saturated reversals within progress_frames
    min_converge_confidence: float = 1.0                # features less sure than this never end a run CONVERGED

    def gain_for(self, error_norm: float) -> float:
        """lambda [1/s] for an error |V - V_d| [rad]: constant, or ViSP's adaptive form."""
        if not self.adaptive:
            return self.gain
        return adaptive_gain(error_norm, self.gain_at_zero, self.gain_at_infinity, self.slope_at_zero)

    def __post_init__(self):
        check_servo_params(self)


class NoProgress(ValueError):
    """The in-process model's form of HALTED_NO_PROGRESS (core.simulate ends the run)."""


class ProgressMonitor:
    """The rule of a servo that makes no progress: over the last `frames` frames of running
    (each a new image), the error |V - V_d| must fall below `ratio` x its value at the window's
    start, and a command saturated at its limit must not reverse direction (u . u_prev < 0)
    `reversals` times. A run that breaks it has a model that does not fit the robot (a table
    whose R is far off, a sign error, a gain far too high): it will not converge however long
    it runs. check() returns the reason ("" while the run progresses); restart() starts the
    window afresh (the servo calls it below the convergence threshold and whenever it is not
    running)."""

    def __init__(self, frames: int, ratio: float, reversals: int):
        self.frames, self.ratio, self.reversals = int(frames), float(ratio), int(reversals)
        self.restart()

    def restart(self) -> None:
        self._norms: list[float] = []
        self._reversed: list[bool] = []
        self._last_u: np.ndarray | None = None

    def step(self, error, command, params: "ServoParams") -> str:
        """The servo's use of check() for one new frame: error V - V_d [rad], command [rad/s]
        after saturation at params.max_velocity; below params.converge_threshold the window
        restarts. LinearVisualServo and the in-process model (core.baselines) both call it."""
        norm = float(np.linalg.norm(error))
        if norm < params.converge_threshold:
            self.restart()
            return ""
        u = np.asarray(command, dtype=float)[:3]
        saturated = bool(np.max(np.abs(u) / np.asarray(params.max_velocity, float)) >= 1.0 - 1e-9)
        return self.check(norm, u, saturated)

    @classmethod
    def of(cls, params: "ServoParams") -> "ProgressMonitor":
        return cls(params.progress_frames, params.progress_ratio, params.oscillation_reversals)

    def check(self, norm: float, command: np.ndarray, saturated: bool) -> str:
        """One new frame of running with error norm [rad] and command [rad/s]."""
        if self.frames <= 0:
            return ""
        u = np.asarray(command, dtype=float)
        rev = bool(saturated and self._last_u is not None and float(u @ self._last_u) < 0.0)
        self._last_u = u if saturated else None
        self._norms = (self._norms + [float(norm)])[-(self.frames + 1):]
        self._reversed = (self._reversed + [rev])[-self.frames:]
        n = sum(self._reversed)
        if n >= self.reversals:
            return (f"the saturated command reversed {n} times in {len(self._reversed)} frames "
                    f"(at most {self.reversals - 1}): the table or the gain does not fit the robot")
        if len(self._norms) > self.frames:
            start, best = self._norms[0], min(self._norms[1:])
            if best > self.ratio * start:
                return (f"the error did not fall in {self.frames} frames: {best:.4f} rad at best, "
                        f"{start:.4f} rad at the start (it must fall below {self.ratio:g} x that)")
        return ""


def unsure_features(inp: ServoInputs, min_confidence: float) -> str:
    """Why an error under the threshold is not a convergence: each feature the tracker is less
    sure of than min_confidence, with its confidence and the tracker's reason ("not converged:
    target confidence 0.50 (below 1): coarse: ring outline"); '' when both are sure enough."""
    unsure = [f"{name} confidence {c:.2f} (below {min_confidence:g})" + (f": {why}" if why else "")
              for name, c, why in (("tip", inp.tip_confidence, inp.tip_detail),
                                   ("target", inp.target_confidence, inp.target_detail))
              if not c >= min_confidence]     # NaN is not sure (ros.validation refuses it first)
    return "not converged: " + "; ".join(unsure) if unsure else ""


class LinearVisualServo:
    """Stale-input and convergence rules are in the inputs' own time: an input is stale once
    it is older than stale_frames camera periods (the period as the stamps show it), so that a
    slower camera or a busy machine does not need other settings; a late frame holds the leg
    (zero command) without restarting the convergence hold, which counts input time. The hold
    counts only frames whose features the tracker is sure of (unsure_features,
    min_converge_confidence): a coarse feature keeps the servo RUNNING with the reason."""

    def __init__(self, table: LvsTable, params: ServoParams):
        self.table = table
        self.params = params
        self.period = FramePeriod()
        self._below_since: float | None = None
        self.paused = False     # zero commands (WAITING) until unpaused, inputs still checked
        self._R_cache = None    # (table, j3, margin, R) of the last table lookup
        self.j3_goal = self.clip_j3_goal(params.j3_goal)
        self.progress = ProgressMonitor.of(params)
        self._progress_stamp = -math.inf    # the newest frame the progress rule took
        self._no_progress: tuple | None = None   # (reason, V_d) of a no-progress halt: latched

    def clip_j3_goal(self, j3_goal: float) -> float:
        """A j3 goal [rad] within the table's j3 range (beyond it the servo would halt,
        HALTED_LIMIT); ValueError if it is not finite."""
        if not math.isfinite(j3_goal):
            raise ValueError(f"j3_goal = {j3_goal!r} rad is not finite")
        lo, hi = self.table.j3_range
        return float(min(max(j3_goal, lo), hi))

    def set_j3_goal(self, j3_goal: float) -> float:
        """Set the secondary task's goal [rad], clipped to the table's range; returns it."""
        self.j3_goal = self.clip_j3_goal(float(j3_goal))
        return self.j3_goal

    def reset(self) -> None:
        """Forget the convergence hold and a no-progress halt (a new run)."""
        self._below_since = None
        self.progress.restart()
        self._no_progress = None

    def _table_R(self, j3: float, margin: float) -> np.ndarray:
        """R(j3) of eq. 7-9 (LvsTable.interpolate), remembered for the last j3: the redundant
        joint is held still while servoing, so the lookup repeats (the table is not changed in
        place; assigning another table is seen)."""
        key = (self.table, j3, margin)
        cached = self._R_cache
        if cached is not None and cached[0] is key[0] and cached[1] == j3 and cached[2] == margin:
            return cached[3]
        R, _ = self.table.interpolate(j3, margin=margin)
        self._R_cache = (self.table, j3, margin, R)
        return R

    def stale_limit(self) -> float:
        """Age [s] past which an input is stale: stale_frames periods (1/30 s until known)."""
        return self.params.stale_frames * (self.period.seconds or 1.0 / 30.0)

    def step(self, now: float, inp: ServoInputs) -> ServoOutput:
        p = self.params
        zero = np.zeros(3)
        nan3 = np.full(3, np.nan)
        j3 = float("nan") if inp.j3 is None else float(inp.j3)

        def halt(state, detail, error=nan3, keep_hold=False):
            if not keep_hold:
                self._below_since = None
            self.progress.restart()
            norm = float(np.linalg.norm(error)) if np.all(np.isfinite(error)) else float("nan")
            return ServoOutput(zero, state, error, norm, j3, detail)

        hold, why = inp.bridge_hold, inp.bridge_hold_detail
        if inp.estop or hold != BridgeHold.NONE or inp.conflict:
            # the leg is held by someone else: a new run once it is free again
            self._no_progress = None
        if inp.estop or hold == BridgeHold.ESTOP:
            return halt(ServoState.HALTED_ESTOP, "emergency stop (lvs/estop)"
                        + (f"; bridge: {why}" if hold != BridgeHold.NONE else ""))
        if inp.conflict:
            return halt(ServoState.HALTED_COMMAND_CONFLICT, inp.conflict)
        if hold == BridgeHold.DISARMED:
            return halt(ServoState.WAITING, f"bridge: {why}")
        if hold != BridgeHold.NONE:
            return halt(ServoState.HALTED_COMMAND_CONFLICT, f"bridge holds the leg: {why}")
        if inp.rejected:
            return halt(ServoState.HALTED_NOT_FINITE, f"binocular state refused: {inp.rejected}")
        if inp.V is None or inp.V_d is None or inp.j3 is None:
            missing = [n for n, v in (("binocular state", inp.V), ("joint states", inp.j3)) if v is None]
            return halt(ServoState.WAITING, "waiting for " + " and ".join(missing))
        self.period.add(inp.visual_stamp)
        if not inp.tip_valid or not inp.target_valid:
            lost = [(n, why) for n, ok, why in (("tip", inp.tip_valid, inp.tip_detail),
                                                ("target", inp.target_valid, inp.target_detail)) if not ok]
            if not any(why for _, why in lost):
                return halt(ServoState.HALTED_FEATURE_LOST, " and ".join(n for n, _ in lost) + " not seen in both images")
            if len(lost) == 2 and lost[0][1] == lost[1][1]:     # one reason for both (binocular_space's)
                return halt(ServoState.HALTED_FEATURE_LOST, f"tip and target lost: {lost[0][1]}")
            return halt(ServoState.HALTED_FEATURE_LOST, "; ".join(
                f"{n} lost: {why}" if why else f"{n} not seen in both images" for n, why in lost))
        limit = self.stale_limit()
        for name, stamp in (("binocular state", inp.visual_stamp), ("joint states", inp.j3_stamp)):
            age = now - stamp
            if not math.isfinite(age) or age > limit:
                return halt(ServoState.HALTED_STALE_INPUT,
                            f"{name} is {age:.3f} s old (limit {p.stale_frames:g} frames = {limit:.3f} s)",
                            keep_hold=True)
        values = np.concatenate([inp.V, inp.V_d, [inp.j3]])
        if not np.all(np.isfinite(values)):
            return halt(ServoState.HALTED_NOT_FINITE, "NaN or Inf in V, V_d or j3")
        error = np.asarray(inp.V, float) - np.asarray(inp.V_d, float)
        try:
            R = self._table_R(j3, p.j3_margin)
        except TableError as exc:
            return halt(ServoState.HALTED_LIMIT, str(exc), error)
        norm = math.sqrt(error.dot(error))  # = np.linalg.norm(error), bit for bit
        if self.paused:
            return halt(ServoState.WAITING, "paused (call ~/pause with data: false)", error)
        if self._no_progress is not None:
            reason, goal = self._no_progress
            if np.linalg.norm(np.asarray(inp.V_d, float) - goal) <= p.converge_threshold:
                return halt(ServoState.HALTED_NO_PROGRESS, reason, error)
            self._no_progress = None        # a new target: a new run
        j3_command = 0.0
        if p.j3_control:
            command, j3_command = lvs_j3_command(self.table, inp.V, inp.V_d, j3, self.j3_goal,
                                                 p.gain_for(norm), p)
        else:
            command = saturate(lvs_control_law(R, inp.V, inp.V_d, p.gain_for(norm)), p.max_velocity)
        # converged: |V - V_d| under the threshold for the hold, on features the tracker is sure
        # of (a coarse find is millimetres off: the servo keeps servoing on it, never converged)
        unsure = unsure_features(inp, p.min_converge_confidence) if norm < p.converge_threshold else ""
        if norm < p.converge_threshold and not unsure:
            if self._below_since is None:
                self._below_since = inp.visual_stamp
            held = inp.visual_stamp - self._below_since >= p.converge_hold - 1e-9
            state = ServoState.CONVERGED if held else ServoState.RUNNING
        else:
            self._below_since = None
            state = ServoState.RUNNING
        if inp.visual_stamp > self._progress_stamp:     # a new frame (not a watchdog step)
            self._progress_stamp = inp.visual_stamp
            reason = self.progress.step(error, command, p)
            if reason:
                self._no_progress = (reason, np.array(inp.V_d, dtype=float))
                return halt(ServoState.HALTED_NO_PROGRESS, reason, error)
        return ServoOutput(command, state, error, norm, j3, unsure, j3_command=j3_command)
