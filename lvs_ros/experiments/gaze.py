"""Active gaze in the graph: runs that start with the tip or the target
outside one image, with and without the active_gaze node driving the cameras.

    python -m lvs_ros.experiments.gaze --pairs 50 --out out/gaze      # about 11 min
    python -m lvs_ros.experiments.gaze --eyes --out out/gaze_eyes     # about 1 min

--eyes: V of a still tip while the eyes follow a moving target (still_tip_moving_target), for
two circle radii and both forms of eq. 2 (binocular_space exact_arctan false and true).

The pairs are the sweep's (core.simulate.sample_pairs: Table 2's region, both in both images
when the cameras fixate their midpoint, the tip marker at least 90 % in sight at the target).
Each pair then gets a start fixation point away from that midpoint (out_of_view_fixation): at
the start one of the two points is outside one image or both, the other in both. Three
conditions per pair, in one graph:
  gaze           the cameras start there and active_gaze drives them;
  no_gaze        the cameras start there and hold still (active_gaze's `active` false): today's
                 graph, which cannot start;
  no_gaze_mid    the cameras fixate the midpoint and hold still: the set-up of every other
                 graph run, for the effect of gaze on the final 3-D error.
and the in-process model of the first (core.simulate with gaze), "model_gaze".
"""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import pathlib
import time

import numpy as np

from ..core import fit, simulate
from ..core.camera import Intrinsics
from ..core.kinematics import LegEyeModel
from ..core.urdf_model import load_robot
from .scenarios import RunSpec

FEATURES = ("tip", "target")
SIDES = ("left", "right")


def views(model: LegEyeModel, K: Intrinsics, fixations, points: dict, inside_px: float,
          outside_px: float) -> list[dict | None]:
    """For each candidate fixation point (n, 3): {feature: (in left, in right)} when the
    cameras fixate it: in = the feature's image point at least inside_px inside the image, out
    = at least outside_px outside it (a blob whose centre is just outside is still partly in
    the image, and the trackers find it); None when a point is in neither band (too close to
    call), behind a camera, or the fixation is not reachable within the camera joints' limits
    (less 0.05 rad)."""
    F = np.atleast_2d(np.asarray(fixations, float))
    angles, ok = model.fixation_angles_batch(F)
    lower, upper = model.camera_angle_limits()
    with np.errstate(invalid="ignore"):
        ok &= np.all((angles >= lower + 0.05) & (angles <= upper - 0.05), axis=1)
    angles = np.where(ok[:, None], angles, 0.0)
    inside = {}
    for side in SIDES:
        T = model.camera_poses_batch(side, angles)
        Tinv = np.linalg.inv(T)
        for feature, p in points.items():
            pc = Tinv @ np.append(np.asarray(p, float), 1.0)
            with np.errstate(divide="ignore", invalid="ignore"):
                u = K.fx * pc[:, 0] / pc[:, 2] + K.cx
                v = K.fy * pc[:, 1] / pc[:, 2] + K.cy
            d = np.minimum.reduce([u, K.width - 1 - u, v, K.height - 1 - v])
            d = np.where(pc[:, 2] > 0, d, np.nan)
            inside[feature, side] = d
    out = []
    for i in range(len(F)):
        d = {key: float(v[i]) for key, v in inside.items()}
        if not ok[i] or any(not math.isfinite(x) or -outside_px < x < inside_px for x in d.values()):
            out.append(None)
            continue
        out.append({feature: tuple(d[feature, side] > 0 for side in SIDES) for feature in points})
    return out


