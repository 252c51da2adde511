"""What every lvs_ros node shares: default topic names, QoS, stamps, publishing at shutdown, main()."""
from __future__ import annotations

import os
import signal
import sys
import threading

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..process import EXECUTOR_ENV, EXECUTORS

# Default topic names, relative so that a namespace or a remap moves them.
LEFT_IMAGE = "stereo/left/image_raw"
LEFT_INFO = "stereo/left/camera_info"
RIGHT_IMAGE = "stereo/right/image_raw"
RIGHT_INFO = "stereo/right/camera_info"
FEATURES = "lvs/features"                 # lvs_interfaces/StereoFeatures
BINOCULAR = "lvs/binocular"               # lvs_interfaces/BinocularState
COMMAND = "lvs/joint_velocity_command"    # sensor_msgs/JointState, velocity of j0..j2
GAZE_COMMAND = "lvs/gaze_command"          # sensor_msgs/JointState, velocity of the camera joints
STATUS = "lvs/servo_status"               # lvs_interfaces/ServoStatus
JOINT_STATES = "joint_states"             # sensor_msgs/JointState
TARGET_POSITION = "lvs/target_position"   # geometry_msgs/PointStamped, base_link
ESTOP = "lvs/estop"                       # std_msgs/Bool: true stops the leg (latched)
BRIDGE_HOLD = "lvs/bridge_hold"           # lvs_interfaces/BridgeHold: why hoap1_bridge holds the leg (latched)
DIAGNOSTICS = "/diagnostics"              # diagnostic_msgs/DiagnosticArray (absolute, as in ROS)
DIAGNOSTICS_PERIOD = 1.0                  # [s, node clock] diagnostic_updater's default period

# Images: reliable with a short queue (a stale frame is worth less than the next one). With
# Fast DDS's default 512 KB shared-memory segment, 640x480 frames fall back to UDP fragments and
# a best-effort reader loses many; the shipped profile (config/fastdds_single_host.xml) holds a
# 640x480 stereo pair in shared memory; docs/bench.md measures the levers.
IMAGE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=2,
                       reliability=ReliabilityPolicy.RELIABLE)
STREAM_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE)
# A state that must not be missed (the emergency stop, the bridge's hold): reliable and
# transient-local (a node that starts late, or restarts, gets the newest at once), the newest only.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
ESTOP_QOS = LATCHED_QOS
# Readers that record what they watch (the experiments' GraphSession, the tests' monitors): a
# deep reader queue, so that a monitor that falls behind a lockstep graph running as fast as
# the machine allows (the graph does not wait for it) takes every sample late rather than
# losing the oldest. A reliable reader matches the reliable writers above; the depth is the
# reader's own.
RECORD_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                        reliability=ReliabilityPolicy.RELIABLE)
# CameraInfo: the publisher (stereo_camera) and every subscriber (binocular_space, the bench's
# monitor, the tests) use this one profile. Reliable and volatile like the images, so that any
# reliable or best-effort reader matches it, but with the depth of the small streams: a reliable
# writer keeping only 2 samples drops those a busy reader has not acknowledged yet (docs/bench.md
# section 2). One CameraInfo is under 1 KB.
CAMERA_INFO_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                             reliability=ReliabilityPolicy.RELIABLE)


