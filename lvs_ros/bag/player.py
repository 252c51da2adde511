"""`lvs play PATH`: replay a bag onto live topics with its original timing.

Each message goes out as the serialized CDR bytes it was recorded as, on a publisher of the
installed message type (found by importing `<pkg>.msg`) with the QoS the original publishers
offered, adapted as rosbag2 does (keep_last 10; reliability, durability, deadline, lifespan
and liveliness as recorded if all recorded publishers agree, else the defaults).
Refused before anything is published: topics whose serialization format is not cdr, and
message types that are not installed. A damaged file plays up to its last readable message,
then ends with an error (exit code 1).

With --clock [HZ] it also acts as the ROS time source, like `ros2 bag play --clock`: it
publishes the playback time (the bag's log time, advancing at --rate) on /clock at HZ (40 by
default), so that nodes started with use_sim_time:=true live in the bag's time.

With --pace-on TOPIC the playback waits for the graph it feeds, as the lockstep simulation
does: once a frame (a header stamp) has been published on every --pace-source topic (default:
the played sensor_msgs/msg/Image topics), nothing more is played, and the playback time and
/clock stand still, until a message with that header stamp comes on TOPIC (e.g. lvs_controller's
command, which carries the stamp of the image it answers), or --pace-timeout s passed (a frame
without an answer; counted and reported). /clock then also never passes the log time of the
next message to play: a player running late does not age what it has played. A replay then gives the same messages however busy
the machine is: a loaded pipeline that cannot keep up with the bag's rate slows the playback
instead of dropping frames.
"""
from __future__ import annotations

import dataclasses
import importlib
import logging
import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, \
    ReliabilityPolicy

from lvs_ros.bag.format import SERIALIZATION_FORMAT, BagError, is_infinite_time, split_type
from lvs_ros.bag.reader import BagReader, TopicInfo
from lvs_ros.ros import cdr
from lvs_ros.ros.common import stamp_to_ns

log = logging.getLogger(__name__)

IMAGE_TYPE = "sensor_msgs/msg/Image"
PLAYBACK_DEPTH = 10       # rosbag2's default_history(): keep_last(rmw default depth)
CLOCK_TOPIC = "/clock"
DEFAULT_CLOCK_HZ = 40.0   # `ros2 bag play --clock` without a value
# rclcpp::ClockQoS, what rosbag2 publishes /clock with (rclpy's TimeSource subscribes best effort)
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)


@dataclasses.dataclass
class PlayOptions:
    path: str
    rate: float = 1.0
    loop: bool = False
    topics: list | None = None
    start_offset: float = 0.0
    wait_for_subscribers: float = 0.0
    clock: float = 0.0        # publish /clock at this rate [Hz]; 0: not at all
    pace_on: str | None = None          # wait for the answer to each frame on this topic
    pace_sources: list | None = None    # the topics that make up a frame (default: images)
    pace_timeout: float = 5.0           # [s] of wall time to wait for one answer


def message_class(type_name: str):
    """The generated Python class of an installed message type; BagError naming it if not."""
    try:
        pkg, ns, name = split_type(type_name)
    except BagError:
        raise BagError(f"unknown message type {type_name!r}") from None
    try:
        module = importlib.import_module(f"{pkg}.{ns}")
    except ImportError:
        raise BagError(f"message type {type_name} is not installed (no Python module "
                       f"{pkg}.{ns})") from None
    cls = getattr(module, name, None)
    if cls is None:
        raise BagError(f"message type {type_name} is not installed ({pkg}.{ns} has no "
                       f"{name})")
    return cls


