"""`lvs record -o DIR [topics...] [--all]`: record live topics into a rosbag2 MCAP bag.

Topics are found on the ROS graph and the graph is polled again while recording, so topics
that appear late are picked up. Each is subscribed raw (serialized CDR bytes, never
deserialized) with a QoS that matches what its publishers offer (as rosbag2's
adapt_request_to_offers does); the offered profiles and the type hash the publishers
advertise go into the bag. log_time is the receive time (node clock, so use_sim_time works),
publish_time the publisher's source timestamp. Ctrl-C and SIGTERM close the bag properly; the
file is flushed chunk by chunk so that even SIGKILL leaves it readable to its last chunk.
"""
from __future__ import annotations

import dataclasses
import functools
import logging
import sys

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from lvs_ros.bag.format import (DURABILITY, HISTORY, LIVELINESS, RELIABILITY, BagError,
                                ns_to_time)
from lvs_ros.bag.player import message_class
from lvs_ros.bag.writer import DEFAULT_CHUNK_SIZE, BagWriter
from lvs_ros.ros.common import run

log = logging.getLogger(__name__)

RECORD_DEPTH = 100   # subscription queue; deeper than rosbag2's 10 since Python takes slower


@dataclasses.dataclass
class RecordOptions:
    output: str
    topics: list = dataclasses.field(default_factory=list)
    all: bool = False
    include_hidden: bool = False
    compression: str = "none"
    duration: float | None = None
    flush_interval: float = 1.0
    discovery_interval: float = 0.5
    chunk_size: int = DEFAULT_CHUNK_SIZE


def offered_qos(profile) -> dict:
    """An rclpy QoSProfile as a bag's offered_qos_profiles entry (names as in version 9)."""
    return {"history": HISTORY.get(int(profile.history), "unknown"),
            "depth": int(profile.depth),
            "reliability": RELIABILITY.get(int(profile.reliability), "unknown"),
            "durability": DURABILITY.get(int(profile.durability), "unknown"),
            "deadline": ns_to_time(profile.deadline.nanoseconds),
            "lifespan": ns_to_time(profile.lifespan.nanoseconds),
            "liveliness": LIVELINESS.get(int(profile.liveliness), "unknown"),
            "liveliness_lease_duration": ns_to_time(
                profile.liveliness_lease_duration.nanoseconds),
            "avoid_ros_namespace_conventions": bool(profile.avoid_ros_namespace_conventions)}


def request_qos(offers: list) -> QoSProfile:
    """Subscription QoS that connects to every publisher: reliable / transient_local only if
    all of them offer it (rosbag2's adapt_request_to_offers)."""
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=RECORD_DEPTH)
    qos.reliability = ReliabilityPolicy.RELIABLE if offers and all(
        o.reliability == ReliabilityPolicy.RELIABLE for o in offers) \
        else ReliabilityPolicy.BEST_EFFORT
    qos.durability = DurabilityPolicy.TRANSIENT_LOCAL if offers and all(
        o.durability == DurabilityPolicy.TRANSIENT_LOCAL for o in offers) \
        else DurabilityPolicy.VOLATILE
    return qos


def _hidden(topic: str) -> bool:
    return any(part.startswith("_") for part in topic.split("/"))


class BagRecorder(Node):
    """Subscribes to the selected topics as they appear and writes what arrives."""

    def __init__(self, options: RecordOptions):
        super().__init__("lvs_bag_recorder")
        self.options = options
        self.wanted = {t if t.startswith("/") else "/" + t for t in options.topics}
        self.writer = BagWriter(options.output, compression=options.compression,
                                chunk_size=options.chunk_size)
        self.subs = {}
        self.failed = False
        self._warned = set()
        self.create_timer(options.discovery_interval, self._discover)
        self.create_timer(min(options.flush_interval, 0.5), self._flush)
        if options.duration:
            self.create_timer(options.duration, self._stop)
        self.get_logger().info(f"recording to {self.writer.path}")
        self._discover()

    def _selected(self, topic: str) -> bool:
        if topic in self.wanted:
            return True
        return self.options.all and (self.options.include_hidden or not _hidden(topic))

    def _warn_once(self, key, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().warning(text)

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic not in self.subs and self._selected(topic):
                self._subscribe(topic, types)

    def _subscribe(self, topic: str, types: list) -> None:
        if len(types) != 1:
            return self._warn_once(topic, f"not recording {topic}: it has several types "
                                          f"({', '.join(types)})")
        infos = self.get_publishers_info_by_topic(topic)
        if not infos:
            return None      # only subscribers so far: no QoS to match yet
        try:
            cls = message_class(types[0])
        except BagError as exc:
            return self._warn_once(topic, f"not recording {topic}: {exc}")
        offers = [i.qos_profile for i in infos]
        type_hash = str(infos[0].topic_type_hash)
        try:
            self.writer.add_topic(topic, types[0], [offered_qos(q) for q in offers],
                                  type_hash=type_hash if type_hash.startswith("RIHS") else None)
        except BagError as exc:
            return self._warn_once(topic, f"not recording {topic}: {exc}")
        self.subs[topic] = self.create_subscription(
            cls, topic, functools.partial(self._on_message, topic), request_qos(offers),
            raw=True)
        self.get_logger().info(f"recording {topic} ({types[0]})")
        return None

    def _on_message(self, topic: str, data: bytes, info: dict) -> None:
        now = self.get_clock().now().nanoseconds
        try:
            self.writer.write(topic, data, now, info.get("source_timestamp") or now,
                              info.get("publication_sequence_number") or 0)
        except OSError as exc:
            self._fail(exc)

    def _flush(self) -> None:
        if self.writer.seconds_since_flush() >= self.options.flush_interval:
            try:
                self.writer.flush()
            except OSError as exc:
                self._fail(exc)

    def _fail(self, exc: OSError) -> None:
        self.get_logger().error(f"cannot write {self.writer.path}: {exc}; stopping")
        self.failed = True
        self.context.try_shutdown()

    def _stop(self) -> None:
        self.get_logger().info(f"{self.options.duration:g} s recorded; stopping")
        self.context.try_shutdown()

    def destroy_node(self):
        try:
            self.writer.close()
        except OSError as exc:
            self.failed = True
            self.get_logger().error(f"cannot finish {self.writer.path}: {exc}")
        log.info(f"lvs record: wrote {self.writer.message_count} messages on "
                 f"{len(self.subs)} topics to {self.writer.path}")
        return super().destroy_node()


def record(options: RecordOptions, ros_args: list[str] = (), use_sim_time: bool = False) -> int:
    """`lvs record` (lvs_ros.cli.record): record until Ctrl-C, SIGTERM or options.duration,
    ros_args (`--ros-args ...`) given to rclpy; exit status 1 if the bag could not be written."""
    ros_args = list(ros_args)
    if use_sim_time:
        ros_args = (ros_args or ["--ros-args"]) + ["-p", "use_sim_time:=true"]
    nodes = []

    def make():
        nodes.append(BagRecorder(options))
        return nodes[-1]
    try:
        # Always rclpy.spin: under LVS_EXECUTOR=events (rclpy 7.1.6's experimental
        # EventsExecutor) the raw subscriptions this node creates as topics appear were never
        # made (test_explore timed out after 90 s waiting for the recorder to subscribe).
        rc = run(make, args=["lvs_record"] + ros_args, executor="single_threaded")
    except BagError as exc:
        log.error(f"lvs record: error: {exc}")
        return 1
    return 1 if nodes and nodes[0].failed else rc


if __name__ == "__main__":
    from lvs_ros.cli.record import main
    sys.exit(main())
