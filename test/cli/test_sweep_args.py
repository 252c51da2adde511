"""`lvs sweep`'s default output folders: a graph sweep and the model's sweep of the same pairs
do not overwrite each other."""
import pytest

from lvs_ros.cli import sweep


@pytest.mark.parametrize("argv, out", [
    (["--methods", "lvs"], "out/sweep"),
    (["--graph"], "out/sweep_graph"),
    (["--graph", "--out", "elsewhere"], "elsewhere"),
])
def test_each_mode_has_its_own_default_out(monkeypatch, argv, out):
    seen = {}
    monkeypatch.setattr(sweep, "run_sweep", lambda args, command: seen.setdefault("out", args.out) and 0)
    sweep.main(argv)
    assert seen["out"] == out


def test_graph_sweep_takes_node_parameters_as_lvs_demo_does(monkeypatch, tmp_path):
    from lvs_ros.experiments.sweep import graph_overrides
    seen = {}
    monkeypatch.setattr(sweep, "run_sweep", lambda args, command: seen.setdefault("args", args) and 0)
    sweep.main(["--graph", "--background", "skimage:astronaut", "-p", "blob_tracker.robust:=true",
                "-p", "blob_tracker.tip_hsv_low:=[21,190,100]", "-p", "lvs_controller.gain:=3.5",
                "-p", "stereo_camera.pybullet.background:=skimage:coffee"])
    args = seen["args"]
    assert args.param_overrides == {"blob_tracker": {"robust": True, "tip_hsv_low": [21, 190, 100]},
                                    "lvs_controller": {"gain": 3.5},
                                    "stereo_camera": {"pybullet.background": "skimage:coffee"}}
    got = graph_overrides(args, tmp_path / "table.yaml")
    # -p wins over the sweep's own options (--lvs-gain's default, --background)
    assert got["lvs_controller"] == {"gain": 3.5, "table": str(tmp_path / "table.yaml"), "adaptive_gain": False}
    assert got["stereo_camera"]["pybullet.background"] == "skimage:coffee"
    assert got["blob_tracker"] == {"robust": True, "tip_hsv_low": [21, 190, 100]}


@pytest.mark.parametrize("argv, message", [
    (["-p", "blob_tracker.robust:=true"], "goes with --graph"),
    (["--graph", "-p", "robust:=true"], "NODE.PARAM:=VALUE"),
])
def test_node_parameters_need_the_graph_and_a_node(monkeypatch, capsys, argv, message):
    monkeypatch.setattr(sweep, "run_sweep", lambda args, command: 0)
    with pytest.raises(SystemExit) as exc:
        sweep.main(argv)
    assert exc.value.code != 0
    assert message in capsys.readouterr().err + str(exc.value.code)


def test_the_report_names_the_graph_cameras_when_a_layer_sets_their_size():
    from lvs_ros.core import simulate
    from lvs_ros.experiments.sweep import _camera_line
    K = simulate.default_intrinsics()
    model = _camera_line(K, None)
    assert model.startswith(f"{K.width}x{K.height}, f = ")
    assert _camera_line(K, {"stereo_camera": {"width": K.width, "height": K.height}}) == model
    assert _camera_line(K, {"stereo_camera": {"width": 640, "height": 480}}) == \
        f"640x480 in the graph (its stereo_camera parameters); the pairs drawn with the model's {model}"