def playback_qos(profiles: list, warn=None):
    """The QoSProfile to offer for a topic recorded with these offered profiles."""
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=PLAYBACK_DEPTH)
    if not profiles:
        return qos
    first = profiles[0]
    keys = ("reliability", "durability", "deadline", "liveliness", "liveliness_lease_duration")
    if any(p[k] != first[k] for p in profiles[1:] for k in keys):
        if warn:
            warn("the recorded publishers offered different QoS; playing with the defaults")
        return qos
    qos.reliability = {"reliable": ReliabilityPolicy.RELIABLE,
                       "best_effort": ReliabilityPolicy.BEST_EFFORT,
                       "system_default": ReliabilityPolicy.SYSTEM_DEFAULT}.get(
        first["reliability"], ReliabilityPolicy.RELIABLE)
    qos.durability = {"transient_local": DurabilityPolicy.TRANSIENT_LOCAL,
                      "volatile": DurabilityPolicy.VOLATILE,
                      "system_default": DurabilityPolicy.SYSTEM_DEFAULT}.get(
        first["durability"], DurabilityPolicy.VOLATILE)
    qos.liveliness = {"automatic": LivelinessPolicy.AUTOMATIC,
                      "manual_by_topic": LivelinessPolicy.MANUAL_BY_TOPIC,
                      "system_default": LivelinessPolicy.SYSTEM_DEFAULT}.get(
        first["liveliness"], LivelinessPolicy.SYSTEM_DEFAULT)
    for key in ("deadline", "lifespan", "liveliness_lease_duration"):
        t = first[key]
        if (t["sec"] or t["nsec"]) and not is_infinite_time(t):
            setattr(qos, key, Duration(seconds=t["sec"], nanoseconds=t["nsec"]))
    qos.avoid_ros_namespace_conventions = first["avoid_ros_namespace_conventions"]
    return qos


@dataclasses.dataclass
class _Plan:
    reader: BagReader
    topics: list            # TopicInfo to play
    classes: dict           # topic -> message class
    start_ns: int | None    # bag time that plays at t = 0
    pace_sources: list = dataclasses.field(default_factory=list)   # topic names
    pace_type: str | None = None   # the pace topic's type, if the bag has it


def prepare(options: PlayOptions) -> _Plan:
    """Open the bag and check that every selected topic can be played (before rclpy.init)."""
    if options.rate <= 0:
        raise BagError(f"--rate must be > 0 (got {options.rate})")
    if options.start_offset < 0:
        raise BagError(f"--start-offset must be >= 0 (got {options.start_offset})")
    if not options.clock >= 0:
        raise BagError(f"--clock must be > 0 Hz (got {options.clock})")
    reader = BagReader(options.path)
    info = reader.info()
    by_name = {t.name: t for t in info.topics}
    if options.topics:
        wanted = [t if t.startswith("/") else "/" + t for t in options.topics]
        missing = [t for t in wanted if t not in by_name]
        if missing:
            raise BagError(f"{', '.join(missing)} not in the bag (it has "
                           f"{', '.join(sorted(by_name)) or 'no topics'})")
        topics = [by_name[t] for t in wanted]
    else:
        topics = list(info.topics)
    bad = [t for t in topics if t.serialization_format != SERIALIZATION_FORMAT]
    if bad:
        raise BagError("cannot play " + "; ".join(
            f"{t.name}: serialization format '{t.serialization_format}' is not supported "
            f"(only '{SERIALIZATION_FORMAT}')" for t in bad))
    classes = {t.name: message_class(t.type) for t in topics}
    start = info.start_ns
    if start is not None:
        start += int(round(options.start_offset * 1e9))
    sources, pace_type = [], None
    if options.pace_on:
        if not options.pace_timeout > 0:
            raise BagError(f"--pace-timeout must be > 0 s (got {options.pace_timeout})")
        played = {t.name: t for t in topics}
        if options.pace_sources:
            sources = [t if t.startswith("/") else "/" + t for t in options.pace_sources]
            missing = [t for t in sources if t not in played]
            if missing:
                raise BagError(f"pace source {', '.join(missing)} is not played")
        else:
            sources = [t.name for t in topics if t.type == IMAGE_TYPE]
            if not sources:
                raise BagError(f"--pace-on needs a frame: no {IMAGE_TYPE} topic is played "
                               "(name the topics with --pace-source)")
        headerless = [t for t in sources if "header" not in getattr(classes[t], "_fields_and_field_types", {})]
        if headerless:
            raise BagError(f"pace source {', '.join(headerless)} has no header stamp")
        pace = "/" + options.pace_on.lstrip("/")
        pace_type = by_name[pace].type if pace in by_name else None
    return _Plan(reader, topics, classes, start, sources, pace_type)


