"""Capture skew: the right eye's pose is the joints extrapolated over the skew with the newest
joint velocities, its stamp the left's plus the skew to the nanosecond."""
import pytest

from lvs_ros.sim.capture_skew import CaptureSkew

Q = {"j0": 0.1, "j1": -0.4, "j2": 1.2, "j3": 0.5}


def test_no_skew_is_both_eyes_at_once():
    skew = CaptureSkew(0.0)
    assert not skew and skew.seconds == 0.0
    skew.observe(list(Q), [1.0, 2.0, 3.0, 4.0])
    assert skew.right_pose(Q) == Q
    assert skew.right_stamp_ns(123_456_789) == 123_456_789


def test_right_pose_moves_each_joint_by_its_velocity_times_the_skew():
    skew = CaptureSkew(0.03)
    assert skew and skew.skew_ns == 30_000_000
    skew.observe(list(Q), [2.0, -1.5, 0.0, 0.25])
    later = skew.right_pose(Q)
    assert later == pytest.approx({"j0": 0.16, "j1": -0.445, "j2": 1.2, "j3": 0.5075})
    assert Q["j0"] == 0.1                       # the pose given is not changed


def test_right_stamp_is_exact_in_nanoseconds():
    skew = CaptureSkew(0.005)
    left = 1_700_000_000 * 1_000_000_000 + 999_999_999     # a stamp a float would round
    assert skew.right_stamp_ns(left) - left == 5_000_000
    assert CaptureSkew(0.0150000004).skew_ns == 15_000_000   # rounded, not truncated


@pytest.mark.parametrize("velocities", [[], [1.0, 2.0]])
def test_without_one_velocity_per_joint_the_joints_stand_still(velocities):
    skew = CaptureSkew(0.03)
    skew.observe(list(Q), [1.0] * len(Q))
    skew.observe(list(Q), velocities)            # a newer message without usable velocities
    assert skew.right_pose(Q) == Q


def test_the_newest_velocities_replace_the_older_and_unknown_joints_stand_still():
    skew = CaptureSkew(0.01)
    skew.observe(["j0", "j1"], [1.0, 1.0])
    skew.observe(["j1"], [-2.0])
    assert skew.right_pose(Q) == pytest.approx({"j0": 0.1, "j1": -0.42, "j2": 1.2, "j3": 0.5})
