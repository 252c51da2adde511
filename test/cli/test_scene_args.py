"""The scene options of lvs demo / sweep --graph / launch sim / bench become stereo_camera
parameters, checked before any node starts."""
import argparse

import cv2
import numpy as np
import pytest

from lvs_ros.cli import scene_args


def parser():
    ap = argparse.ArgumentParser(prog="lvs test")
    scene_args.add_arguments(ap)
    return ap


def test_options_become_stereo_camera_parameters(tmp_path, monkeypatch):
    photo = tmp_path / "room.png"
    cv2.imwrite(str(photo), np.zeros((4, 4, 3), np.uint8))
    monkeypatch.chdir(tmp_path)
    ap = parser()
    args = ap.parse_args(["--background", "room.png", "--distractors", "default", "--camera-effects", "realistic"])
    overrides = scene_args.add_to_overrides({"stereo_camera": {"width": 640}}, args, ap)
    assert overrides == {"stereo_camera": {"width": 640, "pybullet.background": str(photo),
                                           "pybullet.distractors": "default",
                                           "pybullet.camera_effects": "realistic"}}
    assert scene_args.add_to_overrides({}, ap.parse_args([]), ap) == {}
    assert scene_args.stereo_parameters(ap.parse_args(["--background", "skimage:coffee"])) == {
        "pybullet.background": "skimage:coffee"}


@pytest.mark.parametrize("argv, named", [(["--background", "skimage:nosuch"], "nosuch"),
                                         (["--distractors", "clutter"], "clutter"),
                                         (["--camera-effects", "grainy"], "grainy")])
def test_bad_values_are_argument_errors(argv, named, capsys):
    with pytest.raises(SystemExit) as exc:
        scene_args.stereo_parameters(parser().parse_args(argv), parser())
    assert exc.value.code == 2 and named in capsys.readouterr().err


def test_sweep_takes_them_with_graph_only(capsys):
    from lvs_ros.cli.sweep import main
    with pytest.raises(SystemExit):
        main(["--distractors", "default"])
    assert "go with --graph" in capsys.readouterr().err
