"""`lvs demo` refusals before any node starts: a j3 the R(j3) table does not cover (with its
range and what to do), an existing bag, a start the leg cannot reach."""
import pytest

from lvs_ros.cli import main as lvs


@pytest.mark.parametrize("argv, message", [
    (["--j3", "200"], "--j3 200 deg is outside the R(j3) table's range, 0 to 70 deg"),
    (["--j3", "-20"], "choose --j3 in that range, or fit a table that covers it"),
    (["--j3-goal", "30", "--j3-max-velocity", "0"], "--j3-max-velocity must be > 0"),
])
def test_refused_with_the_reason_and_what_to_do(argv, message, capsys):
    assert lvs.main(["demo", *argv]) == 2
    out, err = capsys.readouterr()
    assert message in err and out == ""


def test_an_existing_bag_is_not_overwritten(tmp_path, capsys):
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "x").write_text("")
    assert lvs.main(["demo", "--j3", "30", "--bag", str(tmp_path / "bag")]) == 2
    assert "already exists; choose a new --bag path" in capsys.readouterr().err


def test_the_gaze_start_looks_away_from_the_midpoint():
    from lvs_ros.core.kinematics import LegEyeModel
    from lvs_ros.core.urdf_model import load_robot
    from lvs_ros.experiments import scenarios
    from lvs_ros.experiments.gaze import start_looking_away
    model = LegEyeModel(load_robot("hoap1"))
    for spec in scenarios.default_runs(model):
        assert spec.fixate_xyz is None
        assert start_looking_away(model, spec).fixate_xyz is not None, spec.label
