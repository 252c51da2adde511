"""`lvs bench tracker-cost`: what the trackers cost per stereo pair, side by side on the same
frames, interleaved frame by frame so that a shared machine's load falls on all of them alike.

The frames are `lvs bench tracking`'s (bench.tracking_scenes): the start-to-converged paths of
the sweep's pairs at j3 = 0, 30, 60 deg, rendered once with the scene's options and kept in
memory. Each tracker tracks every path as blob_tracker tracks a run (a fresh tracker at each
start: a full search, then its windows). Timed is the tracking call alone, as process time
(the process's CPU, all threads; OpenCV's threads as blob_tracker's `opencv_threads`, 1 by
default), per stereo pair:

  window      today's per-image core.tracking.WindowTracker, one per camera
  robust      core.stereo_tracking.StereoTracker (blob_tracker `robust: true`)
  reference   --reference DIR: the StereoTracker of another checkout's lvs_ros/core (a git
              worktree of an earlier commit, say), its answers compared with robust's

Prints one JSON line per tracker (median, p90, p99, mean [ms]) and the ratios of the medians
to the window tracker's; --json F writes them with the run's settings. With --reference also
how many features' answers differ (found, detail, confidence, or a point by more than 1e-6 px).
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import math
import pathlib
import sys
import time

import cv2
import numpy as np

from ..core import stereo_tracking, tracking
from ..core.camera import Intrinsics
from ..core.urdf_model import urdf_path
from ..sim.camera_effects import CameraEffects
from ..sim.dressing import SceneDressing
from ..sim.scene import StereoScene
from . import procstat
from .tracking_scenes import TIGHT_TARGET_HSV, TIGHT_TIP_HSV, add_scene_arguments, pairs_for


def render_paths(args) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """The stereo frames of each pair's path from its start to its converged pose."""
    K = Intrinsics.from_vertical_fov(args.width, args.height, args.vertical_fov)
    dressing = SceneDressing(background="" if args.background in ("", "white") else args.background,
                             distractors=args.distractors)
    effects = CameraEffects(args.camera_effects, seed=args.seed)
    paths, frame = [], 0
    with StereoScene(urdf_path(args.robot), K, dressing=dressing) as scene:
        m = scene.model
        for j3, pair in pairs_for(m, K, args.poses, args.seed):
            q_cam = m.camera_angles(*m.fixation_angles(0.5 * (pair.start_xyz + pair.target_xyz)))
            scene.set_target(pair.target_xyz)
            goal = m.inverse_kinematics(pair.target_xyz, j3)
            path = []
            for k in range(args.steps + 1):
                q = {**m.leg_angles(pair.start_joints + (goal - pair.start_joints) * k / args.steps, j3), **q_cam}
                t = frame / 30.0   # the frames' sim times, as bench.tracking_scenes
                frame += 1
                path.append(tuple(effects.apply(im, side, t) for im, side in zip(scene.render(q, t=t), ("left", "right"))))
            paths.append(path)
    return paths


def load_core(root: str, name: str = "lvs_reference_core"):
    """The stereo_tracking module of the lvs_ros/core package under root, imported as a
    package of its own (its relative imports resolve inside it)."""
    core = pathlib.Path(root) / "lvs_ros" / "core"
    if not (core / "stereo_tracking.py").is_file():
        raise SystemExit(f"lvs bench tracker-cost: {core / 'stereo_tracking.py'} does not exist")
    spec = importlib.util.spec_from_file_location(name, core / "__init__.py", submodule_search_locations=[str(core)])
    package = importlib.util.module_from_spec(spec)
    sys.modules[name] = package
    spec.loader.exec_module(package)
    return importlib.import_module(f"{name}.stereo_tracking")


def window_tracker(finders):
    windows = [tracking.WindowTracker(finders) for _ in range(2)]
    return lambda left, right: [w.track(im) for w, im in zip(windows, (left, right))]


def same(a: dict, b: dict, tol: float = 1e-6) -> int:
    """How many features of two StereoTracker answers differ."""
    differ = 0
    for name, fa in a.items():
        fb = b[name]
        points = [(p.u, p.v, q.u, q.v) for p, q in ((fa.left, fb.left), (fa.right, fb.right)) if p.found and q.found]
        differ += (fa.found != fb.found or fa.detail != fb.detail or fa.confidence != fb.confidence
                   or any(max(abs(u - s), abs(v - t)) > tol for u, v, s, t in points))
    return differ