def out_of_view_fixation(model: LegEyeModel, K: Intrinsics, start_tip, target, rng: np.random.Generator,
                         inside_px: float = 12.0, outside_px: float = 40.0,
                         tries: int = 400) -> tuple[np.ndarray, dict] | None:
    """A start fixation point with which one of the start tip and the target is outside one
    image or both (its centre outside_px beyond the border: a blob whose centre is just outside
    is still partly in the image, and the trackers find it) and the other is in both (inside_px
    within). Candidates, in random order: `tries` random offsets of 2-15 cm from their midpoint,
    and `tries` points beyond each of the two on the line through both (0-25 cm, 2 cm of
    scatter), which turn the eyes away from the other. None if no candidate does."""
    points = {"tip": np.asarray(start_tip, float), "target": np.asarray(target, float)}
    mid = 0.5 * (points["tip"] + points["target"])
    d = rng.normal(size=(tries, 3))
    cands = [mid + d / np.linalg.norm(d, axis=1)[:, None] * rng.uniform(0.02, 0.15, size=(tries, 1))]
    for a, b in (("tip", "target"), ("target", "tip")):
        u = (points[a] - points[b]) / np.linalg.norm(points[a] - points[b])
        cands.append(points[a] + rng.uniform(0.0, 0.25, size=(tries, 1)) * u + rng.normal(scale=0.02, size=(tries, 3)))
    P = np.concatenate(cands)[rng.permutation(3 * tries)]
    for p, seen in zip(P, views(model, K, P, points, inside_px, outside_px)):
        if seen is not None and any(all(s) for s in seen.values()) and not all(all(s) for s in seen.values()):
            return p, seen
    return None


# start_looking_away: how far beyond the image border [px] the centre of the point out of view
# starts, the largest first: a tip and target close together (Fig. 13's run, 10 cm apart) have
# no start fixation that puts one of them 40 px out while the other stays in both images.
GAZE_OUTSIDE_PX = (40.0, 30.0)


def start_looking_away(model: LegEyeModel, spec: RunSpec) -> RunSpec:
    """spec with the cameras starting away from the midpoint (`lvs demo --gaze`), so that the
    tip or the target is outside the images (out_of_view_fixation, seed 0); spec unchanged (the
    midpoint) where no such start is found."""
    for outside_px in GAZE_OUTSIDE_PX:
        found = out_of_view_fixation(model, simulate.default_intrinsics(), spec.start_tip(model), np.asarray(spec.target_xyz),
                                     np.random.default_rng(0), outside_px=outside_px, tries=1000)
        if found is not None:
            return dataclasses.replace(spec, fixate_xyz=tuple(map(float, found[0])))
    return spec


def gaze_pairs(model: LegEyeModel, n: int, seed: int, j3_deg: float, K: Intrinsics) -> list[tuple[RunSpec, dict]]:
    """n runs (RunSpec with fixate_xyz) and what each camera sees of each point at the start."""
    rng = np.random.default_rng([seed, int(round(j3_deg * 1000))])
    j3 = math.radians(j3_deg)
    out = []
    while len(out) < n:
        pairs, _ = simulate.sample_pairs(model, j3, n - len(out), rng, fit.PAPER_SPHERICAL_REGION, 0.02, K,
                                         min_visible=0.9)
        for p in pairs:
            found = out_of_view_fixation(model, K, p.start_xyz, p.target_xyz, rng)
            if found is None:
                continue
            fixate, seen = found
            spec = RunSpec(j3, tuple(map(float, p.start_joints)), tuple(map(float, p.target_xyz)),
                           f"j3={j3_deg:g} gaze pair {len(out)}", fixate_xyz=tuple(map(float, fixate)))
            out.append((spec, seen))
    return out[:n]


def model_run(model: LegEyeModel, spec: RunSpec, table, seconds: float = 10.0, gaze_on: bool = True):
    """The in-process model (core.simulate) of one run: the cameras start fixating the run's
    start fixation point and, with gaze_on, move by core.gaze's law (the defaults, as
    config/active_gaze.yaml)."""
    from ..core import baselines
    from ..core.gaze import GazeParams
    angles = model.fixation_angles(spec.fixation_point(model))
    return simulate.simulate(model, baselines.controller("lvs", model, table), spec.start, spec.j3,
                             spec.target_xyz, config=simulate.SimConfig(time_limit=seconds),
                             camera_angles=angles, gaze=GazeParams() if gaze_on else None)


