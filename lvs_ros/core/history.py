"""The newest values of a signal by stamp, to pair an image with the joint angles it was taken
at (as message_filters pairs messages by stamp): with the cameras moving (active gaze) the
newest camera angles may already be a frame newer than the image. No ROS import."""
from __future__ import annotations

import bisect
import collections
import math


class StampedHistory:
    """Up to `size` (stamp [s], value) pairs, added in increasing stamp order."""

    def __init__(self, size: int = 64):
        if not (isinstance(size, int) and size > 0):
            raise ValueError(f"history size {size!r} must be a positive integer")
        self._items: collections.deque = collections.deque(maxlen=size)

    def add(self, stamp: float, value, restart: bool = False) -> None:
        """ValueError for a stamp that is not finite or not newer than the newest kept; with
        restart, such a stamp (a clock that went back: a simulation reset) starts it again."""
        if not math.isfinite(stamp):
            raise ValueError(f"stamp {stamp} is not finite")
        if restart and self._items and stamp <= self._items[-1][0]:
            self._items.clear()
        if self._items and stamp <= self._items[-1][0]:
            raise ValueError(f"stamp {stamp} is not newer than the newest, {self._items[-1][0]}")
        self._items.append((float(stamp), value))

    def clear(self) -> None:
        self._items.clear()

    def __len__(self) -> int:
        return len(self._items)

    def newest(self):
        """(stamp, value) of the newest, or None."""
        return self._items[-1] if self._items else None

    def at(self, stamp: float):
        """(stamp, value) in effect at `stamp`: the newest taken at or before it; when all are
        newer, the oldest (the nearest there is). None when empty."""
        if not self._items:
            return None
        stamps = [s for s, _ in self._items]
        i = bisect.bisect_right(stamps, stamp)
        return self._items[i - 1] if i > 0 else self._items[0]