class CameraInfoReader:
    """One camera's CameraInfo, subscribed raw: read(raw) gives (stamp, check, intrinsics) of a
    message. Its stamp is read from the header of every message; the rest is deserialized,
    checked (validation.camera_info) and turned into core.camera.Intrinsics only when its bytes
    differ from the message before (the calibration of a running camera does not change), and
    a check or intrinsics that are the same function of the same bytes are reused. At 60 Hz
    per camera, rclpy's conversion and the check of every CameraInfo were a quarter of
    binocular_space's CPU (py-spy, docs/bench.md section 11). ValueError for bytes that hold
    no header (a guarded callback counts it as a rejected message)."""

    def __init__(self):
        from builtin_interfaces.msg import Time
        from rclpy.serialization import deserialize_message
        from sensor_msgs.msg import CameraInfo

        from ..core.camera import Intrinsics
        from . import cdr, validation
        self._time, self._header, self._intrinsics = Time, cdr.read_header, Intrinsics.from_k
        self._deserialize = lambda raw: deserialize_message(raw, CameraInfo)
        self._check = validation.camera_info
        self.body = None
        self.result = None      # (check, intrinsics or None) of self.body

    def read(self, raw):
        header = self._header(raw)
        body = bytes(memoryview(raw)[header.end:])
        if body != self.body:
            msg = self._deserialize(raw)
            check = self._check(msg)
            intrinsics = self._intrinsics(msg.width, msg.height, msg.k, msg.d, msg.distortion_model) if check else None
            self.body, self.result = body, (check, intrinsics)
        return (self._time(sec=header.stamp_sec, nanosec=header.stamp_nanosec), *self.result)


def subscribe_image_inputs(node, rejects, on_info, on_joints, on_features) -> None:
    """The inputs of a node that turns image points into angles (binocular_space, active_gaze):
    both CameraInfo with the camera's own QoS (so that a change there cannot silently cut them
    off), read raw by a CameraInfoReader per side (on_info(side, stamp, check, intrinsics)),
    joint_states and the features, each callback guarded (validation.guarded: counted and
    warned, never an exception that ends the node)."""
    from lvs_interfaces.msg import StereoFeatures
    from sensor_msgs.msg import CameraInfo, JointState

    from . import validation
    for side, topic in (("left", LEFT_INFO), ("right", RIGHT_INFO)):
        reader = CameraInfoReader()
        node.create_subscription(CameraInfo, topic, validation.guarded(
            lambda raw, s=side, r=reader: on_info(s, *r.read(raw)), rejects, topic), CAMERA_INFO_QOS, raw=True)
    node.create_subscription(JointState, JOINT_STATES, validation.guarded(on_joints, rejects, JOINT_STATES),
                             STREAM_QOS)
    node.create_subscription(StereoFeatures, FEATURES, validation.guarded(on_features, rejects, FEATURES),
                             STREAM_QOS)


def publish_all(node, messages) -> bool:
    """Publish (publisher, message) pairs; False if Ctrl-C shut the context down meanwhile
    (a frame rendering or tracking while the node stops: not an error)."""
    try:
        for pub, msg in messages:
            pub.publish(msg)
    except Exception:
        if node.context.ok():
            raise
        return False
    return True


def publish_counts(node, counts, period: float = DIAGNOSTICS_PERIOD, status=None, details=None):
    """Every `period` s of the node's clock, a DiagnosticArray on /diagnostics with one status
    named "<node name>: counts" whose values are counts() ({"frames_published": n, ...}, as
    decimal strings), stamped with the node's clock: what `ros2 topic echo /diagnostics` and the
    bench's monitor read instead of the node's log. With status() (level, message,
    {key: text}), a second status "<node name>: state" carries the node's state beside its
    counts; with details() ({key: text}), a status "<node name>: details", WARN while one value
    is not empty (e.g. why a feature is lost). Returns the timer."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS, STREAM_QOS)
    name = node.get_name()

    def tick():
        statuses = [DiagnosticStatus(level=DiagnosticStatus.OK, name=f"{name}: counts", message="",
                                     values=[KeyValue(key=k, value=str(int(v))) for k, v in counts().items()])]
        if status is not None:
            level, message, values = status()
            statuses.append(DiagnosticStatus(level=level, name=f"{name}: state", message=message,
                                             values=[KeyValue(key=k, value=str(v)) for k, v in values.items()]))
        if details is not None:
            text = details()
            statuses.append(DiagnosticStatus(
                level=DiagnosticStatus.WARN if any(text.values()) else DiagnosticStatus.OK,
                name=f"{name}: details", message="",
                values=[KeyValue(key=k, value=str(v)) for k, v in text.items()]))
        msg = DiagnosticArray(status=statuses)
        msg.header.stamp = node.get_clock().now().to_msg()
        publish_all(node, [(pub, msg)])
    return node.create_timer(period, tick)


def closing_logger(node):
    """The node's logger, or after Ctrl-C (the context and the node logger's rosout publisher
    are down) a plain one of the same name, for the last lines a node writes."""
    import rclpy.logging
    return node.get_logger() if node.context.ok() else \
        rclpy.logging.get_logger(node.get_logger().name + ".shutdown")


def stamp_to_sec(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def stamp_to_ns(stamp) -> int:
    """builtin_interfaces/Time as integer nanoseconds (exact, for matching stamps)."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def stamp_from_ns(ns: int):
    from builtin_interfaces.msg import Time
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def executor_name() -> str:
    """The executor every node spins in: the environment variable LVS_EXECUTOR
    (process.EXECUTOR_ENV, set for all nodes of a graph by `lvs launch --executor`), one of
    process.EXECUTORS, unset or empty the first; ValueError (a configuration error) for another."""
    name = os.environ.get(EXECUTOR_ENV, "") or EXECUTORS[0]
    if name not in EXECUTORS:
        raise ValueError(f"{EXECUTOR_ENV}={name!r}: one of {', '.join(EXECUTORS)} (or unset)")
    return name


