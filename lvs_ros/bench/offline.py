"""In-process costs, no ROS graph: the control law steps (LVS beside IBVS and PBVS), the
offline fits, and tracking and rendering per frame as the image grows.

Timing: timeit with `number` calls per repeat and `repeat` repeats; the per-call time of a
repeat is its total / number, and we report the median over repeats with the fastest and the
slowest repeat beside it (the spread). No ROS import.
"""
from __future__ import annotations

import array
import math
import statistics
import time
import timeit

import numpy as np

from ..core import baselines, fit, tracking
from ..core.baselines import Observation
from ..core.camera import Intrinsics, project
from ..core.kinematics import LegEyeModel
from ..core.lvs_table import load_table
from ..core.simulate import default_intrinsics, sample_pairs
from ..core.urdf_model import load_robot, share_dir

GROWTH_SIZES = ((320, 240), (640, 480), (960, 720), (1280, 960))


def timed(fn, number: int, repeat: int) -> dict:
    """Per-call seconds of fn(): median, min and max over `repeat` repeats of `number` calls."""
    runs = [t / number for t in timeit.Timer(fn).repeat(repeat=repeat, number=number)]
    return {"median_s": statistics.median(runs), "min_s": min(runs), "max_s": max(runs),
            "number": number, "repeat": repeat}


def cpu_per_call(fn, number: int) -> float:
    """CPU time of this process (all its threads) per call of fn() [s]."""
    fn()
    c = time.process_time()
    for _ in range(number):
        fn()
    return (time.process_time() - c) / number


