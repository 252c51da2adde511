"""Checks of every message the nodes take, before any of it is used.

One validator per message type; each returns a Check: `ok` and a one-line `reason`. They read
the message's fields only (a rosidl message, or any object with the same attributes), never
raise on a malformed message, and need no rclpy. Stamps are checked by a StampGate per
subscription: neither older than a limit nor ahead of the clock beyond a tolerance, and
strictly increasing.

A node turns a rejection into a counted, rate-limited warning with RejectionLog (it needs a
logger, nothing else), and wraps each callback in `guarded` so that no exception ends it:

    self.rejects = validation.RejectionLog(self.get_logger())
    self.joints_gate = validation.StampGate(max_age=0.5, future_tolerance=0.05)

    def on_joints(self, msg):
        check = validation.joint_state(msg, self.names) and self.joints_gate.admit(msg.header.stamp, self.now())
        if not self.rejects.accept("joint_states", check):
            return
        q = validation.joint_values(msg, self.names)
"""
from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import time

import numpy as np

from ..core.calibration import MODELS as DISTORTION_MODELS


@dataclasses.dataclass(frozen=True)
class Check:
    """The verdict on one message: ok, or a one-line reason why not."""
    ok: bool
    reason: str = ""

    def __bool__(self) -> bool:
        return self.ok


OK = Check(True)


def bad(reason: str) -> Check:
    return Check(False, reason)


def _never_raises(fn):
    """A validator that meets a message it cannot even read says so instead of raising."""
    @functools.wraps(fn)
    def wrapper(*args, **kw):
        try:
            return fn(*args, **kw)
        except Exception as exc:  # noqa: BLE001 - any malformed field is a rejection
            return bad(f"malformed message ({type(exc).__name__}: {exc})")
    return wrapper


def _is_int(v) -> bool:
    return isinstance(v, numbers.Integral) and not isinstance(v, bool)


def _is_bool(v) -> bool:
    return isinstance(v, (bool, np.bool_))


def _floats(values, what: str, n: int | None = None) -> tuple[np.ndarray | None, str]:
    """values as a float array (and of length n), or None and the reason."""
    if isinstance(values, (str, bytes)):
        return None, f"{what} is not a list of numbers"
    try:
        seq = list(values)
    except TypeError:
        return None, f"{what} is not a list of numbers"
    if any(isinstance(v, (bool, np.bool_, str, bytes)) for v in seq):
        return None, f"{what} is not a list of numbers"
    try:
        arr = np.array(seq, dtype=float)
    except (TypeError, ValueError):
        return None, f"{what} is not a list of numbers"
    if arr.ndim != 1:
        return None, f"{what} is not a flat list of numbers"
    if n is not None and arr.size != n:
        return None, f"{what} has {arr.size} values, expected {n}"
    return arr, ""


def _fmt(values) -> str:
    return "[" + ", ".join(f"{v:g}" for v in values) + "]"


# ---------- stamps ----------

def stamp_seconds(stamp) -> float:
    """builtin_interfaces/Time (sec, nanosec) or a number, in seconds; ValueError if malformed."""
    if isinstance(stamp, numbers.Real) and not isinstance(stamp, bool):
        return float(stamp)
    sec, nanosec = stamp.sec, stamp.nanosec
    if not (_is_int(sec) and _is_int(nanosec)) or not 0 <= nanosec < 1_000_000_000 or sec < 0:
        raise ValueError(f"stamp sec={sec!r} nanosec={nanosec!r} is not a time")
    return sec + nanosec * 1e-9


@_never_raises
def stamp_age(stamp, now: float, max_age: float, future_tolerance: float) -> Check:
    """The stamp [s] is at most max_age [s] older and future_tolerance [s] newer than now [s]."""
    t = stamp_seconds(stamp)
    if not math.isfinite(t):
        return bad(f"stamp {t} is not finite")
    age = now - t
    if age > max_age:
        return bad(f"stamp is {age:.3f} s old (limit {max_age:.3f} s)")
    if -age > future_tolerance:
        return bad(f"stamp is {-age:.3f} s in the future (tolerance {future_tolerance:.3f} s)")
    return OK


