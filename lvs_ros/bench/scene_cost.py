"""What a dressed scene costs to render: per stereo pair at one image size, today's white scene
beside a photo wall, the photo with the default decoys, and those through the realistic camera
effects (and the effects alone), rendered in this process at lvs demo's first start pose.
The configurations take turns frame by frame, so a change of the machine's load falls on all.

    python -m lvs_ros.bench.scene_cost [--width 640 --height 480 --frames 30 --photo astronaut]
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from ..core.camera import Intrinsics
from ..core.kinematics import LegEyeModel
from ..core.urdf_model import load_robot, urdf_path
from ..experiments.scenarios import default_runs
from ..sim.camera_effects import CameraEffects
from ..sim.dressing import SceneDressing
from ..sim.scene import StereoScene
from ..sim.scene_pictures import demo_start_q
from .procstat import loadavg


def measure(width: int, height: int, frames: int, photo: str, robot: str = "hoap1") -> dict:
    K = Intrinsics.from_vertical_fov(width, height, 1.0)
    model = LegEyeModel(load_robot(robot))
    run = default_runs(model)[0]
    q = demo_start_q(model, run)
    effects = CameraEffects("realistic", seed=0)
    scenes = {"white": SceneDressing(), "photo": SceneDressing(background=f"skimage:{photo}"),
              "photo+decoys": SceneDressing(background=f"skimage:{photo}", distractors="default")}
    opened = {}
    try:
        for name, dressing in scenes.items():
            opened[name] = StereoScene(urdf_path(robot), K, dressing=dressing)
            opened[name].set_target(run.target_xyz)
            opened[name].render(q, t=0.0)              # warm: textures, first frame
        pair = opened["white"].render(q, t=0.0)
        times: dict[str, list[float]] = {n: [] for n in [*scenes, "photo+decoys+effects", "effects"]}
        for k in range(frames):
            t = 0.01 * k
            for name, scene in opened.items():
                start = time.perf_counter()
                images = scene.render(q, t=t)
                times[name].append(time.perf_counter() - start)
                if name == "photo+decoys":
                    start = time.perf_counter()
                    for side, image in zip(("left", "right"), images):
                        effects.apply(image, side, t)
                    applied = time.perf_counter() - start
                    times["photo+decoys+effects"].append(times[name][-1] + applied)
            start = time.perf_counter()
            for side, image in zip(("left", "right"), pair):
                effects.apply(image, side, t)
            times["effects"].append(time.perf_counter() - start)
    finally:
        for scene in opened.values():
            scene.close()
    white = float(np.median(times["white"]))
    return {"width": width, "height": height, "frames": frames, "photo": photo,
            "per_pair_ms": {n: {"median": 1e3 * float(np.median(v)), "p90": 1e3 * float(np.percentile(v, 90)),
                                "ratio_to_white": float(np.median(v)) / white} for n, v in times.items()}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lvs_ros.bench.scene_cost", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--photo", default="astronaut")
    ap.add_argument("--json", metavar="PATH")
    args = ap.parse_args(argv)
    load = loadavg()
    result = measure(args.width, args.height, args.frames, args.photo)
    result["loadavg"] = [load, loadavg()]
    print(f"{args.width}x{args.height}, {args.frames} pairs each, load {load} -> {result['loadavg'][1]}")
    print("| scene | median ms per pair | p90 ms | median / white |\n|---|---|---|---|")
    for name, r in result["per_pair_ms"].items():
        print(f"| {name} | {r['median']:.1f} | {r['p90']:.1f} | {r['ratio_to_white']:.2f} |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
