"""`lvs bench --quick --json PATH`: one short run of the real node graph (small pre-rendered
images, a few seconds) writes the summary JSON with its keys and types; no timing asserted."""
import json

import pytest

from lvs_ros.bench.pipeline import quick_summary
from lvs_ros.cli import bench

GRAPH_NODES = {"stereo_camera", "blob_tracker", "binocular_space", "lvs_controller", "hoap1_bridge"}


def test_quick_json_writes_the_summary_of_one_run(tmp_path):
    path = tmp_path / "quick" / "bench.json"
    argv = ["--quick", "--json", str(path), "--out", str(tmp_path / "out"),
            "--width", "320", "--height", "240", "--rate", "30", "--seconds", "3", "--warmup", "1"]
    assert bench.main(argv) == 0
    doc = json.loads(path.read_text())
    assert {"frames_published", "frames_lost", "latency_ms", "cpu_percent"} <= set(doc)
    assert isinstance(doc["frames_published"], int) and isinstance(doc["frames_lost"], int)
    assert doc["frames_published"] > 0 and 0 <= doc["frames_lost"] <= doc["frames_published"]
    assert set(doc["latency_ms"]) == {"p50", "p99"}
    assert all(isinstance(v, float) for v in doc["latency_ms"].values())
    assert doc["latency_ms"]["p50"] <= doc["latency_ms"]["p99"]
    assert set(doc["cpu_percent"]) == GRAPH_NODES
    assert all(isinstance(v, float) and v >= 0 for v in doc["cpu_percent"].values())
    run = doc["run"]
    assert run["ok"] and (run["width"], run["height"], run["rate_hz"], run["seconds"]) == (320, 240, 30.0, 3.0)
    assert run["camera"] == "synthetic" and run["transport"] == "default" and run["tracker"] == "track"
    stages = run["stages_ms"]
    assert list(stages) == ["camera_out", "features_out", "binocular_out", "command_out", "command_received"]
    assert stages["command_received"] == doc["latency_ms"]      # the headline is the last stage


def test_quick_summary_of_a_failed_run_says_so():
    doc = quick_summary({"ok": False, "error": "node died: blob_tracker", "spec": {"width": 640}})
    assert doc["frames_published"] == 0 and doc["latency_ms"] == {"p50": None, "p99": None}
    assert doc["cpu_percent"] == {} and not doc["run"]["ok"] and "blob_tracker" in doc["run"]["error"]


@pytest.mark.parametrize("argv", [["--json", "x.json"], ["--quick", "--width", "320"]])
def test_json_and_size_flags_need_quick_json(argv):
    with pytest.raises(SystemExit):
        bench.main(argv)


def test_frozen_tracker_answers_every_frame_without_tracking(tmp_path):
    """--tracker frozen (bench.frozen_tracker): the graph still answers the frames, with the
    node that tracked only the first pair in blob_tracker's place (its log says so)."""
    path = tmp_path / "frozen.json"
    argv = ["--quick", "--json", str(path), "--out", str(tmp_path / "out"), "--tracker", "frozen",
            "--width", "320", "--height", "240", "--rate", "30", "--seconds", "3", "--warmup", "1"]
    assert bench.main(argv) == 0
    doc = json.loads(path.read_text())
    assert doc["run"]["ok"] and doc["run"]["tracker"] == "frozen"
    assert doc["frames_published"] > 0 and doc["run"]["frames_answered"] > 0
    assert set(doc["cpu_percent"]) == GRAPH_NODES
    logs = list((tmp_path / "out").rglob("blob_tracker.log"))
    assert logs and "frozen: tracking each camera's first image only" in logs[0].read_text()


def test_scene_options_reach_the_benchmarks_camera(tmp_path):
    """--background, --distractors, --camera-effects: the run's stereo_camera renders that
    scene (its log names it) and the summary records it."""
    path = tmp_path / "scene.json"
    argv = ["--quick", "--json", str(path), "--out", str(tmp_path / "out"), "--background", "skimage:coffee",
            "--distractors", "default", "--camera-effects", "realistic",
            "--width", "160", "--height", "120", "--rate", "15", "--seconds", "2", "--warmup", "1"]
    bench.main(argv)      # the outcome of the run is the tracker's: not asserted
    doc = json.loads(path.read_text())
    assert doc["run"]["scene"] == {"pybullet.background": "skimage:coffee", "pybullet.distractors": "default",
                                   "pybullet.camera_effects": "realistic"}
    logs = list((tmp_path / "out").rglob("stereo_camera.log"))
    assert logs and "background 'skimage:coffee', distractors 'default', camera effects 'realistic'" \
        in logs[0].read_text()


def test_node_parameters_reach_the_benchmarks_graph(tmp_path):
    """-p NODE.PARAM:=VALUE, as lvs demo takes it: the node runs with it (blob_tracker's log
    names its min_area) and the summary records it."""
    path = tmp_path / "params.json"
    argv = ["--quick", "--json", str(path), "--out", str(tmp_path / "out"), "-p", "blob_tracker.robust:=true",
            "-p", "blob_tracker.min_area:=9.5",
            "--width", "160", "--height", "120", "--rate", "15", "--seconds", "2", "--warmup", "1"]
    bench.main(argv)      # the outcome of the run is the tracker's: not asserted
    doc = json.loads(path.read_text())
    assert doc["run"]["params"] == {"blob_tracker.robust": True, "blob_tracker.min_area": 9.5}
    assert "blob_tracker.min_area=9.5" in doc["run"]["label"]
    logs = list((tmp_path / "out").rglob("blob_tracker.log"))
    assert logs and "min_area 9.5" in logs[0].read_text()
