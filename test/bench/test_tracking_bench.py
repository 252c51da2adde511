"""lvs bench tracking: its JSON keys and pictures, and on a photo wall the verdict that
matters: today's tracker follows the photo (wrong), the robust one does not."""
import json

from lvs_ros.cli import main as cli


def run(tmp_path, name, *extra):
    path = tmp_path / f"{name}.json"
    assert cli.main(["bench", "tracking", "--poses", "2", "--steps", "2", "--json", str(path), *extra]) == 0
    return json.loads(path.read_text())


def test_keys_counts_and_pictures(tmp_path):
    doc = run(tmp_path, "white", "--images", str(tmp_path / "pictures"))
    assert {"poses", "correct", "lost", "wrong", "worst_px"} <= set(doc)
    assert doc["poses"] == 2 and doc["correct"] + doc["lost"] + doc["wrong"] + doc["off_2_to_5_px"] == 2
    assert len(list((tmp_path / "pictures").glob("*.png"))) == 2
    # the target's 3-D error from its found points with the true cameras: a bead fit on the
    # white scene is well under a millimetre; no outline finds (off by default)
    found = [r["target_mm"] for r in doc["rows"] if r["target_mm"] is not None]
    assert found and max(found) == doc["target_mm_max"] < 1.0, doc["rows"]
    assert doc["target_over_3_mm"] == 0 and doc["target_found_by_outline"] == 0


def test_on_a_photo_todays_tracker_is_wrong_and_the_robust_one_is_not(tmp_path):
    today = run(tmp_path, "today", "--background", "skimage:astronaut", "--tracker", "window", "--hsv", "default")
    robust = run(tmp_path, "robust", "--background", "skimage:astronaut", "--tip-prior", "25")
    assert today["wrong"] == 2 and today["worst_px"] > 20.0, today
    assert robust["wrong"] == 0 and robust["worst_px"] <= 5.0, robust


def test_the_reach_rule_keeps_every_reachable_target(tmp_path):
    """--target-reach-margin as blob_tracker's: the sweep's targets are within the leg's reach,
    so the verdicts are those without the rule (a wrong camera pose or K would refuse them)."""
    plain = run(tmp_path, "plain")
    ruled = run(tmp_path, "ruled", "--target-reach-margin", "0.03")
    assert ruled["run"]["target_reach_margin_m"] == 0.03
    assert [r["verdict"] for r in ruled["rows"]] == [r["verdict"] for r in plain["rows"]], ruled["rows"]
    assert not any("beyond the leg's reach" in r["target_detail"] for r in ruled["rows"]), ruled["rows"]


def test_as_graph_tracks_with_the_cameras_and_the_tracker_the_graph_runs_in_the_scene():
    """--as-graph reads the nodes' files under config/sim_graph.yaml's layers: a dressed scene
    brings real_scene's 640 x 480 cameras and robust tracker, the white world blob_tracker's
    defaults; these are the values the nodes would start with."""
    from lvs_ros.bench.tracking_scenes import graph_settings
    from lvs_ros.core import stereo_tracking
    from lvs_ros.ros.schemas import stereo_tracker_config
    dressed, camera = graph_settings({"pybullet.background": "skimage:astronaut"})
    assert camera == (640, 480, 1.0) and dressed.robust and dressed.tip_prior_radius == 50.0
    config = stereo_tracker_config(dressed)
    assert (config.coarse_tip, config.target_hold, config.row_tolerance, config.bead_contrast) == (True, True, 8.0, 0.85)
    white, camera = graph_settings({"pybullet.background": "white"})
    assert camera == (320, 240, 1.0) and not white.robust
    assert stereo_tracker_config(white) == stereo_tracking.StereoTrackerConfig()


def test_as_graph_on_a_photo_scores_at_the_graph_size(tmp_path):
    doc = run(tmp_path, "as_graph", "--as-graph", "--background", "skimage:astronaut", "--distractors", "default")
    assert (doc["run"]["width"], doc["run"]["height"], doc["run"]["tip_prior_px"]) == (640, 480, 50.0)
    assert doc["run"]["config"]["coarse_tip"] and doc["wrong"] == 0, doc["rows"]
