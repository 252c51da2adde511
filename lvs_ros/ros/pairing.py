"""Stereo pairing of two cameras' frames by their stamps, the semantics of message_filters'
ApproximateTime policy for two streams with a bound on the skew (its max_interval).

No rclpy import. A frame pairs with the other eye's waiting frame of the nearest stamp, if
that is at most max_skew away (frames with one stamp, as the simulation gives, pair exactly:
the nearest partner is the exact one); otherwise it waits, at most `queue` frames per eye. A
frame that can no longer pair (older than a pair made on its side, or pushed out of a full
queue) is dropped and counted.
"""
from __future__ import annotations

import collections

OTHER = {"left": "right", "right": "left"}


class StereoPairing:
    """add(side, stamp_ns, frame) -> (left, right, left_stamp_ns, right_stamp_ns) of a pair
    or None. dropped: frames that never paired; largest_skew_ns: the largest |left - right|
    of the pairs made (never above max_skew_ns)."""

    def __init__(self, max_skew_ns: int, queue: int):
        if max_skew_ns < 0 or queue < 1:
            raise ValueError(f"max_skew_ns {max_skew_ns} must be >= 0 and queue {queue} >= 1")
        self.max_skew_ns, self.queue = int(max_skew_ns), int(queue)
        self.pending = {"left": collections.OrderedDict(), "right": collections.OrderedDict()}
        self.dropped = 0
        self.pairs = 0
        self.largest_skew_ns = 0

    def _drop_older(self, side: str, stamp_ns: int) -> None:
        queue = self.pending[side]
        for old in [t for t in queue if t < stamp_ns]:
            del queue[old]
            self.dropped += 1

    def add(self, side: str, stamp_ns: int, frame):
        others = self.pending[OTHER[side]]
        partner = min(others, key=lambda t: abs(t - stamp_ns), default=None)
        if partner is None or abs(partner - stamp_ns) > self.max_skew_ns:
            mine = self.pending[side]
            if stamp_ns in mine:        # the same stamp again: the newer frame replaces it
                self.dropped += 1
            mine[stamp_ns] = frame
            mine.move_to_end(stamp_ns)
            while len(mine) > self.queue:
                mine.popitem(last=False)
                self.dropped += 1
            return None
        other = others.pop(partner)
        self._drop_older(side, stamp_ns)
        self._drop_older(OTHER[side], partner)
        self.pairs += 1
        self.largest_skew_ns = max(self.largest_skew_ns, abs(partner - stamp_ns))
        if side == "left":
            return frame, other, stamp_ns, partner
        return other, frame, partner, stamp_ns
