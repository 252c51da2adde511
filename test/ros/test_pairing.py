"""Stereo pairing by nearest stamp within max_skew (ApproximateTime semantics, two streams)."""
import pytest

from lvs_ros.ros.pairing import StereoPairing

MS = 1_000_000


def test_exact_stamps_pair_exactly_with_no_skew_allowed():
    p = StereoPairing(0, 4)
    assert p.add("left", 10, "L10") is None
    assert p.add("left", 20, "L20") is None
    assert p.add("right", 20, "R20") == ("L20", "R20", 20, 20)
    assert p.dropped == 1             # L10 can no longer pair
    assert p.add("right", 31, "R31") is None and p.add("left", 30, "L30") is None   # 1 ns apart: no


def test_nearest_within_the_skew_and_never_further():
    p = StereoPairing(10 * MS, 4)
    assert p.add("left", 0, "L0") is None
    assert p.add("right", 15 * MS, "R15") is None          # 15 ms from L0 > 10 ms: waits
    assert p.add("left", 33 * MS, "L33") is None           # 18 ms from R15: waits
    assert p.add("right", 40 * MS, "R40") == ("L33", "R40", 33 * MS, 40 * MS)
    assert p.dropped == 2 and p.largest_skew_ns == 7 * MS   # L0 and R15 never paired


def test_an_exact_partner_wins_over_a_near_one():
    p = StereoPairing(20 * MS, 4)
    p.add("right", 95 * MS, "R95")
    p.add("right", 100 * MS, "R100")
    assert p.add("left", 100 * MS, "L100") == ("L100", "R100", 100 * MS, 100 * MS)
    assert p.dropped == 1


@pytest.mark.parametrize("queue", [1, 3])
def test_a_full_queue_drops_its_oldest(queue):
    p = StereoPairing(0, queue)
    for k in range(queue + 2):
        assert p.add("left", k, k) is None
    assert p.dropped == 2 and list(p.pending["left"]) == list(range(2, queue + 2))


def test_bad_arguments():
    with pytest.raises(ValueError):
        StereoPairing(-1, 4)
    with pytest.raises(ValueError):
        StereoPairing(0, 0)