class BagPlayer(Node):
    """The node that publishes a bag's messages."""

    def __init__(self, plan: _Plan, options: PlayOptions):
        super().__init__("lvs_bag_player")
        self.plan = plan
        self.options = options
        self.played = 0
        self.pubs = {}
        for t in plan.topics:
            self.pubs[t.name] = self._publisher(t)
        self.clock_pub = None
        self.clock_period = 1.0 / options.clock if options.clock > 0 else None
        self._next_tick = 0.0
        if self.clock_period is not None:
            from rosgraph_msgs.msg import Clock
            self._clock_class = Clock
            self.clock_pub = self.create_publisher(Clock, CLOCK_TOPIC, CLOCK_QOS)
        self._clock_ns = 0                        # the last playback time published [ns]
        self._clock_cap_ns = None                 # paced: the next message's log time [ns]
        self.paced = self.answered_in_time = 0    # frames waited for, and answered in time
        self.answers: set[int] = set()            # header stamps [ns] seen on the pace topic
        self._frames: dict[int, set] = {}         # stamp -> pace sources published with it

    def subscribe_pace(self, timeout: float) -> None:
        """Subscribe to the pace topic: its type from the bag, else from the graph (waiting
        up to `timeout` s for a publisher)."""
        topic = "/" + self.options.pace_on.lstrip("/")
        type_name = self.plan.pace_type
        deadline = time.monotonic() + timeout
        while type_name is None:
            types = dict(self.get_topic_names_and_types()).get(topic)
            if types:
                type_name = types[0]
            elif time.monotonic() >= deadline or not self.context.ok():
                raise BagError(f"--pace-on {topic}: not in the bag and no publisher of it in "
                               f"{timeout:g} s (its type is needed)")
            else:
                time.sleep(0.05)
        cls = message_class(type_name)
        if "header" not in getattr(cls, "_fields_and_field_types", {}):
            raise BagError(f"--pace-on {topic}: {type_name} has no header stamp")
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.create_subscription(cls, topic, lambda m: self.answers.add(stamp_to_ns(m.header.stamp)), qos)

    def _paced(self, topic: str, data: bytes) -> int | None:
        """The frame stamp [ns] to wait for once `data` went out on `topic`, else None."""
        if topic not in self.plan.pace_sources:
            return None
        stamp = header_stamp_ns(data)
        seen = self._frames.setdefault(stamp, set())
        seen.add(topic)
        if len(seen) < len(self.plan.pace_sources):
            return None
        del self._frames[stamp]
        return stamp

    def _wait_for_answer(self, stamp: int) -> float:
        """Spin until the pace topic answered `stamp` or the timeout; the wall time waited [s]."""
        start = time.monotonic()
        self.paced += 1
        while self.context.ok() and stamp not in self.answers:
            if time.monotonic() - start >= self.options.pace_timeout:
                return time.monotonic() - start
            rclpy.spin_once(self, timeout_sec=0.005)
        self.answered_in_time += stamp in self.answers
        self.answers.discard(stamp)
        return time.monotonic() - start

    def _publisher(self, t: TopicInfo):
        qos = playback_qos(t.offered_qos_profiles,
                           warn=lambda m: self.get_logger().warning(f"{t.name}: {m}"))
        try:
            return self.create_publisher(self.plan.classes[t.name], t.name, qos)
        except Exception as exc:   # rclpy raises several kinds for a bad type support
            raise BagError(f"cannot publish {t.name} as {t.type}: {exc}") from None

    def wait_for_subscribers(self, timeout: float) -> list:
        """Wait up to `timeout` s until every topic has a subscriber; the topics without."""
        deadline = time.monotonic() + timeout
        while True:
            lonely = [n for n, p in self.pubs.items() if p.get_subscription_count() == 0]
            if not lonely or time.monotonic() >= deadline or not self.context.ok():
                return lonely
            time.sleep(0.02)

    def _tick(self, zero_ns: int | None, zero_wall: float, force: bool = False) -> None:
        """Publish the playback time on /clock if a tick is due (or `force`)."""
        if self.clock_pub is None or zero_ns is None:
            return
        now = time.monotonic()
        if not force and now < self._next_tick:
            return
        ns = zero_ns + int((now - zero_wall) * self.options.rate * 1e9)
        if self._clock_cap_ns is not None:     # paced: not past what has been played
            ns = max(min(ns, self._clock_cap_ns), self._clock_ns)
        self._clock_ns = ns
        msg = self._clock_class()
        msg.clock.sec, msg.clock.nanosec = divmod(ns, 1_000_000_000)
        self.clock_pub.publish(msg)
        nxt = self._next_tick + self.clock_period
        self._next_tick = nxt if not force and nxt > now else now + self.clock_period

    def _sleep_until(self, t: float, zero_ns=None, zero_wall=0.0) -> bool:
        while self.context.ok():
            self._tick(zero_ns, zero_wall)
            now = time.monotonic()
            left = t - now
            if left <= 0:
                return True
            step = min(left, 0.05)
            if self.clock_pub is not None and zero_ns is not None:
                step = min(step, max(0.0, self._next_tick - now))
            time.sleep(step)
        return False

    def play(self) -> int:
        """Publish every message at its time; returns how many were published. With a
        clock, /clock gets the playback time from the first message on (at the start time
        first), at clock Hz."""
        wanted = [t.name for t in self.plan.topics]
        while True:
            zero_ns = self.plan.start_ns
            zero_wall = time.monotonic()
            self._tick(zero_ns, zero_wall, force=True)
            for msg in self.plan.reader.messages(wanted, self.plan.start_ns):
                if zero_ns is None:
                    zero_ns = msg.log_time
                    self._tick(zero_ns, zero_wall, force=True)
                due = zero_wall + max(0, msg.log_time - zero_ns) / 1e9 / self.options.rate
                if self.options.pace_on:
                    # a player that is late (a busy machine) holds /clock at the bag time of
                    # the next message, so the nodes never see a time the bag has not reached
                    self._clock_cap_ns = msg.log_time
                if not self._sleep_until(due, zero_ns, zero_wall):
                    return self.played
                self.pubs[msg.topic].publish(msg.data)
                self.played += 1
                if self.options.pace_on:
                    stamp = self._paced(msg.topic, msg.data)
                    if stamp is not None:    # the playback time stands still while waiting
                        zero_wall += self._wait_for_answer(stamp)
            if not self.options.loop or not self.context.ok() or self.played == 0:
                return self.played

    def wait_for_acks(self, timeout: float = 2.0) -> None:
        """Let reliable subscribers get the last messages before the publishers go."""
        for p in self.pubs.values():
            try:
                p.wait_for_all_acked(Duration(seconds=timeout))
            except Exception:
                pass