class StampGate:
    """One per subscription: admits a stamp that is recent (stamp_age) and newer than the last
    admitted one (or equal to it with allow_repeat). A clock that went back (a simulation
    reset: the last stamp is now further ahead than the tolerance) restarts the order."""

    def __init__(self, max_age: float, future_tolerance: float, allow_repeat: bool = False):
        if not (max_age > 0):   # inf: no age limit (e.g. a latched CameraInfo)
            raise ValueError(f"stamp max_age = {max_age} s must be > 0")
        if not (math.isfinite(future_tolerance) and future_tolerance >= 0):
            raise ValueError(f"stamp future_tolerance = {future_tolerance} s must be finite and >= 0")
        self.max_age = float(max_age)
        self.future_tolerance = float(future_tolerance)
        self.allow_repeat = allow_repeat
        self.last: float | None = None

    def check(self, stamp, now: float) -> Check:
        """The verdict without taking the stamp."""
        age = stamp_age(stamp, now, self.max_age, self.future_tolerance)
        if not age:
            return age
        t = stamp_seconds(stamp)
        last = self.last
        if last is not None and last - now > self.future_tolerance:
            last = None                                   # the clock went back
        if last is not None and (t < last or (t == last and not self.allow_repeat)):
            word = "repeats" if t == last else "is older than"
            return bad(f"stamp {t:.6f} s {word} the last one taken ({last:.6f} s)")
        return OK

    def admit(self, stamp, now: float) -> Check:
        """check(), and on success the stamp becomes the last one."""
        verdict = self.check(stamp, now)
        if verdict:
            self.last = stamp_seconds(stamp)
        return verdict

    def reset(self) -> None:
        self.last = None


# ---------- sensor_msgs/JointState (joint states and velocity commands) ----------

JOINT_FIELDS = ("position", "velocity", "effort")


@_never_raises
def joint_state(msg, names=(), position: bool = True, velocity: bool = False,
                effort: bool = False) -> Check:
    """A JointState whose arrays each have one value per name or none (the message's rule),
    with the fields asked for present, every joint of `names` in it once, and the values the
    node will use (of `names` in the asked fields; all of them when `names` is empty) finite."""
    got = list(msg.name)
    if not all(isinstance(n, str) and n for n in got):
        return bad("a joint name is empty or not a string")
    seen = set()
    for n in got:
        if n in seen:
            return bad(f"joint {n!r} is named twice")
        seen.add(n)
    missing = [n for n in names if n not in seen]
    if missing:
        return bad(f"no joint named {', '.join(map(repr, missing))} (got {got})")
    wanted = {"position": position, "velocity": velocity, "effort": effort}
    index = [got.index(n) for n in names] if names else list(range(len(got)))
    for field in JOINT_FIELDS:
        values, reason = _floats(getattr(msg, field), field)
        if values is None:
            return bad(reason)
        if values.size not in (0, len(got)) or (wanted[field] and values.size != len(got)):
            need = f"{len(got)}" if wanted[field] else f"0 or {len(got)}"
            return bad(f"{field} has {values.size} values for {len(got)} names (need {need})")
        if wanted[field]:
            used = values[index]
            if not np.all(np.isfinite(used)):
                who = [got[i] for i, v in zip(index, used) if not math.isfinite(v)]
                return bad(f"{field} of {', '.join(who)} is not finite")
    return OK


def joint_command(msg, names) -> Check:
    """A velocity command: a JointState with a finite velocity for every joint of `names`."""
    return joint_state(msg, names, position=False, velocity=True)


def joint_values(msg, names, field: str = "position") -> np.ndarray:
    """The values of `names` in msg.<field>, in that order (after joint_state said ok)."""
    got = list(msg.name)
    values = getattr(msg, field)
    return np.array([float(values[got.index(n)]) for n in names])


# ---------- sensor_msgs/Image ----------

# bytes per pixel of the encodings of sensor_msgs/image_encodings.hpp that a node may meet
ENCODING_BYTES = {
    "rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1, "mono16": 2,
    "rgb16": 6, "bgr16": 6, "rgba16": 8, "bgra16": 8,
    "8UC1": 1, "8UC2": 2, "8UC3": 3, "8UC4": 4, "16UC1": 2, "16UC3": 6, "32FC1": 4, "32FC3": 12,
    "bayer_rggb8": 1, "bayer_bggr8": 1, "bayer_gbrg8": 1, "bayer_grbg8": 1, "yuv422": 2,
}