def run(args) -> dict:
    tip, target = (TIGHT_TIP_HSV, TIGHT_TARGET_HSV) if args.hsv == "tight" else (tracking.TIP_HSV, tracking.TARGET_HSV)
    finders = {"tip": (tip, "sphere"), "target": (target, "ring")}
    makers = {"window": lambda: window_tracker(finders),
              "robust": lambda: stereo_tracking.StereoTracker(
                  finders, stereo_tracking.StereoTrackerConfig(bead_contrast=args.bead_contrast)).track}
    if args.reference:
        reference = load_core(args.reference)
        makers["reference"] = lambda: reference.StereoTracker(finders).track
    paths = render_paths(args)
    threads = cv2.getNumThreads()
    cv2.setNumThreads(args.opencv_threads)
    cost = {name: [] for name in makers}
    differ = 0
    load_start = procstat.loadavg()
    try:
        for _ in range(args.repeat):
            for path in paths:
                trackers = {name: make() for name, make in makers.items()}
                for left, right in path:
                    answers = {}
                    for name, track in trackers.items():
                        t0 = time.process_time()
                        answers[name] = track(left, right)
                        cost[name].append(time.process_time() - t0)
                    if "reference" in answers:
                        differ += same(answers["robust"], answers["reference"])
    finally:
        cv2.setNumThreads(threads)

    def summary(c):
        ms = 1e3 * np.asarray(c)
        return {"median": float(np.median(ms)), "p90": float(np.percentile(ms, 90)),
                "p99": float(np.percentile(ms, 99)), "mean": float(ms.mean()), "pairs": len(ms)}
    doc = {"ms_per_pair": {name: summary(c) for name, c in cost.items()}}
    base = doc["ms_per_pair"]["window"]["median"]
    doc["median_over_window"] = {name: s["median"] / base for name, s in doc["ms_per_pair"].items() if name != "window"}
    if args.reference:
        doc["median_robust_over_reference"] = doc["ms_per_pair"]["robust"]["median"] / \
            doc["ms_per_pair"]["reference"]["median"]
        doc["features_differing_from_reference"] = differ
    doc["run"] = {k: getattr(args, k) for k in ("background", "distractors", "camera_effects", "hsv", "width", "height",
                                                "poses", "steps", "repeat", "seed", "opencv_threads", "reference",
                                                "bead_contrast")}
    doc["run"]["loadavg"] = {"start": load_start, "end": procstat.loadavg()}
    return doc


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="lvs bench tracker-cost", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scene_arguments(ap)
    ap.add_argument("--poses", type=int, default=6, help="as lvs bench tracking: poses / 2 paths")
    ap.add_argument("--steps", type=int, default=8, help="frames from each start to its converged pose")
    ap.add_argument("--repeat", type=int, default=3, help="track every path this many times")
    ap.add_argument("--hsv", choices=("tight", "default"), default="tight",
                    help="colour ranges: tight about the simulation's pure colours, or blob_tracker's defaults")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--vertical-fov", type=float, default=1.0, help="[rad]")
    ap.add_argument("--robot", default="hoap1")
    ap.add_argument("--seed", type=int, default=21)
    ap.add_argument("--opencv-threads", type=int, default=1, help="as blob_tracker's opencv_threads (its default 1)")
    ap.add_argument("--reference", metavar="DIR", help="a checkout whose lvs_ros/core StereoTracker is timed beside")
    ap.add_argument("--bead-contrast", type=float, default=0.0, metavar="F",
                    help="this checkout's robust tracker with blob_tracker's bead_contrast F (the reference keeps its "
                         "defaults: --reference . times the same code with and without it)")
    ap.add_argument("--json", help="write the result here")
    args = ap.parse_args(argv)
    if min(args.poses, args.steps, args.repeat, args.width, args.height, args.opencv_threads) < 1:
        ap.error("--poses, --steps, --repeat, --width, --height and --opencv-threads must be >= 1")
    doc = run(args)
    for name, s in doc["ms_per_pair"].items():
        print(json.dumps({"tracker": name, **{k: round(v, 2) for k, v in s.items()}}))
    print(json.dumps({k: v for k, v in doc.items() if k not in ("ms_per_pair", "run")}))
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(doc, indent=1))
    return 0 if math.isfinite(doc["ms_per_pair"]["robust"]["median"]) else 1
