"""`lvs bench tracker-cost`: the trackers timed side by side on the same rendered frames, and
the robust tracker's answers unchanged by how it labels its masks."""
import argparse
import json
import pathlib

import cv2
import pytest

from lvs_ros.bench import tracker_cost
from lvs_ros.bench.tracking_scenes import TIGHT_TARGET_HSV, TIGHT_TIP_HSV
from lvs_ros.core import stereo_tracking, tracking

ROOT = pathlib.Path(__file__).resolve().parents[2]


def scene_args(**kw):
    base = dict(background="skimage:astronaut", distractors="default", camera_effects="realistic", poses=2,
                steps=3, width=320, height=240, vertical_fov=1.0, robot="hoap1", seed=21)
    return argparse.Namespace(**{**base, **kw})


@pytest.fixture(scope="module")
def paths():
    return tracker_cost.render_paths(scene_args())


def opencv_components(mask):
    return cv2.connectedComponentsWithStats(mask, connectivity=8)


@pytest.mark.parametrize("hsv", ["tight", "default"])
def test_the_robust_trackers_answers_do_not_depend_on_how_its_masks_are_labelled(paths, hsv, monkeypatch):
    # core.tracking.components against OpenCV's own connectedComponentsWithStats: on a photo
    # with the decoys and the camera effects, every feature's decision and point the same
    tip, target = (TIGHT_TIP_HSV, TIGHT_TARGET_HSV) if hsv == "tight" else (tracking.TIP_HSV, tracking.TARGET_HSV)
    finders = {"tip": (tip, "sphere"), "target": (target, "ring")}
    ours = []
    for path in paths:
        t = stereo_tracking.StereoTracker(finders)
        ours += [t.track(left, right) for left, right in path]
    monkeypatch.setattr(tracking, "components", opencv_components)
    theirs = []
    for path in paths:
        t = stereo_tracking.StereoTracker(finders)
        theirs += [t.track(left, right) for left, right in path]
    assert len(ours) == len(theirs) == sum(len(p) for p in paths)
    assert ours == theirs   # StereoFeature equality: the same Blobs (floats), confidences and details
    assert any(f.found for frame in ours for f in frame.values())


def test_tracker_cost_times_every_tracker_and_compares_with_a_reference(tmp_path, capsys):
    out = tmp_path / "cost.json"
    # 3 paths (one per j3) of 2 frames; the reference: this checkout itself, loaded as a package of its own
    assert tracker_cost.main(["--background", "white", "--poses", "2", "--steps", "1", "--repeat", "1",
                              "--width", "160", "--height", "120", "--reference", str(ROOT),
                              "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert set(doc["ms_per_pair"]) == {"window", "robust", "reference"}
    for s in doc["ms_per_pair"].values():
        assert s["pairs"] == 6 and 0 < s["median"] <= s["p99"]
    assert doc["features_differing_from_reference"] == 0
    assert set(doc["median_over_window"]) == {"robust", "reference"}
    assert doc["run"]["opencv_threads"] == 1 and len(doc["run"]["loadavg"]["start"]) == 3
    assert '"tracker": "robust"' in capsys.readouterr().out


def test_a_reference_without_the_tracker_is_an_error(tmp_path):
    with pytest.raises(SystemExit, match="stereo_tracking.py does not exist"):
        tracker_cost.main(["--reference", str(tmp_path)])
