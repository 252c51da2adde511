"""Pictures of dressed scenes: for each photo, the left and right images of lvs demo's first
run at its start (j3 = 0, the cameras fixating between the tip and the target), with the
`default` decoys and the `realistic` camera effects, side by side in one PNG per photo.

    python -m lvs_ros.sim.scene_pictures --out docs/figures/scenes [--photos astronaut coffee ...]
"""
from __future__ import annotations

import argparse
import pathlib
import sys

import cv2
import numpy as np

from ..core.camera import Intrinsics
from ..core.kinematics import LegEyeModel
from ..core.urdf_model import load_robot, urdf_path
from ..experiments.scenarios import default_runs
from .camera_effects import CameraEffects
from .dressing import SceneDressing
from .scene import StereoScene

PHOTOS = ("astronaut", "coffee", "chelsea", "rocket")


def demo_start_q(model: LegEyeModel, run) -> dict[str, float]:
    """Joint angles of a run's start: the leg at its start, the cameras on its fixation point."""
    return {**model.leg_angles(np.asarray(run.start), run.j3),
            **model.camera_angles(*model.fixation_angles(run.fixation_point(model)))}


def render_pair(robot: str, K: Intrinsics, dressing: SceneDressing, effects: str = "none",
                seed: int = 0, t: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(left, right) RGB of lvs demo's first run's start in a dressed scene, through `effects`."""
    model = LegEyeModel(load_robot(robot))
    run = default_runs(model)[0]
    camera = CameraEffects(effects, seed)
    with StereoScene(urdf_path(robot), K, dressing=dressing) as scene:
        scene.set_target(run.target_xyz)
        images = scene.render(demo_start_q(model, run), t=t)
    return tuple(camera.apply(image, side, t) for side, image in zip(("left", "right"), images))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lvs_ros.sim.scene_pictures", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="docs/figures/scenes")
    ap.add_argument("--photos", nargs="+", default=list(PHOTOS), help="skimage.data photo names")
    ap.add_argument("--robot", default="hoap1")
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--distractors", default="default")
    ap.add_argument("--camera-effects", default="realistic")
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    K = Intrinsics.from_vertical_fov(args.width, args.height, 1.0)
    for photo in args.photos:
        dressing = SceneDressing(background=f"skimage:{photo}", distractors=args.distractors)
        left, right = render_pair(args.robot, K, dressing, args.camera_effects)
        path = out / f"{photo}.png"
        cv2.imwrite(str(path), cv2.cvtColor(np.hstack([left, right]), cv2.COLOR_RGB2BGR),
                    [cv2.IMWRITE_PNG_COMPRESSION, 9])
        print(f"wrote {path} (left | right, {args.width}x{args.height} each)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
