"""Helpers for tests over topics (import as `from ros_helpers import ...`)."""
from __future__ import annotations

import time

from lvs_ros.process import executable  # noqa: F401  (the launcher's lookup, for the tests)


def readable_messages(bag) -> int:
    """Messages readable from a bag now (it may be cut, or still being written)."""
    from lvs_ros.bag.format import BagError
    from lvs_ros.bag.reader import BagReader
    n = 0
    try:
        for _ in BagReader(bag).messages():
            n += 1
    except BagError:
        pass
    return n


def spin_until(node, predicate, timeout: float, step: float = 0.02) -> bool:
    """Spin `node` until predicate() is true or `timeout` seconds pass."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        node.executor_.spin_once(timeout_sec=step)
    return bool(predicate())


class Counts:
    """The counts nodes publish on /diagnostics (ros.common.publish_counts), by node name:
    counts.latest["stereo_camera"] == {"frames_published": 12}; counts.seen: messages taken."""

    def __init__(self, node):
        from diagnostic_msgs.msg import DiagnosticArray
        from lvs_ros.ros import common
        self.latest: dict[str, dict[str, int]] = {}
        self.seen = 0
        node.create_subscription(DiagnosticArray, common.DIAGNOSTICS, self.add, common.STREAM_QOS)

    def add(self, msg) -> None:
        for status in msg.status:
            name, _, what = status.name.partition(": ")
            if what == "counts":
                self.latest[name] = {kv.key: int(kv.value) for kv in status.values}
                self.seen += 1
