"""Offline bias of the tracked tip and target image points, no ROS graph.

Renders the robot with lvs_ros.sim.scene.StereoScene at many poses, cameras fixating as the
demo does (the midpoint of start and target), tracks the tip marker and the ring target in
both images and compares them with the true projections (core.camera.project) of the URDF
tip point (kinematics tip_position) and of the target point. The stereo image errors become
3-D errors by triangulation (midpoint of the two rays). "before" is the plain blob centroid
for the tip and the ellipse fitted to every red pixel for the ring; "after" is
tracking.find_sphere_hsv and tracking.find_ring_hsv (beads and diameters).

The predicted final error of a converged servo: at convergence the tracked tip and target
coincide in both images, so the tip stops where the two 3-D biases differ:
|(X_tip_tracked - tip) - (X_target_tracked - target)| with the tip on the target.

    python -m lvs_ros.bench.tip_bias [--random 20] [--width 320 --height 240] [--json PATH]
"""
from __future__ import annotations

import argparse
import json
import math
import time
import timeit

import numpy as np

from ..experiments.scenarios import DEFAULT_RUNS, spherical_point
from ..core import tracking
from ..core.camera import Intrinsics, project
from ..core.fit import PAPER_SPHERICAL_REGION
from ..core.kinematics import WorkspaceError
from ..core.simulate import sample_pairs
from ..core.urdf_model import urdf_path
from ..sim.scene import StereoScene