# ---------- control law ----------
def observations(model: LegEyeModel, n: int = 24, seed: int = 5,
                 j3_deg=(0.0, 30.0, 60.0), K: Intrinsics | None = None) -> list[Observation]:
    """Observations at the start of seeded start/target pairs of Table 2's region (as the
    sweep draws them): the cameras fixate the midpoint, the image points are the exact
    projections, measured angles are the true ones."""
    K = K or default_intrinsics()
    rng = np.random.default_rng(seed)
    out = []
    per = max(1, n // len(j3_deg))
    for j3d in j3_deg:
        j3 = math.radians(j3d)
        pairs, _ = sample_pairs(model, j3, per, rng, fit.PAPER_SPHERICAL_REGION, intrinsics=K)
        for pair in pairs:
            angles = model.fixation_angles(0.5 * (pair.start_xyz + pair.target_xyz))
            q = model.camera_angles(*angles)
            poses = {s: model.camera_pose(s, q) for s in ("left", "right")}

            def image(p):
                (uL, vL, _), (uR, vR, _) = (project(poses[s], K, p) for s in ("left", "right"))
                return np.array([uL - K.cx, uR - K.cx, vL - K.cy, vR - K.cy])

            out.append(Observation(I_tip=image(pair.start_xyz), I_target=image(pair.target_xyz),
                                   camera_angles=np.asarray(angles), joints=pair.start_joints,
                                   j3=j3, intrinsics=K))
    return out


def control_cost(robot: str = "hoap1", number: int = 2000, repeat: int = 7, n_obs: int = 24) -> dict:
    """Per-step cost of each method on the same observations (one call = one control step).

    lvs:   baselines.LvsModel (the in-process model's LVS): eq. 2 for tip and target, then
           lvs_controller's LinearVisualServo.step (R(j3) interpolated, eq. 10, saturation;
           its no-progress rule off, as the observations are not one run)
    ibvs:  baselines.ibvs_command: tip forward kinematics and Jacobian, its image and 4x3 image
           Jacobian in both cameras, pinv (SVD), saturation
    pbvs:  baselines.pbvs_command: two triangulations, the tip Jacobian, a damped solve (SVD)
    The camera poses of IBVS and PBVS come from an LRU cache keyed by the camera angles (the
    cameras hold still during a servo run): 'warm' is that case; 'cold' clears the cache before
    every call, as when the head moves every frame (active vision, the paper's point), and
    times the clear with it.
    lvs_servo_step: the node's LinearVisualServo.step (input checks, table lookup with margin,
    the law, saturation, convergence state) from V, V_d: what lvs_controller runs per frame.
    lvs_law: eq. 10 alone, -lambda R (V - V_d)."""
    from ..core.control import LinearVisualServo, ServoInputs, ServoParams, lvs_control_law
    from ..core.binocular import binocular_from_image
    model = LegEyeModel(load_robot(robot))
    table = load_table(share_dir() / "config" / f"{robot}_lvs_table.yaml", urdf_sha256=model.robot.sha256)
    obs = observations(model, n_obs)
    count = len(obs)
    state = {"i": 0}

    def cycle(step):
        def call():
            i = state["i"] = (state["i"] + 1) % count
            return step(obs[i])
        return call

    def cold(step):
        def call(o):
            baselines._camera_poses.cache_clear()
            return step(o)
        return call

    K = obs[0].intrinsics
    Vs = [(binocular_from_image(o.camera_angles, *o.I_tip, f=K.fx, f_y=K.fy),
           binocular_from_image(o.camera_angles, *o.I_target, f=K.fx, f_y=K.fy), o.j3) for o in obs]
    servo = LinearVisualServo(table, ServoParams())
    inputs = [ServoInputs(V=V, V_d=Vd, tip_valid=True, target_valid=True, visual_stamp=0.0, j3=j3,
                          j3_stamp=0.0) for V, Vd, j3 in Vs]
    R0, _ = table.interpolate(0.0)
    steps = {
        "lvs": baselines.LvsModel(table, ServoParams(progress_frames=0)),
        "ibvs": lambda o: baselines.ibvs_command(model, o),
        "pbvs": lambda o: baselines.pbvs_command(model, o),
    }
    # every method must give a finite command on every observation
    for name, step in steps.items():
        for o in obs:
            u = step(o)
            if not np.all(np.isfinite(u)):
                raise RuntimeError(f"{name} gives a non-finite command on a benchmark observation")
    results = {}
    for name, step in steps.items():
        results[name] = timed(cycle(step), number, repeat)
        if name != "lvs":
            results[name + "_cold"] = timed(cycle(cold(step)), max(1, number // 4), repeat)
    results["cache_clear"] = timed(baselines._camera_poses.cache_clear, number, repeat)
    results["lvs_servo_step"] = timed(cycle_inputs(servo, inputs), number, repeat)
    results["lvs_law"] = timed(lambda: lvs_control_law(R0, Vs[0][0], Vs[0][1], 4.0), number, repeat)
    lvs = results["lvs"]["median_s"]
    ratios = {k: v["median_s"] / lvs for k, v in results.items() if k in ("ibvs", "pbvs", "ibvs_cold", "pbvs_cold")}
    # cold minus the cost of clearing the cache itself
    for k in ("ibvs_cold", "pbvs_cold"):
        ratios[k + "_net"] = (results[k]["median_s"] - results["cache_clear"]["median_s"]) / lvs
    return {"robot": robot, "observations": count, "methods": results, "ratio_to_lvs": ratios}


def cycle_inputs(servo, inputs):
    state = {"i": 0}
    count = len(inputs)

    def call():
        i = state["i"] = (state["i"] + 1) % count
        return servo.step(0.0, inputs[i])
    return call


# ---------- fits ----------
def fit_cost(repeat_3dof: int = 3, repeat_4dof: int = 1, quick: bool = False) -> dict:
    """Wall time of the section 2.3 fit (paper preset, 5 deg grid; `lvs fit --robot paper` now fits
    the paper's 10 deg grid) and of the full 4-DOF R(j3) table (hoap1, Table 2's region every 10 mm / 10 deg,
    j3 = 0..70 deg every 10 deg: `lvs fit --robot hoap1` with its defaults). quick: a 10 deg
    3-DOF grid and two j3 values."""
    paper = LegEyeModel(load_robot("paper"))
    hoap1 = LegEyeModel(load_robot("hoap1"))
    step = 10.0 if quick else 5.0
    t3, n3 = [], 0
    for _ in range(repeat_3dof):
        t = time.perf_counter()
        r3 = fit.fit_3dof(paper, step_deg=step)
        t3.append(time.perf_counter() - t)
        n3 = len(r3.joints)
    region = fit.PAPER_SPHERICAL_REGION
    nodes = fit.spherical_nodes(region["r"], np.radians(region["phi_deg"]), np.radians(region["psi_deg"]),
                                0.01, math.radians(10.0))
    j3 = np.radians([0.0, 30.0] if quick else np.arange(0.0, 70.0 + 1e-9, 10.0))
    t4, r4 = [], None
    for _ in range(repeat_4dof):
        t = time.perf_counter()
        r4 = fit.fit_4dof(hoap1, nodes, j3)
        t4.append(time.perf_counter() - t)
    return {
        "fit_3dof": {"robot": "paper", "grid_step_deg": step, "points": n3, "median_s": statistics.median(t3),
                     "min_s": min(t3), "max_s": max(t3), "repeat": repeat_3dof},
        "fit_4dof": {"robot": "hoap1", "nodes": int(r4.nodes_total), "j3_values": len(j3),
                     "fits": len(j3), "nodes_used": [int(n) for n in r4.nodes_used],
                     "median_s": statistics.median(t4), "min_s": min(t4), "max_s": max(t4), "repeat": repeat_4dof},
    }


# ---------- tracking and rendering per frame ----------
def still_scene_pose(model: LegEyeModel):
    """The pipeline benchmark's still pose (the start of lvs demo's first run) as scene joint
    angles, and the target point."""
    from ..experiments.scenarios import default_runs
    run = default_runs(model)[0]
    angles = model.fixation_angles(run.fixation_point(model))
    return {**model.leg_angles(run.start, run.j3), **model.camera_angles(*angles)}, np.array(run.target_xyz)


def tracker_parameters() -> dict:
    """blob_tracker's parameters as config/blob_tracker.yaml sets them."""
    import yaml
    return yaml.safe_load((share_dir() / "config" / "blob_tracker.yaml").read_text())["blob_tracker"]["ros__parameters"]


def tracker_finders(p: dict | None = None) -> tuple[dict, float]:
    """blob_tracker's finders and min_area from its parameters p (tracker_parameters() if None):
    WindowTracker's `finders`, name -> (HSV ranges, tip_model / target_model)."""
    p = tracker_parameters() if p is None else p
    return tracking.feature_finders(p.__getitem__), float(p["min_area"])


def track_image(image: np.ndarray, tracker: tracking.WindowTracker):
    """What blob_tracker does with one image, with its configured finders (tracker_finders):
    in the windows of a tracker that has found the features before (the node's default,
    `window: true`); a new tracker searches the whole image (the first frame, a feature lost):
    one HSV conversion of it, then each finder."""
    return tuple(tracker.track(image, "rgb8").values())


def growth(sizes=GROWTH_SIZES, robot: str = "hoap1", repeat: int = 5, render_repeat: int = 3,
           with_messages: bool = True) -> list[dict]:
    """Per stereo frame, at each image size: the TinyRenderer pair (stereo_camera's work), the
    tracking of both images as blob_tracker does it (its finders, OpenCV threads and window
    tracker from config/blob_tracker.yaml; and the whole-image search it falls back to), and
    the message work of one image: the CDR bytes written and read in place as stereo_camera and
    blob_tracker do (ros.cdr), beside rclpy's way (the message built, serialized and
    deserialized), without the transport."""
    import cv2
    from ..sim.scene import StereoScene
    from ..core.urdf_model import urdf_path
    model = LegEyeModel(load_robot(robot))
    q, target = still_scene_pose(model)
    params = tracker_parameters()
    finders, min_area = tracker_finders(params)
    threads = int(params["opencv_threads"]) or cv2.getNumThreads()
    pool = cv2.getNumThreads()
    rows = []
    for w, h in sizes:
        K = Intrinsics.from_vertical_fov(w, h, 1.0)
        with StereoScene(urdf_path(robot), K) as scene:
            scene.set_target(target)
            left, right = scene.render(q)
            render = timed(lambda: scene.render(q), 1, render_repeat)
        windows = [tracking.WindowTracker(finders, min_area) for _ in range(2)]
        blobs = track_image(left, windows[0]) + track_image(right, windows[1])   # locks the windows
        n = max(1, int(round(40 * (320 * 240) / (w * h))))

        def pair():
            return (track_image(left, windows[0]), track_image(right, windows[1]))

        def full_pair():
            return tuple(track_image(im, tracking.WindowTracker(finders, min_area)) for im in (left, right))
        searches = sum(t.full_searches for t in windows)
        cv2.setNumThreads(threads)
        try:
            row = {"width": w, "height": h, "pixels": w * h, "opencv_threads": threads,
                   "render_pair": render,
                   "track_pair": timed(pair, n, repeat),
                   "track_pair_full": timed(full_pair, n, repeat),
                   "hsv_one": timed(lambda: tracking.to_hsv(left), n, repeat),
                   "found": [bool(b.found) for b in blobs],
                   "track_pair_cpu_s": cpu_per_call(pair, n * repeat)}
        finally:
            cv2.setNumThreads(pool)
        row["full_searches_in_window_runs"] = sum(t.full_searches for t in windows) - searches
        if with_messages:
            from rclpy.serialization import deserialize_message, serialize_message
            from sensor_msgs.msg import Image
            from ..ros import cdr

            def build():
                m = Image(height=h, width=w, encoding="rgb8", is_bigendian=0, step=3 * w)
                m.data = array.array("B", np.ascontiguousarray(left, dtype=np.uint8).tobytes())
                return m
            msg = build()
            raw = serialize_message(msg)
            row["encode_one"] = timed(lambda: cdr.encode(1, 2, "left_camera_optical", left), n, repeat)
            row["decode_one"] = timed(lambda: np.frombuffer(cdr.decode(raw).data, np.uint8), n, repeat)
            row["build_one"] = timed(build, n, repeat)
            row["serialize_one"] = timed(lambda: serialize_message(msg), n, repeat)
            row["deserialize_one"] = timed(lambda: deserialize_message(raw, Image), n, repeat)
            row["image_bytes"] = len(raw)
        rows.append(row)
    return rows
