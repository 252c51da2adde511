"""Helpers for tests over topics (import as `from ros_helpers import ...`)."""
from __future__ import annotations

import time

from lvs_ros.process import executable  # noqa: F401  (the launcher's lookup, for the tests)


def spin_until(node, predicate, timeout: float, step: float = 0.02) -> bool:
    """Spin `node` until predicate() is true or `timeout` seconds pass."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        node.executor_.spin_once(timeout_sec=step)
    return bool(predicate())