def still_tip_moving_target(session, model: LegEyeModel, spec: RunSpec, amplitude: float = 0.06,
                            period: float = 3.0, frames: int = 180, timeout: float = 120.0) -> dict:
    """The leg held still (the servo paused) at spec's start, the target moving on a circle of
    radius `amplitude` [m] (one turn per `period`
    simulated seconds) that starts there and leads away from the tip (so that the ring never
    passes in front of the tip marker), the eyes following the midpoint of tip and target:
    per frame, whether each point was found in each image, the tip's V as binocular_space
    published it, and the camera angles it used. The target is set from each frame's stamp
    (lvs/target_position), so it moves between frames as the graph renders them."""
    from geometry_msgs.msg import PointStamped
    from lvs_interfaces.msg import BinocularState
    from ..ros import common
    reset_after = session.reset_to(spec, model)
    pub = session.node.create_publisher(PointStamped, common.TARGET_POSITION, common.STREAM_QOS)
    target0 = np.asarray(spec.target_xyz, float)
    away = target0 - spec.start_tip(model)
    away /= np.linalg.norm(away)
    side = np.cross(away, [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side)
    rows = {"t": [], "tip_found": [], "target_found": [], "tip_V": [], "camera_angles": [],
            "true_camera_angles": [], "target_xyz": []}
    found_at, origin, truth, stamps = {}, {}, {}, []

    def joints(msg):
        stamp = common.stamp_to_ns(msg.header.stamp)
        if stamp <= reset_after:
            return          # a frame of the old pose
        origin.setdefault("t0", stamp)
        phase = 2 * math.pi * (stamp - origin["t0"]) * 1e-9 / period
        p = target0 + amplitude * (math.sin(phase) * side + (1.0 - math.cos(phase)) * away)
        out = PointStamped()
        out.header.stamp, out.header.frame_id = msg.header.stamp, "base_link"
        out.point.x, out.point.y, out.point.z = map(float, p)
        pub.publish(out)
        q = dict(zip(msg.name, msg.position))
        truth[stamp] = (model.angles_from_joints(q).tolist(), p.tolist())

    def frame(msg):
        found_at[common.stamp_to_ns(msg.header.stamp)] = (list(msg.tip_found), list(msg.target_found))

    def binocular(msg):
        stamp = common.stamp_to_ns(msg.header.stamp)
        if "t0" not in origin or "done" in origin or stamp <= origin["t0"] or stamp not in found_at:
            return
        rows["t"].append((stamp - origin["t0"]) * 1e-9)
        tip, target = found_at[stamp]
        rows["tip_found"].append(tip)
        rows["target_found"].append(target)
        rows["tip_V"].append(list(msg.tip) if msg.tip_valid else [math.nan] * 3)
        rows["camera_angles"].append(list(msg.camera_angles))
        stamps.append(stamp)

    sub = session.node.create_subscription(BinocularState, common.BINOCULAR, binocular, common.RECORD_QOS)
    session.on_joints, session.on_frame = joints, frame
    try:
        session.wait_until(lambda: len(rows["t"]) >= frames, timeout, f"{frames} frames with the target moving")
        origin["done"] = True
        # The truth of a frame may come after its BinocularState (two topics, one executor
        # that is free to take them in either order): matched by stamp once both are in.
        session.wait_until(lambda: all(s in truth for s in stamps), 10.0, "the true joint states of those frames")
        rows["true_camera_angles"] = [truth[s][0] for s in stamps]
        rows["target_xyz"] = [truth[s][1] for s in stamps]
    finally:
        session.on_joints = session.on_frame = None
        session.node.destroy_subscription(sub)
        session.node.destroy_publisher(pub)
    return rows


def run_experiment(n: int, seed: int, j3_deg: float, out: pathlib.Path, seconds: float = 10.0,
                   conditions=("gaze", "no_gaze", "no_gaze_mid"), overrides: dict | None = None) -> dict:
    from ..core.lvs_table import load_table
    from ..core.urdf_model import share_dir
    from .graph_session import GraphSession
    model = LegEyeModel(load_robot("hoap1"))
    table = load_table(share_dir() / "config" / "hoap1_lvs_table.yaml", model.robot.sha256)
    K = simulate.default_intrinsics()
    specs = gaze_pairs(model, n, seed, j3_deg, K)
    out.mkdir(parents=True, exist_ok=True)
    rows = {"model_gaze": []}
    rows.update({c: [] for c in conditions})
    t0 = time.monotonic()
    for i, (spec, seen) in enumerate(specs):     # the in-process model of the gaze condition
        m = model_run(model, spec, table, seconds)
        rows["model_gaze"].append({"pair": i, "converged": m.converged, "reason": m.reason,
                                   "time_to_converge_s": m.time_to_converge_s,
                                   "final_error_mm": m.final_error_mm, "final_error_px": m.final_error_px})
    if not conditions:
        specs = []
    with GraphSession(out / "logs", gaze=True, overrides=overrides) if conditions else contextlib.nullcontext() as session:
        still = StillTargetWatch(session) if conditions else None
        for i, (spec, seen) in enumerate(specs):
            for cond in conditions:
                run = spec if cond != "no_gaze_mid" else dataclasses.replace(spec, fixate_xyz=None)
                session.set_parameters("active_gaze", {"active": cond == "gaze"})
                start = {}

                def before_start():
                    f = session.features
                    start["tip_found"], start["target_found"] = list(f.tip_found), list(f.target_found)

                still.start()
                r = session.run(run, model, seconds=seconds, before_start=still.wrap(before_start))
                row = {"pair": i, "converged": r.converged, "time_to_converge_s": r.time_to_converge_s,
                       "final_error_mm": r.final_error_mm, "final_error_px": r.final_error_px,
                       "initial_error_mm": r.initial_error_mm, "final_state": r.final_state,
                       "halts": r.halts, "limit_violations": r.limit_violations,
                       "max_velocity_ratio": r.max_velocity_ratio, "start_seen_model": seen,
                       "start_seen_graph": start, "fixate_xyz": None if run.fixate_xyz is None
                       else list(run.fixate_xyz), "start_deg": r.start_deg, "target_xyz_m": r.target_xyz_m,
                       **still.result()}
                rows[cond].append(row)
                print(f"{cond:12s} pair {i:2d}: {'ok ' if r.converged else 'NO '} ttc "
                      f"{r.time_to_converge_s if r.time_to_converge_s is None else round(r.time_to_converge_s, 2)} "
                      f"final {r.final_error_mm:.2f} mm {r.final_state} {r.halts} start seen {start}",
                      flush=True)
    summary = {"pairs": n, "seed": seed, "j3_deg": j3_deg, "seconds": seconds,
               "wall_s": time.monotonic() - t0, "conditions": {}}
    for cond, rs in rows.items():
        ok = [r for r in rs if r["converged"]]
        summary["conditions"][cond] = {
            "converged": len(ok), "runs": len(rs),
            "time_to_converge_s": _quartiles([r["time_to_converge_s"] for r in ok]),
            "final_error_mm": _quartiles([r["final_error_mm"] for r in ok]),
            "limit_violations": sum(r.get("limit_violations", 0) for r in rs)}
    if rows.get("gaze"):     # the graph against its model, pair by pair
        pairs = list(zip(rows["model_gaze"], rows["gaze"]))
        d = [g["time_to_converge_s"] - m["time_to_converge_s"] for m, g in pairs if m["converged"] and g["converged"]]
        summary["graph_vs_model"] = {"same_outcome": sum(m["converged"] == g["converged"] for m, g in pairs),
                                     "pairs": len(pairs),
                                     "ttc_graph_minus_model_s": _quartiles(d),
                                     "ttc_within_0.5_s": sum(abs(x) <= 0.5 for x in d)}
    (out / "runs.json").write_text(json.dumps(rows, indent=1))
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary


def eye_sweeps(out: pathlib.Path, amplitudes=(0.06, 0.10), frames: int = 180) -> list[dict]:
    """still_tip_moving_target on the second default run (j3 = 30 deg), per exact_arctan and
    circle radius: the eyes' sweep and the spread of the still tip's V [rad], whether the
    points stayed in both images, and whether V used each image's own camera angles."""
    from .graph_session import GraphSession
    from .scenarios import default_runs
    model = LegEyeModel(load_robot("hoap1"))
    spec = default_runs(model)[1]
    rows = []
    for exact in (False, True):
        with GraphSession(out / f"logs_exact_{exact}", gaze=True,
                          overrides={"binocular_space": {"exact_arctan": exact}}) as session:
            for amplitude in amplitudes:
                r = still_tip_moving_target(session, model, spec, amplitude=amplitude, frames=frames)
                A, V = np.array(r["camera_angles"]), np.array(r["tip_V"])
                rows.append({"exact_arctan": exact, "radius_m": amplitude, "frames": len(V),
                             "both_in_both_images": int(sum(all(a) and all(b) for a, b in
                                                            zip(r["tip_found"], r["target_found"]))),
                             "eye_sweep_rad": (A.max(0) - A.min(0)).tolist(),
                             "tip_V_spread_rad": (V.max(0) - V.min(0)).tolist(),
                             "tip_V_std_rad": V.std(0).tolist(),
                             "own_frame_angles": bool(np.array_equal(A, np.array(r["true_camera_angles"])))})
                print(json.dumps(rows[-1]), flush=True)
    out.mkdir(parents=True, exist_ok=True)
    (out / "eye_sweeps.json").write_text(json.dumps(rows, indent=1))
    return rows


class StillTargetWatch:
    """During a run, the still target's V_d as binocular_space published it and the camera angles
    it came with (from the first frame of the run on): how far the eyes swept and how much V_d
    moved meanwhile [rad]."""

    def __init__(self, session):
        from lvs_interfaces.msg import BinocularState
        from ..ros import common
        self.rows, self.on = [], False
        session.node.create_subscription(BinocularState, common.BINOCULAR, self._state, common.RECORD_QOS)

    def _state(self, msg):
        if self.on and msg.target_valid:
            self.rows.append((list(msg.target), list(msg.camera_angles)))

    def start(self):
        self.rows, self.on = [], False

    def wrap(self, before_start):
        def inner():
            before_start()
            self.rows, self.on = [], True
        return inner

    def result(self) -> dict:
        self.on = False
        if not self.rows:
            return {"target_V_spread_rad": None, "eye_sweep_rad": None, "target_V_frames": 0}
        V = np.array([v for v, _ in self.rows])
        A = np.array([a for _, a in self.rows])
        return {"target_V_spread_rad": (V.max(0) - V.min(0)).tolist(),
                "eye_sweep_rad": (A.max(0) - A.min(0)).tolist(), "target_V_frames": len(V)}


def _quartiles(values) -> list | None:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return [round(float(q), 4) for q in np.percentile(v, [0, 25, 50, 75, 100])] if v else None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lvs_ros.experiments.gaze", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pairs", type=int, default=50)
    ap.add_argument("--seed", type=int, default=21)
    ap.add_argument("--j3", type=float, default=30.0, help="j3 [deg]")
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated time limit per run [s]")
    ap.add_argument("--conditions", nargs="*", default=["gaze", "no_gaze", "no_gaze_mid"],
                    help="graph conditions (none: the in-process model only)")
    ap.add_argument("--out", default="out/gaze")
    ap.add_argument("--eyes", action="store_true", help="the still-tip V measurement instead")
    ap.add_argument("--exact-arctan", action="store_true", help="binocular_space exact_arctan: true")
    args = ap.parse_args(argv)
    if args.eyes:
        eye_sweeps(pathlib.Path(args.out))
        return 0
    summary = run_experiment(args.pairs, args.seed, args.j3, pathlib.Path(args.out), args.seconds,
                             tuple(args.conditions),
                             {"binocular_space": {"exact_arctan": True}} if args.exact_arctan else None)
    print(json.dumps(summary["conditions"], indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