def header_stamp_ns(data: bytes) -> int:
    """The header stamp [ns] of a CDR-serialized message whose first field is a std_msgs/Header
    (checked in prepare()), read from its first bytes (ros.cdr.read_header): a frame's stamp
    without deserializing its images."""
    try:
        header = cdr.read_header(data)
    except ValueError as exc:
        raise BagError(f"not a CDR message with a header ({len(data)} bytes: {exc})") from None
    return header.stamp_sec * 1_000_000_000 + header.stamp_nanosec


def play(options: PlayOptions, ros_args: list[str] = ()) -> int:
    """`lvs play` (lvs_ros.cli.play): the bag of `options` played, ros_args (`--ros-args ...`)
    given to rclpy; exit status 1 on a bag error."""
    try:
        plan = prepare(options)
    except BagError as exc:
        log.error(f"lvs play: error: {exc}")
        return 1
    rclpy.init(args=["lvs_play", *ros_args])
    node = None
    rc = 0
    try:
        node = BagPlayer(plan, options)
        if options.pace_on:
            node.subscribe_pace(max(options.wait_for_subscribers, options.pace_timeout))
        if options.wait_for_subscribers > 0:
            lonely = node.wait_for_subscribers(options.wait_for_subscribers)
            if lonely:
                node.get_logger().warning(f"no subscriber yet on {', '.join(lonely)}; "
                                          "playing anyway")
        log.info(f"lvs play: {plan.reader.path}: {len(plan.topics)} topics, rate "
                 f"{options.rate:g}" + (f", /clock at {options.clock:g} Hz" if options.clock else ""))
        try:
            node.play()
        finally:
            node.wait_for_acks()
            log.info(f"lvs play: published {node.played} messages")
            if options.pace_on:
                log.info(f"lvs play: paced on {options.pace_on}: {node.answered_in_time} of "
                         f"{node.paced} frames answered within {options.pace_timeout:g} s")
    except BagError as exc:
        log.error(f"lvs play: error: {exc}")
        rc = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return rc


if __name__ == "__main__":
    from lvs_ros.cli.play import main
    sys.exit(main())