@_never_raises
def image(msg, encodings=None, max_pixels: int | None = None) -> Check:
    """An Image with a known encoding (one of `encodings` if given), height and width > 0
    (at most max_pixels), is_bigendian 0 or 1, step >= width x bytes per pixel, and exactly
    height x step bytes of data."""
    h, w, step, enc = msg.height, msg.width, msg.step, msg.encoding
    if not (_is_int(h) and _is_int(w) and _is_int(step)):
        return bad(f"height {h!r}, width {w!r}, step {step!r} must be integers")
    if h <= 0 or w <= 0:
        return bad(f"empty image: {w} x {h}")
    if max_pixels is not None and w * h > max_pixels:
        return bad(f"{w} x {h} image is larger than {max_pixels} pixels")
    if not isinstance(enc, str) or enc not in ENCODING_BYTES:
        return bad(f"unknown encoding {enc!r}")
    if encodings is not None and enc not in encodings:
        return bad(f"encoding {enc!r} is not supported (supported: {', '.join(encodings)})")
    if msg.is_bigendian not in (0, 1):
        return bad(f"is_bigendian = {msg.is_bigendian!r} (0 or 1)")
    row = w * ENCODING_BYTES[enc]
    if step < row:
        return bad(f"step {step} < width {w} x {ENCODING_BYTES[enc]} bytes ({enc})")
    size = len(msg.data)
    if size != h * step:
        word = "short" if size < h * step else "long"
        return bad(f"data is {word}: {size} bytes for {h} rows of step {step} ({h * step})")
    return OK


# ---------- sensor_msgs/CameraInfo ----------

@_never_raises
def camera_info(msg) -> Check:
    """A CameraInfo of width and height > 0 whose K is a camera matrix [fx s cx; 0 fy cy;
    0 0 1] with fx, fy > 0, all finite, the principal point inside the image, and finite
    D, R and P."""
    w, h = msg.width, msg.height
    if not (_is_int(w) and _is_int(h)) or w <= 0 or h <= 0:
        return bad(f"image size {w!r} x {h!r} must be positive integers")
    k, reason = _floats(msg.k, "K", 9)
    if k is None:
        return bad(reason)
    if not np.all(np.isfinite(k)):
        return bad(f"K is not finite: {_fmt(k)}")
    if k[0] <= 0 or k[4] <= 0:
        return bad(f"K has fx = {k[0]:g}, fy = {k[4]:g}: both must be > 0")
    if k[3] != 0 or k[6] != 0 or k[7] != 0 or k[8] != 1:
        return bad(f"K is not a camera matrix (rows 2-3 must be [0 fy cy], [0 0 1]): {_fmt(k)}")
    if not (-0.5 <= k[2] <= w - 0.5 and -0.5 <= k[5] <= h - 0.5):
        return bad(f"principal point ({k[2]:g}, {k[5]:g}) is outside the {w} x {h} image")
    for field, n in (("d", None), ("r", 9), ("p", 12)):
        values, reason = _floats(getattr(msg, field), field.upper(), n)
        if values is None:
            return bad(reason)
        if not np.all(np.isfinite(values)):
            return bad(f"{field.upper()} is not finite: {_fmt(values)}")
    d = [float(v) for v in msg.d]
    if any(d) and len(d) not in DISTORTION_MODELS.get(msg.distortion_model, ()):
        return bad(f"D of {len(d)} coefficients for distortion_model {msg.distortion_model!r} "
                   f"(plumb_bob 5, rational_polynomial 8, equidistant 4)")
    return OK


def _confidences(values, what: str, n: int) -> tuple[np.ndarray | None, str]:
    """n tracker confidences, each in [0, 1] (NaN is not), or None and the reason."""
    c, reason = _floats(values, what, n)
    if c is None:
        return None, reason
    if not np.all((c >= 0.0) & (c <= 1.0)):
        return None, f"{what} {_fmt(c)} must be in [0, 1]"
    return c, ""


# ---------- lvs_interfaces/StereoFeatures ----------

@_never_raises
def stereo_features(msg, image_sizes=None) -> Check:
    """A StereoFeatures whose tip and target are 4 numbers (u_L, u_R, v_L, v_R), found flags
    2 booleans, areas 2 finite numbers >= 0; a point found in an image has finite
    coordinates (inside that image when image_sizes = ((w_L, h_L), (w_R, h_R)) is given) and
    an area > 0."""
    for name in ("tip", "target"):
        uv, reason = _floats(getattr(msg, name), name, 4)
        if uv is None:
            return bad(reason)
        found = list(getattr(msg, f"{name}_found"))
        if len(found) != 2 or not all(_is_bool(f) for f in found):
            return bad(f"{name}_found must be 2 booleans, got {found!r}")
        area, reason = _floats(getattr(msg, f"{name}_area"), f"{name}_area", 2)
        if area is None:
            return bad(reason)
        if not np.all(np.isfinite(area)) or np.any(area < 0):
            return bad(f"{name}_area {_fmt(area)} must be finite and >= 0")
        confidence, reason = _confidences(getattr(msg, f"{name}_confidence"), f"{name}_confidence", 2)
        if confidence is None:
            return bad(reason)
        for s, side in enumerate(("left", "right")):
            if not found[s]:
                continue
            u, v = uv[s], uv[2 + s]
            if not (math.isfinite(u) and math.isfinite(v)):
                return bad(f"{name} found in the {side} image at a non-finite ({u}, {v}) px")
            if area[s] <= 0:
                return bad(f"{name} found in the {side} image with area {area[s]:g}")
            if image_sizes is not None:
                w, h = image_sizes[s]
                if not (-0.5 <= u <= w - 0.5 and -0.5 <= v <= h - 0.5):
                    return bad(f"{name} at ({u:g}, {v:g}) px is outside the {side} {w} x {h} image")
    return OK