def spin(node, executor: str = "single_threaded", stop: threading.Event | None = None) -> None:
    """Spin the node in rclpy's SingleThreadedExecutor (as rclpy.spin) or, for executor
    "events", its EventsExecutor, until its context shuts down or `stop` is set. One wait at a
    time of at most 0.1 s, so that a stop asked for by a signal is seen within that (and on
    this rclpy, 7.1.6, the EventsExecutor's blocking spin() starves timers)."""
    if executor == "events":
        from rclpy.experimental import EventsExecutor
        spinner = EventsExecutor(context=node.context)
    else:
        from rclpy.executors import SingleThreadedExecutor
        spinner = SingleThreadedExecutor(context=node.context)
    spinner.add_node(node)
    try:
        while node.context.ok() and not (stop is not None and stop.is_set()):
            spinner.spin_once(timeout_sec=0.1)
    finally:
        spinner.remove_node(node)


def stop_on_signals() -> threading.Event:
    """SIGINT (Ctrl-C) and SIGTERM set the returned event instead of raising
    KeyboardInterrupt: Python raises that wherever the main thread is, often inside a
    subscription callback, and the executor then logs a fatal exception with its traceback
    for what is a normal stop. A second signal raises KeyboardInterrupt (a node stuck before
    it spins still stops)."""
    stop = threading.Event()

    def on_signal(signum, frame):
        if stop.is_set():
            raise KeyboardInterrupt
        stop.set()
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, on_signal)
    return stop


def run(node_class, args=None, executor: str | None = None) -> int:
    """init, spin, and a clean exit on Ctrl-C or SIGTERM (stop_on_signals: the spin ends, the
    node is destroyed while its context still runs, so its last log lines and messages go
    out, then rclpy shuts down). A node whose configuration is bad
    (its constructor raises ValueError: a malformed table, a missing URDF, a device that does
    not open) exits with status 1 and a one-line error instead of a traceback. executor: one
    of EXECUTORS for this node whatever LVS_EXECUTOR says (None: executor_name())."""
    try:
        executor = executor or executor_name()
    except ValueError as exc:
        print(f"[{node_class.__name__}] error: {exc}", file=sys.stderr, flush=True)
        return 1
    stop = stop_on_signals()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = node_class()
        spin(node, executor, stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:
        # Once the context is shut down (from outside, or a second Ctrl-C), whatever rclpy
        # raises after that (a callback's take_message; a constructor still creating its
        # publishers on a busy machine: "rcl node's context is invalid") is still a clean stop. Before
        # shutdown, a ValueError from the constructor is a configuration error.
        if not rclpy.ok():
            return 0
        if node is not None or not isinstance(exc, ValueError):
            raise
        print(f"[{node_class.__name__}] error: {exc}", file=sys.stderr, flush=True)
        return 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
