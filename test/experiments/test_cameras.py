"""The camera options of lvs demo / lvs sweep --graph as node parameters."""
import argparse

import pytest

from lvs_ros.cli.cameras import add_camera_arguments, overrides_from
from lvs_ros.experiments.cameras import camera_overrides, merged


def parse(*argv):
    ap = argparse.ArgumentParser()
    add_camera_arguments(ap)
    return overrides_from(ap.parse_args(list(argv)))


def test_no_option_changes_nothing():
    assert parse() == {} and camera_overrides() == {}


def test_each_option_as_its_parameters(tmp_path):
    assert parse("--distortion=-0.25,0,0,0,0", "--uncalibrated") == {"stereo_camera": {
        "pybullet.distortion": [-0.25, 0.0, 0.0, 0.0, 0.0], "pybullet.report_distortion": False}}
    got = parse("--camera-info-url", f"left.yaml,file://{tmp_path}/r.yaml")["stereo_camera"]
    assert got["left_camera_info_url"].endswith("/left.yaml") and got["left_camera_info_url"].startswith("/")
    assert got["right_camera_info_url"] == f"file://{tmp_path}/r.yaml"
    skew = parse("--capture-skew", "15")
    assert skew["stereo_camera"] == {"pybullet.capture_skew": 0.015}
    assert skew["blob_tracker"]["max_pair_skew"] == pytest.approx(0.016)


@pytest.mark.parametrize("argv", [["--distortion", "0.1,0.2"], ["--camera-info-url", "only_one.yaml"]])
def test_malformed_options_are_refused(argv):
    with pytest.raises(SystemExit):
        parse(*argv)


def test_explicit_parameters_win():
    assert merged({"stereo_camera": {"pybullet.capture_skew": 0.0}},
                  camera_overrides(capture_skew=0.01))["stereo_camera"] == {"pybullet.capture_skew": 0.0}
