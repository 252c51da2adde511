"""What the joint bridge enforces on every velocity command, whatever drives the robot:
the URDF's velocity and position limits, and a command timeout (as MoveIt Servo's
incoming_command_timeout).

Per physics step of dt [s] the bridge calls

    u = safe_velocity(q, guard.velocity(now), limits, dt, margin, deceleration)

a pure function of the measured positions q [rad] and the newest command [rad/s]. It
  1. holds still (zeros) if the command or a position is not finite,
  2. scales the command down uniformly so that no joint exceeds its URDF velocity limit
     (the direction of the command is kept, as in the controller's saturation),
  3. stops each joint short of its position limits, as MoveIt Servo's joint_limit_margin: a
     joint within `margin` of a limit gets no velocity toward it; further out, the velocity
     toward the limit is cut so that (a) the step q + u dt does not enter the margin and (b) a
     motor that can brake at `deceleration` [rad/s^2] stops before the margin's edge. (b) is
     what the step alone cannot give: a force-limited velocity motor (PyBullet's, a real
     servo's) does not stop from 3 rad/s in one 1/240 s step, so a joint commanded to stop
     at the limit overshoots it. Motion away from a limit is never cut.
"""
from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np


DEFAULT_MARGIN = 0.02          # [rad] kept from every position limit (joint_limit_margin)
DEFAULT_DECELERATION = 20.0    # [rad/s^2] the braking the guard relies on near a limit


@dataclasses.dataclass(frozen=True)
class JointLimits:
    """Position [rad] and velocity [rad/s] limits of the guarded joints, in command order."""
    names: tuple
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray

    def __post_init__(self):
        n = len(self.names)
        for field in ("lower", "upper", "velocity"):
            value = np.asarray(getattr(self, field), dtype=float)
            if value.shape != (n,):
                raise ValueError(f"joint limits: {field} has shape {value.shape} for {n} joints")
            object.__setattr__(self, field, value)
        for k, name in enumerate(self.names):
            lo, hi, v = self.lower[k], self.upper[k], self.velocity[k]
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ValueError(f"joint {name!r}: position limits [{lo}, {hi}] rad are not a "
                                 "finite range (the guard needs both limits)")
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"joint {name!r}: velocity limit {v} rad/s is not finite and > 0")

    @functools.cached_property
    def floats(self) -> tuple[list, list, list]:
        """(lower, upper, velocity) as lists of Python floats (safe_velocity's per-step path)."""
        return self.lower.tolist(), self.upper.tolist(), self.velocity.tolist()

    @classmethod
    def from_robot(cls, robot, names) -> "JointLimits":
        """From a urdf_model.RobotModel: each joint's <limit lower upper velocity>."""
        joints = [robot.joint(n) for n in names]
        return cls(tuple(names), np.array([j.lower for j in joints]),
                   np.array([j.upper for j in joints]), np.array([j.velocity for j in joints]))


def check_guard_params(limits: JointLimits, dt: float, margin: float, deceleration: float) -> None:
    """ValueError, with the name of the bad value, unless dt > 0, 0 <= margin < half of every
    joint's range, deceleration > 0 (all finite; deceleration may be inf: the step only)."""
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"joint guard: step dt = {dt} s must be finite and > 0")
    if not (math.isfinite(margin) and margin >= 0):
        raise ValueError(f"joint guard: margin = {margin} rad must be finite and >= 0")
    narrow = [n for n, lo, hi in zip(limits.names, limits.lower, limits.upper) if 2 * margin >= hi - lo]
    if narrow:
        raise ValueError(f"joint guard: margin = {margin} rad leaves no range for {narrow}")
    if not (deceleration > 0):   # also refuses NaN
        raise ValueError(f"joint guard: deceleration = {deceleration} rad/s^2 must be > 0")


def braking_speed(room, dt: float, deceleration: float = math.inf) -> np.ndarray:
    """Largest speed [rad/s] toward a limit `room` [rad] away such that the next step of dt [s]
    stays within the room and, braking at `deceleration` [rad/s^2] a dt per step from the step
    after, the joint stops within it. That distance is at most v dt + v^2 / (2 a) (the steps
    v dt, (v - a dt) dt, ... summed, bounded by their first term plus their integral), so
    v = -a dt + sqrt((a dt)^2 + 2 a room), and never more than room / dt. Any shape of room;
    each value by _braking_speed, the one formula."""
    room = np.asarray(room, dtype=float)
    return np.array([_braking_speed(r, dt, deceleration) for r in room.ravel().tolist()]).reshape(room.shape)