def ray(T: np.ndarray, K: Intrinsics, u: float, v: float) -> tuple[np.ndarray, np.ndarray]:
    """Origin and unit direction (base_link) of the ray through pixel (u, v)."""
    d = T[:3, :3] @ np.array([(u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0])
    return T[:3, 3], d / np.linalg.norm(d)


def triangulate(poses, K: Intrinsics, uv) -> np.ndarray:
    """The point nearest to the rays of the pixels uv = ((u_l, v_l), (u_r, v_r)) in the cameras
    of poses (left, right) [m]: least squares over the perpendicular distances."""
    A, b = np.zeros((3, 3)), np.zeros(3)
    for T, (u, v) in zip(poses, uv):
        o, d = ray(T, K, u, v)
        P = np.eye(3) - np.outer(d, d)
        A += P
        b += P @ o
    return np.linalg.solve(A, b)


TRACKERS = {
    "before": (lambda hsv, img: tracking.find_blob_hsv(hsv, tracking.TIP_HSV, tracking.MIN_AREA, img),
               lambda hsv: tracking.find_ring_hsv(hsv, tracking.TARGET_HSV, tracking.MIN_AREA, beads=False)),
    "after": (lambda hsv, img: tracking.find_sphere_hsv(hsv, tracking.TIP_HSV, tracking.MIN_AREA, img),
              lambda hsv: tracking.find_ring_hsv(hsv, tracking.TARGET_HSV, tracking.MIN_AREA)),
}


def demo_cases(model, perturb_mm=(0.0, 2.0, 5.0, 10.0)):
    """(label, j3, start tip, tip, target): each default demo run with the tip on its target
    and short of it along the start-target line by perturb_mm (the end of a run)."""
    out = []
    for d in DEFAULT_RUNS:
        j3 = math.radians(d["j3_deg"])
        start, target = spherical_point(model, *d["start"]), spherical_point(model, *d["target"])
        u = (start - target) / np.linalg.norm(start - target)
        for mm in perturb_mm:
            out.append((f"demo j3={d['j3_deg']:g}", j3, start, target + 1e-3 * mm * u, target))
    return out


def random_cases(model, K, n: int, seed: int, j3_deg=(0.0, 30.0, 60.0)):
    """n random start/target pairs per j3 over Table 2's region (the sweep's draws), tip on
    the target (converged) and tip at the start with the target in view."""
    rng = np.random.default_rng(seed)
    out = []
    for j3d in j3_deg:
        j3 = math.radians(j3d)
        pairs, _ = sample_pairs(model, j3, n, rng, PAPER_SPHERICAL_REGION, intrinsics=K)
        for pr in pairs:
            out.append((f"random j3={j3d:g} converged", j3, pr.start_xyz, pr.target_xyz, pr.target_xyz))
            out.append((f"random j3={j3d:g} start", j3, pr.start_xyz, pr.start_xyz, pr.target_xyz))
    return out


def measure(scene: StereoScene, cases) -> list[dict]:
    m, K = scene.model, scene.intrinsics
    rows = []
    for label, j3, start, tip, target in cases:
        try:
            j = m.inverse_kinematics(tip, j3)
            angles = m.fixation_angles((start + target) / 2.0)
        except WorkspaceError:
            continue
        q = {**m.leg_angles(j, j3), **m.camera_angles(*angles)}
        tip = m.tip_position(j, j3)
        scene.set_joint_positions(q)
        scene.set_target(target)
        images = scene.render(q)
        poses = [m.camera_pose(s, q) for s in ("left", "right")]
        true_tip = [project(T, K, tip) for T in poses]
        true_target = [project(T, K, target) for T in poses]
        if not all(t[2] for t in true_tip + true_target):
            continue
        row = {"label": label, "converged": bool(np.linalg.norm(tip - target) < 1e-9),
               "j3": float(j3), "start_xyz": [float(v) for v in start],
               "tip_xyz": [float(v) for v in tip], "target_xyz": [float(v) for v in target],
               "distance_m": float(np.linalg.norm(np.linalg.solve(poses[0], np.append(target, 1))[:3]))}
        hsvs = [tracking.to_hsv(im) for im in images]
        for name, (tip_fn, ring_fn) in TRACKERS.items():
            tips = [tip_fn(h, im) for h, im in zip(hsvs, images)]
            rings = [ring_fn(h) for h in hsvs]
            if not all(b.found for b in tips + rings):
                row[name] = None
                continue
            e_tip = [(b.u - t[0], b.v - t[1]) for b, t in zip(tips, true_tip)]
            e_ring = [(b.u - t[0], b.v - t[1]) for b, t in zip(rings, true_target)]
            X_tip = triangulate(poses, K, [(b.u, b.v) for b in tips]) - tip
            X_ring = triangulate(poses, K, [(b.u, b.v) for b in rings]) - target
            row[name] = {"tip_px": float(max(math.hypot(*e) for e in e_tip)),
                         "ring_px": float(max(math.hypot(*e) for e in e_ring)),
                         "tip_mm": 1e3 * float(np.linalg.norm(X_tip)),
                         "ring_mm": 1e3 * float(np.linalg.norm(X_ring)),
                         "final_mm": 1e3 * float(np.linalg.norm(X_tip - X_ring))}
        rows.append(row)
    return rows


def stats(values) -> dict:
    v = np.asarray(values, float)
    if v.size == 0:
        return {"n": 0}
    return {"n": int(v.size), "median": float(np.median(v)), "p95": float(np.percentile(v, 95)),
            "max": float(v.max())}


def summarise(rows: list[dict]) -> dict:
    out = {}
    for name in TRACKERS:
        got = [r[name] for r in rows if r.get(name)]
        conv = [r[name] for r in rows if r.get(name) and r["converged"]]
        demo = [r[name] for r in rows if r.get(name) and r["label"].startswith("demo")]
        out[name] = {"tip_px": stats([g["tip_px"] for g in got]),
                     "tip_mm": stats([g["tip_mm"] for g in got]),
                     "ring_px": stats([g["ring_px"] for g in got]),
                     "ring_mm": stats([g["ring_mm"] for g in got]),
                     "final_mm_converged": stats([g["final_mm"] for g in conv]),
                     "final_mm_demo": stats([g["final_mm"] for g in demo]),
                     "lost": sum(1 for r in rows if r.get(name) is None)}
    return out


def frame_cost(scene: StereoScene, number: int = 50) -> dict:
    """CPU seconds of one image's tracking (HSV, tip, ring), before and after, at the scene's
    image size, on the first demo run's converged right image (the shank touches the marker):
    the fastest of 7 timeit repeats of process time (the least disturbed by other load)."""
    m = scene.model
    d = DEFAULT_RUNS[0]
    target = spherical_point(m, *d["target"])
    j3 = math.radians(d["j3_deg"])
    q = {**m.leg_angles(m.inverse_kinematics(target, j3), j3),
         **m.camera_angles(*m.fixation_angles((spherical_point(m, *d["start"]) + target) / 2))}
    scene.set_target(target)
    image = scene.render(q)[1]
    out = {}
    for name, (tip_fn, ring_fn) in TRACKERS.items():
        def frame():
            hsv = tracking.to_hsv(image)
            tip_fn(hsv, image)
            ring_fn(hsv)
        timer = timeit.Timer(frame, timer=time.process_time)
        out[name] = float(min(timer.repeat(7, number)) / number)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lvs_ros.bench.tip_bias", description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", default="hoap1")
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--vertical-fov", type=float, default=1.0, help="[rad]")
    ap.add_argument("--random", type=int, default=20, help="random pairs per j3 (0, 30, 60 deg)")
    ap.add_argument("--seed", type=int, default=8)
    ap.add_argument("--json", help="write the rows and the summary here")
    ap.add_argument("--no-timing", dest="timing", action="store_false")
    args = ap.parse_args(argv)
    K = Intrinsics.from_vertical_fov(args.width, args.height, args.vertical_fov)
    with StereoScene(urdf_path(args.robot), K) as scene:
        m = scene.model
        cases = demo_cases(m) + random_cases(m, K, args.random, args.seed)
        rows = measure(scene, cases)
        summary = summarise(rows)
        distance = float(np.median([r["distance_m"] for r in rows]))
        baseline = float(np.linalg.norm(m.camera_pose("left", {})[:3, 3] - m.camera_pose("right", {})[:3, 3]))
        summary["working_distance_m"] = distance
        summary["mm_per_px_lateral"] = 1e3 * distance / K.fx
        summary["mm_per_px_disparity_depth"] = 1e3 * distance ** 2 / (baseline * K.fx)
        summary["image"] = [args.width, args.height]
        summary["cases"] = len(rows)
        if args.timing:
            summary["frame_cost_s"] = frame_cost(scene)
    print(f"{len(rows)} poses at {args.width}x{args.height}; working distance {distance:.3f} m: "
          f"{summary['mm_per_px_lateral']:.2f} mm/px across, "
          f"{summary['mm_per_px_disparity_depth']:.2f} mm per px of disparity in depth")
    for name in TRACKERS:
        s = summary[name]
        print(f"{name}:")
        for key in ("tip_px", "tip_mm", "ring_px", "ring_mm", "final_mm_converged", "final_mm_demo"):
            v = s[key]
            print(f"  {key:20s} n={v['n']:3d} median {v.get('median', math.nan):6.3f}  "
                  f"p95 {v.get('p95', math.nan):6.3f}  max {v.get('max', math.nan):6.3f}")
        print(f"  lost {s['lost']}")
    if args.timing:
        c = summary["frame_cost_s"]
        print("per-image tracking (HSV + tip + ring): " +
              ", ".join(f"{k} {1e3 * v:.3f} ms" for k, v in c.items()))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"summary": summary, "rows": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
