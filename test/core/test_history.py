"""core/history.py: the value in effect at a stamp."""
import math

import pytest

from lvs_ros.core.history import StampedHistory


def test_the_newest_at_or_before_a_stamp_else_the_oldest():
    h = StampedHistory(size=3)
    assert h.at(1.0) is None and h.newest() is None
    for t, v in ((1.0, "a"), (2.0, "b"), (3.0, "c")):
        h.add(t, v)
    assert h.at(2.0) == (2.0, "b") and h.at(2.5) == (2.0, "b") and h.at(9.0) == (3.0, "c")
    assert h.at(0.5) == (1.0, "a")                 # all newer: the nearest there is
    h.add(4.0, "d")                                # the oldest goes
    assert len(h) == 3 and h.at(1.5) == (2.0, "b")
    h.clear()
    assert h.at(4.0) is None


def test_refuses_stamps_out_of_order_or_not_finite_and_bad_sizes():
    h = StampedHistory()
    h.add(1.0, 0)
    for bad in (1.0, 0.5, math.nan, math.inf):
        with pytest.raises(ValueError):
            h.add(bad, 0)
    for size in (0, -1, 2.5):
        with pytest.raises(ValueError):
            StampedHistory(size)


def test_restart_starts_again_on_a_clock_that_went_back():
    h = StampedHistory()
    h.add(1.0, "a")
    h.add(2.0, "b")
    with pytest.raises(ValueError):
        h.add(1.5, "c")
    h.add(1.5, "c", restart=True)
    assert len(h) == 1 and h.newest() == (1.5, "c")