def limit_velocity(q, u, lower, upper, dt: float, margin: float = 0.0,
                   deceleration: float = math.inf) -> np.ndarray:
    """Velocities u [rad/s] for joints at q [rad], cut so that a step of dt [s] does not come
    closer than `margin` [rad] to a limit (nor, with a finite `deceleration` [rad/s^2], would
    braking from it): a joint within the margin (or beyond a limit) may only move back inside.
    With the defaults, the step alone: q + u dt stays within [lower, upper]. The arrays
    broadcast; each joint by _limited, as the bridge's safe_velocity. NaN where q or u is not
    finite (safe_velocity holds still there instead)."""
    q, u, lower, upper = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (q, u, lower, upper)))
    out = np.array(_limited(q.ravel().tolist(), u.ravel().tolist(), lower.ravel().tolist(),
                            upper.ravel().tolist(), dt, margin, deceleration)).reshape(q.shape)
    out[~(np.isfinite(q) & np.isfinite(u))] = np.nan
    return out


def safe_velocity(q, u, limits: JointLimits, dt: float, margin: float = DEFAULT_MARGIN,
                  deceleration: float = DEFAULT_DECELERATION) -> np.ndarray:
    """The velocities [rad/s] to command for the next step of dt [s] from positions q [rad],
    for the command u [rad/s] (one value per joint of `limits`). Pure; never raises on bad
    values of q or u (zeros: hold still); raises ValueError on a bad dt, margin or
    deceleration (a configuration error) or on arrays of the wrong length."""
    check_guard_params(limits, dt, margin, deceleration)
    n = len(limits.names)
    q, u = np.asarray(q, dtype=float), np.asarray(u, dtype=float)
    if q.shape != (n,) or u.shape != (n,):
        raise ValueError(f"joint guard: {n} joints, got q of shape {q.shape} and u of shape {u.shape}")
    qs, us = q.tolist(), u.tolist()
    if not (all(map(math.isfinite, qs)) and all(map(math.isfinite, us))):
        return np.zeros(n)
    return np.array(_saturated_limited(qs, us, limits, dt, margin, deceleration))


def _braking_speed(room: float, dt: float, deceleration: float) -> float:
    """braking_speed of one joint, on floats: the formula itself."""
    room = max(room, 0.0)
    step = room / dt
    if math.isinf(deceleration):
        return step
    a = float(deceleration)
    return min(step, -a * dt + math.sqrt((a * dt) ** 2 + 2 * a * room))


def _limited(q: list, u: list, lower: list, upper: list, dt: float, margin: float,
             deceleration: float) -> list:
    """limit_velocity on lists of floats: each joint's velocity clipped to the braking speeds
    toward its upper and its lower limit."""
    out = []
    for qi, ui, lo, hi in zip(q, u, lower, upper):
        up = _braking_speed(hi - margin - qi, dt, deceleration)
        down = _braking_speed(qi - (lo + margin), dt, deceleration)
        out.append(min(max(ui, -down), up))     # np.clip(u, -down, up)
    return out


def _saturated_limited(q: list, u: list, limits: JointLimits, dt: float, margin: float,
                       deceleration: float) -> list:
    """saturate(u, limits.velocity), then limit_velocity, for finite q and u, on Python
    floats: at a fraction of array code's cost for the few joints of a leg or a head 240
    times a second (test_joint_guard compares it with that array code, bit for bit)."""
    lower, upper, velocity = limits.floats
    ratio = max(0.0, *(abs(x) / v for x, v in zip(u, velocity)))
    if ratio > 1.0:
        u = [x / ratio for x in u]
    return _limited(q, u, lower, upper, dt, margin, deceleration)


class CommandGuard:
    """Holds the newest velocity command; zero once it is older than `timeout` [s], when the
    clock went back past it, or after a command that is not finite or of the wrong length."""

    def __init__(self, n: int, timeout: float):
        if not (isinstance(n, int) and n > 0):
            raise ValueError(f"command guard: number of joints {n!r} must be a positive integer")
        if not (math.isfinite(timeout) and timeout > 0):
            raise ValueError(f"command timeout = {timeout} s must be finite and > 0")
        self.n = n
        self.timeout = float(timeout)
        self._command = np.zeros(n)
        self._stamp = -math.inf
        self.rejected = 0
        self.last_error = ""

    def set(self, now: float, velocities) -> bool:
        """Take a command [rad/s] received at `now` [s]; False (and hold still) if it is bad."""
        try:
            v = np.asarray(velocities, dtype=float)
        except (TypeError, ValueError):
            v = None
        if v is None or v.shape != (self.n,):
            self.last_error = f"command of shape {getattr(v, 'shape', '?')} for {self.n} joints"
        elif not np.all(np.isfinite(v)):
            self.last_error = "non-finite velocity command"
        elif not math.isfinite(now):
            self.last_error = f"command received at a non-finite time {now}"
        else:
            self._command, self._stamp = v.copy(), float(now)
            return True
        self.rejected += 1
        self._command, self._stamp = np.zeros(self.n), -math.inf
        return False

    def timed_out(self, now: float) -> bool:
        age = now - self._stamp
        return not (0.0 <= age <= self.timeout)

    def velocity(self, now: float) -> np.ndarray:
        return np.zeros(self.n) if self.timed_out(now) else self._command.copy()
