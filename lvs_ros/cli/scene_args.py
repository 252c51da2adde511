"""The scene options shared by `lvs demo`, `lvs sweep --graph`, `lvs launch sim` and `lvs bench`:
what stereo_camera's pybullet backend shows besides the robot and the target (docs/scenes.md).

    --background PATH|skimage:NAME   a photo on a wall behind the workspace
    --distractors PRESET|FILE        decoys: none, default, or a YAML file
    --camera-effects PRESET|FILE     none, realistic, or a YAML file

Each becomes a stereo_camera parameter (pybullet.background, .distractors, .camera_effects),
and a scene so dressed brings the graph's `real_scene` overrides (launcher.Graph);
files are passed as absolute paths (the nodes run in other directories). The values are checked
here, before any node starts, with the messages the node would give.
"""
from __future__ import annotations

import argparse
import pathlib

OPTIONS = (("background", "pybullet.background"), ("distractors", "pybullet.distractors"),
           ("camera_effects", "pybullet.camera_effects"))


def add_arguments(ap: argparse.ArgumentParser) -> None:
    group = ap.add_argument_group(
        "scene (stereo_camera's pybullet backend; docs/scenes.md)",
        "a dressed scene also runs blob_tracker with the graph's real_scene settings (the robust "
        "tracker, config/sim_graph.yaml); -p blob_tracker.NAME:=VALUE overrides them")
    group.add_argument("--background", metavar="PATH|skimage:NAME",
                       help="a photo on a wall behind the workspace: an image file or a photo "
                            "scikit-image ships (skimage:astronaut); default: the white world")
    group.add_argument("--distractors", metavar="PRESET|FILE",
                       help="decoys: none (default), default (a yellow ball, a red ring and a red "
                            "patch in view, outside the workspace) or a YAML file")
    group.add_argument("--camera-effects", metavar="PRESET|FILE",
                       help="camera noise, defocus, gain drift, MJPEG: none (default), realistic or "
                            "a YAML file")


def _absolute(value: str) -> str:
    """A file value as an absolute path; presets and skimage:NAME unchanged."""
    path = pathlib.Path(value)
    return str(path.resolve()) if value and not value.startswith("skimage:") and path.exists() else value


def stereo_parameters(args, ap: argparse.ArgumentParser | None = None) -> dict:
    """{parameter: value} for stereo_camera of the scene options given (none: {}); a value that
    cannot be used is an argparse error (ap) or a ValueError naming it."""
    from ..sim.camera_effects import parse_effects
    from ..sim.dressing import load_image, parse_distractors
    checks = {"background": load_image, "distractors": lambda v: parse_distractors(v, preset=lambda n: ()),
              "camera_effects": parse_effects}
    out = {}
    for option, parameter in OPTIONS:
        value = getattr(args, option, None)
        if value is None:
            continue
        value = _absolute(value)
        try:
            if value:
                checks[option](value)
        except ValueError as exc:
            if ap is None:
                raise
            ap.error(f"--{option.replace('_', '-')}: {exc}")
        out[parameter] = value
    return out


def add_to_overrides(overrides: dict, args, ap: argparse.ArgumentParser | None = None) -> dict:
    """overrides ({node: {parameter: value}}) with the scene options put under stereo_camera."""
    scene = stereo_parameters(args, ap)
    if scene:
        overrides.setdefault("stereo_camera", {}).update(scene)
    return overrides
