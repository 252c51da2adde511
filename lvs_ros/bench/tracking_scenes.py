"""`lvs bench tracking`: the tracker on rendered poses against the true image points.

N poses: the start and the converged pose of the sweep's random pairs (core.simulate.sample_pairs
over Table 2's region) at j3 = 0, 30, 60 deg, the cameras fixating the pair's midpoint as in
the demo. Each pair is tracked as blob_tracker tracks a run: a fresh tracker, a full search
on the start frame, then the window through `--steps` frames along the joint-space path to the
converged frame. Both the start and the converged frame are scored against the true image
points (the tip marker's sphere_image_centre, the target's core.camera.project):

  correct  both features found within 2 px in both images
  lost     a feature reported lost (and nothing found more than 5 px off)
  wrong    a feature found more than 5 px off in either image (the servo would follow it)
  worst_px the largest error of a found feature
  target_mm the 3-D error [mm] of the target triangulated from its two found points with the
           true cameras (what the servo converges to), per row and its largest, beside the
           number of scored frames where it was found by its outlines (coarse, --ring-outline)

--background, --distractors, --camera-effects: the scene's options (sim.dressing, a photo wall
with true parallax, decoys; sim.camera_effects, applied per eye at the frame's time; docs/scenes.md).
--tracker window is today's per-image WindowTracker, robust the StereoTracker
(core.stereo_tracking). --images DIR writes each scored frame,
annotated as blob_tracker's ~/debug_image draws it.

--as-graph: the cameras and the tracker as `lvs launch sim` with these scene options runs them
(graph_settings: stereo_camera's size and field of view, every blob_tracker parameter, from
their files under config/sim_graph.yaml's layers, real_scene for a dressed scene); the tracker
options below are then not read. The cameras do not move within a pair, so target_max_jump
and target_hold act as in a run.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import pathlib
import time

import cv2
import numpy as np

from ..core import debug_view, frame_inputs, reach, stereo_tracking, tip_prior, tracking
from ..core.baselines import pixel_ray, ray_midpoint
from ..core.camera import Intrinsics, project
from ..core.fit import PAPER_SPHERICAL_REGION
from ..core.simulate import sample_pairs
from ..core.urdf_model import urdf_path
from ..core.kinematics import TIP_LINK
from ..sim.camera_effects import CameraEffects
from ..sim.dressing import SceneDressing
from ..sim.scene import StereoScene, sphere_image_centre
from ..process import SCENE_PARAMETERS
from ..ros.schemas import stereo_tracker_config as stereo_tracking_config

J3_DEG = (0.0, 30.0, 60.0)
CORRECT_PX, WRONG_PX = 2.0, 5.0
# The simulation's marker and target colours are pure hues (yellow (1, 0.9, 0): h 27, s 255;
# red (1, 0, 0): h 0, s 255) at every shade TinyRenderer gives them: ranges about them that
# leave out most of a photo's orange, brown and skin (blob_tracker's *_hsv_low/high).
TIGHT_TIP_HSV = (tracking.HsvRange((21, 190, 100), (33, 255, 255)),)
TIGHT_TARGET_HSV = (tracking.HsvRange((176, 200, 80), (4, 255, 255)),)


def pairs_for(model, K: Intrinsics, poses: int, seed: int):
    """(j3, pair) for at least poses / 2 pairs, spread over J3_DEG."""
    per_j3 = max(1, math.ceil(poses / (2 * len(J3_DEG))))
    out = []
    for j3d in J3_DEG:
        rng = np.random.default_rng([seed, int(j3d)])
        pairs, _ = sample_pairs(model, math.radians(j3d), per_j3, rng, PAPER_SPHERICAL_REGION, intrinsics=K)
        out += [(math.radians(j3d), p) for p in pairs]
    return out


def graph_settings(scene: dict) -> tuple:
    """(blob_tracker's parameter values (ros.schemas.BLOB_TRACKER), stereo_camera's (width,
    height, vertical_fov)) as the simulated graph runs them with stereo_camera's scene
    parameters `scene` (cli.scene_args.stereo_parameters): each node's file in config/, its
    entry's parameters and the layers of config/sim_graph.yaml (process.graph_layers:
    real_scene when dressed)."""
    import yaml
    from ..core.urdf_model import share_dir
    from ..launcher import load_graph
    from ..process import graph_layers, merge_params
    from ..ros.schemas import BLOB_TRACKER, STEREO_CAMERA
    nodes, layers = graph_layers(load_graph("sim"), {"stereo_camera": scene})
    entries = {n["executable"]: n for n in nodes}

    def params(schema):
        """The node's file, its graph entry's `parameters`, then the layers (launcher.Graph's order)."""
        entry = entries[schema.node]
        doc = yaml.safe_load((share_dir() / "config" / entry["params"]).read_text())
        given = merge_params(doc[schema.node]["ros__parameters"], entry.get("parameters"), layers.get(schema.node))
        return schema.validate({k: v for k, v in given.items() if k in schema})
    cam = params(STEREO_CAMERA)
    return params(BLOB_TRACKER), (int(cam.width), int(cam.height), float(cam.vertical_fov))


def make_tracker(kind: str, finders: dict, config: stereo_tracking.StereoTrackerConfig, min_area: float):
    if kind == "robust":
        return stereo_tracking.StereoTracker(finders, config)
    windows = [tracking.WindowTracker(finders, min_area) for _ in range(2)]

    def track(left, right):
        blobs = [w.track(im) for w, im in zip(windows, (left, right))]
        return {n: stereo_tracking.StereoFeature(blobs[0][n], blobs[1][n],
                                                 (float(blobs[0][n].found), float(blobs[1][n].found)), "")
                for n in finders}
    return track


def score(result: dict, truth: dict) -> tuple[str, float]:
    """('correct' | 'lost' | 'wrong' | 'off', worst error of a found feature [px])."""
    worst, lost = 0.0, False
    for name, feature in result.items():
        for blob, (u, v) in zip((feature.left, feature.right), truth[name]):
            if not blob.found:
                lost = True
                continue
            worst = max(worst, math.hypot(blob.u - u, blob.v - v))
    if worst > WRONG_PX:
        return "wrong", worst
    if lost:
        return "lost", worst
    return ("correct" if worst <= CORRECT_PX else "off"), worst


def triangulation_error(poses, K: Intrinsics, feature, xyz) -> float:
    """[mm] from xyz of the midpoint of the viewing rays through a found feature's left and
    right points, cameras at their true poses (base_link -> optical)."""
    rays = (pixel_ray(T, K, b.u - K.cx, b.v - K.cy) for T, b in zip(poses, (feature.left, feature.right)))
    return 1e3 * float(np.linalg.norm(ray_midpoint(*rays) - xyz))


def tracker_settings(args) -> dict:
    """The cameras and the tracker of a bench run: from its options, or (--as-graph) as the
    simulated graph runs them in its scene (graph_settings)."""
    if args.as_graph:
        v, (width, height, fov) = graph_settings(
            dict(zip(SCENE_PARAMETERS, (args.background, args.distractors, args.camera_effects))))
        return {"K": Intrinsics.from_vertical_fov(width, height, fov), "kind": "robust" if v.robust else "window",
                "finders": tracking.feature_finders(lambda name: getattr(v, name)),
                "config": stereo_tracking_config(v), "min_area": float(v.min_area),
                "prior_px": float(v.tip_prior_radius) if v.robust else 0.0,
                "reach_margin": float(v.target_reach_margin) if v.robust else 0.0,
                "epipolar_rows": bool(v.robust and v.epipolar_rows)}
    tip_hsv, target_hsv = (TIGHT_TIP_HSV, TIGHT_TARGET_HSV) if args.hsv == "tight" else \
        (tracking.TIP_HSV, tracking.TARGET_HSV)
    return {"K": Intrinsics.from_vertical_fov(args.width, args.height, args.vertical_fov), "kind": args.tracker,
            "finders": {"tip": (tip_hsv, "sphere"), "target": (target_hsv, "ring")},
            "config": stereo_tracking.StereoTrackerConfig(ring_outline=args.ring_outline,
                                                          bead_contrast=args.bead_contrast,
                                                          coarse_tip=args.coarse_tip),
            "min_area": tracking.MIN_AREA, "prior_px": args.tip_prior * args.width / 320.0,
            "reach_margin": args.target_reach_margin, "epipolar_rows": False}


def run(args) -> dict:
    setting = tracker_settings(args)
    K, finders = setting["K"], setting["finders"]
    dressing = SceneDressing(background="" if args.background in ("", "white") else args.background,
                             distractors=args.distractors)
    effects = CameraEffects(args.camera_effects, seed=args.seed)
    period = 1.0 / 30.0   # the frames' sim times (decoy motion, gain drift, noise seeds)
    counts = {"correct": 0, "lost": 0, "wrong": 0, "off": 0}
    rows, worst, reasons = [], 0.0, {}
    target_mm, outline_frames = [], 0
    images_dir = pathlib.Path(args.images) if args.images else None
    if images_dir:
        images_dir.mkdir(parents=True, exist_ok=True)
    cost = []
    frame = 0
    with StereoScene(urdf_path(args.robot), K, dressing=dressing) as scene:
        m = scene.model
        inputs = frame_inputs.FrameInputs(
            prior_radius=setting["prior_px"], marker_radius=tip_prior.marker_radius(m),
            leg_reach=reach.LegReach(m) if setting["reach_margin"] > 0 else None,
            reach_margin=setting["reach_margin"], target_kind=finders["target"][1], epipolar=setting["epipolar_rows"])
        for index, (j3, pair) in enumerate(pairs_for(m, K, args.poses, args.seed)):
            q_cam = m.camera_angles(*m.fixation_angles(0.5 * (pair.start_xyz + pair.target_xyz)))
            scene.set_target(pair.target_xyz)
            goal = m.inverse_kinematics(pair.target_xyz, j3)
            track = make_tracker(setting["kind"], finders, setting["config"], setting["min_area"])
            view = tuple(float(q_cam[name]) for name in sorted(q_cam))    # still within the pair
            steps = max(1, args.steps)
            for k in range(steps + 1):
                j = pair.start_joints + (goal - pair.start_joints) * k / steps
                q = {**m.leg_angles(j, j3), **q_cam}
                t = frame * period
                frame += 1
                left, right = (effects.apply(im, side, t) for im, side in zip(scene.render(q, t=t), ("left", "right")))
                t0 = time.process_time()
                eyes = tip_prior.EyesAt(m, q)     # the cameras and the tip, once for the frame
                # blob_tracker's tip prior, reach check and epipolar rows of the frame
                given = inputs.of(frame_inputs.one_state(eyes), (K, K))
                result = track.track(left, right, priors=given.priors, view=view, reach=given.reach,
                                     rows=given.rows) if hasattr(track, "track") else track(left, right)
                cost.append(time.process_time() - t0)
                if k not in (0, steps) or len(rows) >= args.poses:
                    continue
                poses = eyes.poses
                tip = scene.link_pose(TIP_LINK)[:3, 3]
                truth = {"tip": [sphere_image_centre(T, K, tip, scene.marker_radius) for T in poses],
                         "target": [project(T, K, pair.target_xyz)[:2] for T in poses]}
                verdict, err = score(result, truth)
                mm = triangulation_error(poses, K, result["target"], pair.target_xyz) \
                    if result["target"].found else None
                if mm is not None:
                    target_mm.append(mm)
                    outline_frames += result["target"].detail.startswith(stereo_tracking.OUTLINE_DETAIL)
                counts[verdict] += 1
                worst = max(worst, err)
                for name, f in result.items():
                    if f.detail:
                        reasons[f.detail] = reasons.get(f.detail, 0) + 1
                label = f"{index:03d}_{'start' if k == 0 else 'converged'}"
                rows.append({"pose": label, "j3_deg": round(math.degrees(j3), 3), "verdict": verdict,
                             "worst_px": err, "target_mm": mm, **{f"{n}_detail": f.detail for n, f in result.items()}})
                if images_dir:
                    picture = debug_view.draw(left, right, result, truth=truth)
                    cv2.imwrite(str(images_dir / f"{label}_{verdict}.png"), picture[..., ::-1])
    return {"poses": len(rows), "correct": counts["correct"], "lost": counts["lost"],
            "wrong": counts["wrong"], "off_2_to_5_px": counts["off"], "worst_px": worst,
            "target_mm_max": max(target_mm, default=None),
            "target_over_3_mm": sum(m > 3.0 for m in target_mm), "target_found_by_outline": outline_frames,
            "reasons": reasons,
            "tracker_ms_per_pair": {"median": 1e3 * float(np.median(cost)), "p99": 1e3 * float(np.percentile(cost, 99))},
            "run": {"background": args.background, "distractors": args.distractors,
                    "camera_effects": args.camera_effects, "as_graph": args.as_graph, "tracker": setting["kind"],
                    "width": K.width, "height": K.height, "hsv": None if args.as_graph else args.hsv,
                    "config": dataclasses.asdict(setting["config"]), "tip_prior_px": setting["prior_px"],
                    "target_reach_margin_m": setting["reach_margin"], "epipolar_rows": setting["epipolar_rows"],
                    "steps": args.steps, "seed": args.seed},
            "rows": rows}


def add_scene_arguments(ap: argparse.ArgumentParser) -> None:
    """--background, --distractors and --camera-effects of the rendered frames."""
    ap.add_argument("--background", default="white", help="white, an image file or skimage:NAME")
    ap.add_argument("--distractors", default="none", help="none, default or a YAML file (docs/scenes.md)")
    ap.add_argument("--camera-effects", default="none", help="none, realistic or a YAML file (docs/scenes.md)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="lvs bench tracking", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scene_arguments(ap)
    ap.add_argument("--poses", type=int, default=36, help="poses scored (start and converged of poses / 2 pairs)")
    ap.add_argument("--steps", type=int, default=8, help="frames tracked from each start to its converged pose")
    ap.add_argument("--as-graph", action="store_true",
                    help="the cameras and the tracker as the simulated graph runs them in this scene "
                         "(config/sim_graph.yaml's layers over the nodes' files); the options below are not read")
    ap.add_argument("--tracker", choices=("robust", "window"), default="robust")
    ap.add_argument("--hsv", choices=("tight", "default"), default="tight",
                    help="colour ranges: tight about the simulation's pure colours, or blob_tracker's defaults")
    ap.add_argument("--tip-prior", type=float, default=0.0, metavar="PX",
                    help="robust: the tip searched within PX (at 320 px width) of its projection from the "
                         "joint angles and the URDF (0: no prior)")
    ap.add_argument("--target-reach-margin", type=float, default=0.0, metavar="M",
                    help="robust: a target pair triangulating more than M [m] from the leg's reach is no "
                         "candidate (blob_tracker's target_reach_margin; 0: off)")
    ap.add_argument("--ring-outline", action="store_true",
                    help="robust: a ring whose beads merged may be found by its outlines (coarse, "
                         "core.stereo_tracking ring_outline)")
    ap.add_argument("--bead-contrast", type=float, default=0.0, metavar="F",
                    help="robust: a ring group that gives no ring is searched again on its pixels of at "
                         "least F of the largest chroma about them (blob_tracker's bead_contrast; 0: off)")
    ap.add_argument("--coarse-tip", action="store_true",
                    help="robust, --tip-prior: a marker mostly hidden may be found coarse (blob_tracker's "
                         "coarse_tip; scored as any find)")
    ap.add_argument("--robot", default="hoap1")
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--vertical-fov", type=float, default=1.0, help="[rad]")
    ap.add_argument("--seed", type=int, default=21)
    ap.add_argument("--json", help="write the result here")
    ap.add_argument("--images", help="write the annotated scored frames into this directory")
    args = ap.parse_args(argv)
    doc = run(args)
    summary = {k: doc[k] for k in ("poses", "correct", "lost", "wrong", "off_2_to_5_px", "worst_px",
                                   "target_mm_max", "target_over_3_mm", "target_found_by_outline")}
    print(json.dumps(summary), json.dumps(doc["reasons"]), json.dumps(doc["tracker_ms_per_pair"]))
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(doc, indent=1))
    return 0