# ---------- lvs_interfaces/BinocularState ----------

@_never_raises
def binocular_state(msg) -> Check:
    """A BinocularState whose tip, target and camera_angles are 3 numbers, valid flags
    booleans, confidences in [0, 1], a point flagged valid finite with every angle in [-pi,
    pi], and the camera angles finite whenever a point is valid (a state with no valid point
    may be all NaN)."""
    valid = {}
    for name in ("tip", "target"):
        flag = getattr(msg, f"{name}_valid")
        if not _is_bool(flag):
            return bad(f"{name}_valid must be a boolean, got {flag!r}")
        V, reason = _floats(getattr(msg, name), name, 3)
        if V is None:
            return bad(reason)
        valid[name] = bool(flag)
        if flag and not np.all(np.isfinite(V)):
            return bad(f"{name} is flagged valid but is not finite: {_fmt(V)}")
        if flag and np.any(np.abs(V) > math.pi):
            return bad(f"{name} {_fmt(V)} rad has an angle beyond pi")
        confidence, reason = _confidences([getattr(msg, f"{name}_confidence")], f"{name}_confidence", 1)
        if confidence is None:
            return bad(reason)
    angles, reason = _floats(msg.camera_angles, "camera_angles", 3)
    if angles is None:
        return bad(reason)
    if any(valid.values()) and not np.all(np.isfinite(angles)):
        return bad(f"camera_angles are not finite: {_fmt(angles)}")
    return OK


# ---------- geometry_msgs/PointStamped ----------

@_never_raises
def point_stamped(msg, frame_id: str | None = None, max_norm: float | None = None) -> Check:
    """A PointStamped with a finite point (of norm <= max_norm [m] if given) in frame_id
    (when given; an empty frame_id is refused then)."""
    p, reason = _floats((msg.point.x, msg.point.y, msg.point.z), "point", 3)
    if p is None:
        return bad(reason)
    if not np.all(np.isfinite(p)):
        return bad(f"point {_fmt(p)} is not finite")
    if max_norm is not None and np.linalg.norm(p) > max_norm:
        return bad(f"point {_fmt(p)} m is further than {max_norm:g} m")
    if frame_id is not None and msg.header.frame_id != frame_id:
        return bad(f"point is in frame {msg.header.frame_id!r}, expected {frame_id!r}")
    return OK


# ---------- node side: counted, rate-limited warnings; callbacks that cannot die ----------

class RejectionLog:
    """Counts the rejected messages per topic and warns on `logger` (anything with
    .warning(str)) at most once per `period` [s] of `clock` per topic, with the counts."""

    def __init__(self, logger, period: float = 5.0, clock=time.monotonic):
        self.logger, self.period, self.clock = logger, period, clock
        self.counts: dict[str, int] = {}
        self._last: dict[str, float] = {}
        self._unsaid: dict[str, int] = {}

    def accept(self, topic: str, check: Check) -> bool:
        """check.ok; a rejection is counted and (rate-limited) logged."""
        if check:
            return True
        self.reject(topic, check.reason)
        return False

    def reject(self, topic: str, reason: str) -> None:
        n = self.counts[topic] = self.counts.get(topic, 0) + 1
        self._unsaid[topic] = self._unsaid.get(topic, 0) + 1
        now = self.clock()
        last = self._last.get(topic)
        if last is not None and now - last < self.period:
            return
        unsaid = self._unsaid.pop(topic)
        since = f", {unsaid} since the last warning" if last is not None and unsaid > 1 else ""
        self.logger.warning(f"{topic}: message rejected ({n} so far{since}): {reason}")
        self._last[topic] = now


def guarded(callback, rejects: RejectionLog, topic: str):
    """callback(msg), with any exception it raises counted and logged as a rejection of the
    message instead of ending the node."""
    @functools.wraps(callback)
    def wrapper(msg):
        try:
            return callback(msg)
        except Exception as exc:  # noqa: BLE001 - the node outlives any message
            rejects.reject(topic, f"callback failed ({type(exc).__name__}: {exc})")
            return None
    return wrapper
