"""`lvs explore` argument errors (no graph is started), the poses it samples, and the URDF
variant of a robot that differs from its URDF."""
import math

import numpy as np
import pytest

from lvs_ros.cli import explore as explore_cli
from lvs_ros.cli import main as lvs_main
from lvs_ros.core import fit
from lvs_ros.core.kinematics import LegEyeModel
from lvs_ros.core.lvs_table import load_table
from lvs_ros.core.urdf_model import load_robot, share_dir, urdf_path
from lvs_ros.experiments import explore


@pytest.mark.parametrize("argv, message", [
    ([], "the following arguments are required: --out"),
    (["--out", "B", "--points", "0"], "--points must be at least 1"),
    (["--out", "B", "--frames-per-pose", "3"], "--frames-per-pose must be at least 4"),
    (["--out", "B", "--min-visible", "1.5"], "--min-visible must be within 0..1"),
    (["--out", "B", "--points", "x"], "invalid int value"),
])
def test_argument_errors(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        explore_cli.parse_args(argv)
    assert exc.value.code == 2 and message in capsys.readouterr().err


def test_an_existing_bag_is_not_overwritten(tmp_path, capsys):
    with pytest.raises(SystemExit):
        explore_cli.parse_args(["--out", str(tmp_path)])
    assert "exists: give a new bag directory" in capsys.readouterr().err


def test_registered_in_lvs():
    assert lvs_main.COMMANDS["explore"][0] == "lvs_ros.cli.explore"


def test_poses_lie_in_the_tables_region_at_its_j3_values():
    model = LegEyeModel(load_robot("hoap1"))
    table = load_table(share_dir() / "config" / "hoap1_lvs_table.yaml")
    region = explore.region_of_table(table)
    j3_values = np.radians([0.0, 40.0])
    poses, rejected = explore.explore_poses(model, region, j3_values, 10, np.random.default_rng(0))
    assert len(poses) == 20 and sorted(rejected) == ["hidden", "out_of_view", "unreachable"]
    for k, q in enumerate(poses):
        assert q[3] == j3_values[k // 10] and model.within_limits(q[:3])
        d = model.tip_position(q[:3], q[3]) - model.hip_center
        assert region["r"][0] - 1e-9 <= np.linalg.norm(d) <= region["r"][1] + 1e-9
    again, _ = explore.explore_poses(model, region, j3_values, 10, np.random.default_rng(0))
    assert np.array_equal(np.array(poses), np.array(again))


def test_variant_urdf_lengthens_the_leg_and_offsets_j1(tmp_path):
    src = urdf_path("hoap1")
    before = src.read_bytes()
    path = explore.variant_urdf(src, tmp_path / "true.urdf", 1.1, {"j1_hip_pitch": math.radians(5.0)})
    assert src.read_bytes() == before
    nominal, true = LegEyeModel(load_robot("hoap1")), LegEyeModel(load_robot(str(path)))
    assert fit.reach(true) == pytest.approx(1.1 * fit.reach(nominal), rel=1e-9)
    # the true tip at a reading q is the nominal chain, 10 % longer, at q + 5 deg on j1
    for q in ([0.1, 0.5, 1.2], [-0.3, 0.9, 0.7]):
        j3 = 0.4
        shifted = np.array(q) + [0.0, math.radians(5.0), 0.0]
        expect = nominal.hip_center + 1.1 * (nominal.tip_position(shifted, j3) - nominal.hip_center)
        assert np.allclose(true.tip_position(q, j3), expect, atol=1e-9)
    # the head is where it was
    assert np.allclose(true.camera_pose("left", {}), nominal.camera_pose("left", {}))
