"""`lvs fit --from-bag`: pairing binocular states with joint_states of the same stamp, and the
argument errors (no graph: the bag of the graph test is test/graph/test_fit_from_bag.py)."""
import numpy as np
import pytest

from lvs_ros.cli import fit as fit_cli
from lvs_ros.experiments import fitting

NAMES = ("a", "b", "c", "d")
T = 33_333_333


def poses_stream(poses, frames):
    """joint_states of still poses, `frames` frames each, stamps one period apart; the V of a
    frame is the pose's own, except the last two frames of each pose, which carry the next
    pose's V (binocular_space taking the next pose's camera angles)."""
    joints, binocular = {}, {}
    k = 0
    for i, q in enumerate(poses):
        for f in range(frames):
            joints[k * T] = dict(zip(NAMES, q))
            nxt = poses[min(i + 1, len(poses) - 1)] if f >= frames - 2 else q
            binocular[k * T] = (np.array(nxt[:3]) * 10.0, True)
            k += 1
    return binocular, joints


def test_one_pair_per_still_pose_and_never_a_contaminated_frame():
    poses = [(0.1 * i, 0.2, 0.3, 0.0) for i in range(1, 6)]
    binocular, joints = poses_stream(poses, 5)
    V, q, counts = fitting.pair_samples(binocular, joints, names=NAMES)
    assert len(V) == 5 and np.allclose(V, q[:, :3] * 10.0)     # every pair is its own pose's
    assert counts["pairs"] == 5 and counts["same_pose"] == 5 and counts["not_settled"] == 15
    V, q, counts = fitting.pair_samples(binocular, joints, names=NAMES, all_frames=True)
    assert len(V) == 10 and np.allclose(V, q[:, :3] * 10.0)


def test_unmatched_and_invalid_are_counted_not_paired():
    poses = [(0.1 * i, 0.2, 0.3, 0.0) for i in range(1, 4)]
    binocular, joints = poses_stream(poses, 6)
    binocular[7 * T + 1] = (np.ones(3), True)       # a stamp no joint_states has
    binocular[T] = (np.full(3, np.nan), False)      # tip not seen
    del joints[8 * T]
    V, q, counts = fitting.pair_samples(binocular, joints, names=NAMES)
    assert counts["unmatched_binocular"] == 2 and counts["tip_invalid"] == 1
    assert counts["unmatched_joint_states"] == 0
    assert np.allclose(V, q[:, :3] * 10.0) and len(V) == 3


def test_from_bag_needs_out_and_compare_needs_from_bag(capsys):
    with pytest.raises(SystemExit):
        fit_cli.main(["--from-bag", "B"])
    assert "--from-bag needs --out TABLE" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        fit_cli.main(["--compare", "T", "--no-table"])
    assert "go with --from-bag" in capsys.readouterr().err


def test_a_missing_bag_is_an_error_not_a_traceback(tmp_path, capsys):
    assert fit_cli.main(["--from-bag", str(tmp_path / "none"), "--out", str(tmp_path / "t.yaml")]) == 1
    assert "does not exist" in capsys.readouterr().err
