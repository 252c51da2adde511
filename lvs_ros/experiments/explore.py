"""`lvs explore`: move the leg through the table's region in the lockstep graph and record a bag
of lvs/binocular and joint_states, from which `lvs fit --from-bag` fits R(j3), C(j3) with no
kinematic model.

How the leg is moved: not by servoing. The controller stays paused (zero commands) and each
pose is a reset of hoap1_bridge to sampled pybullet.start_positions (j0..j3), with the cameras
fixating the tip (pybullet.fixate_point all zero: the bridge fixates the tip where its simulated robot
puts it, as a gaze that keeps the marker in view would). The leg holds each pose for
frames_per_pose lockstep frames, then the next reset. So the bag holds a sequence of still
poses, each several frames long, not a continuous motion; pair_samples in `lvs fit --from-bag`
relies on that.

The poses: per j3 of the table's grid, `points` points drawn uniformly in (r, phi, psi) of the
table's region, turned into joint targets by the inverse kinematics of the URDF the experiment
is given (--robot). That URDF only chooses where to go; the simulated robot (--sim-robot, the
"true" one, default the same) decides where the tip then is, and the fit sees only what the
cameras and encoders of the simulated robot report.
"""
from __future__ import annotations

import dataclasses
import logging
import math
import pathlib
import sys
import time
import xml.etree.ElementTree as ET

import numpy as np

from ..core.kinematics import LEG_JOINTS, REDUNDANT_JOINT, LegEyeModel, WorkspaceError
from ..core.urdf_model import axis_angle_matrix, load_robot, rpy_matrix
from .demo import BagRecording

log = logging.getLogger(__name__)

EXPLORE_TOPICS = ("/lvs/binocular", "/joint_states")


@dataclasses.dataclass
class ExploreConfig:
    robot: str = "hoap1"            # URDF the experiment believes: joint targets of the region
    sim_robot: str | None = None    # URDF the simulation runs (default: robot)
    table: str | None = None        # region and j3 grid (default config/<robot>_lvs_table.yaml)
    points: int = 60                # poses per j3
    seed: int = 0
    j3_deg: list | None = None      # default: the table's j3 grid
    frames_per_pose: int = 4        # lockstep frames each pose is held (>= 4: see pair_samples)
    min_visible: float = 0.9        # share of the tip marker in sight of each camera (nominal model)
    log_dir: str = "out/explore/logs"
    startup_timeout: float = 90.0   # wall [s]
    pose_timeout: float = 60.0      # wall [s] for the frames of one pose


def region_of_table(table) -> dict:
    """The table's region (lvs fit writes r [m], phi, psi [rad]) in sample_pairs' layout."""
    reg = table.meta.get("region")
    if not isinstance(reg, dict) or not all(k in reg for k in ("r", "phi", "psi")):
        raise ValueError("the table has no region (r, phi, psi): give a table written by `lvs fit`")
    return {"r": tuple(reg["r"]), "phi_deg": tuple(np.degrees(reg["phi"])), "psi_deg": tuple(np.degrees(reg["psi"]))}


def explore_poses(model: LegEyeModel, region: dict, j3_values, points: int, rng: np.random.Generator,
                  min_visible: float = 0.9, max_tries: int = 200) -> tuple[list[np.ndarray], dict]:
    """`points` joint targets (j0, j1, j2, j3) [rad] per j3: points drawn uniformly in (r, phi,
    psi) of region, inverse kinematics of model, the cameras able to fixate the tip and (with
    min_visible > 0) at least min_visible of the marker in sight of each camera. Returns the
    poses, j3 by j3, and the rejected draws per reason."""
    from ..core.visibility import TipVisibility
    sight = TipVisibility(model) if min_visible > 0 else None
    lo = np.array([region["r"][0], math.radians(region["phi_deg"][0]), math.radians(region["psi_deg"][0])])
    hi = np.array([region["r"][1], math.radians(region["phi_deg"][1]), math.radians(region["psi_deg"][1])])
    poses, rejected = [], {"unreachable": 0, "out_of_view": 0, "hidden": 0}
    for j3 in j3_values:
        got = 0
        for _ in range(points * max_tries):
            if got == points:
                break
            p = model.spherical_to_cartesian(*rng.uniform(lo, hi))
            try:
                j = model.inverse_kinematics(p, j3)
                angles = model.fixation_angles(p)
            except WorkspaceError:
                rejected["unreachable"] += 1
                continue
            q_cam = model.camera_angles(*angles)
            if any(not (model.robot.joint(n).lower <= v <= model.robot.joint(n).upper) for n, v in q_cam.items()):
                rejected["out_of_view"] += 1
                continue
            if sight is not None and min(sight.fractions(j, j3, q_cam)) < min_visible:
                rejected["hidden"] += 1
                continue
            poses.append(np.array([*j, j3]))
            got += 1
        if got < points:
            raise WorkspaceError(f"only {got} of {points} poses found at j3 = {math.degrees(j3):.1f} deg")
    return poses, rejected


def run_explore(cfg: ExploreConfig, out_bag: pathlib.Path, out=sys.stdout) -> dict:
    """Start the lockstep graph (controller paused), record EXPLORE_TOPICS into out_bag while
    resetting the bridge to every pose of explore_poses; returns a summary."""
    from lvs_interfaces.msg import BinocularState
    from lvs_interfaces.srv import Reset
    from ..core.lvs_table import load_table
    from ..core.urdf_model import share_dir
    from ..ros import common
    from .graph_session import GraphSession, _ns

    model = LegEyeModel(load_robot(cfg.robot))
    table_path = pathlib.Path(cfg.table) if cfg.table else share_dir() / "config" / f"{cfg.robot}_lvs_table.yaml"
    table = load_table(table_path)
    j3_values = np.radians(cfg.j3_deg) if cfg.j3_deg else table.j3
    poses, rejected = explore_poses(model, region_of_table(table), j3_values, cfg.points,
                                    np.random.default_rng(cfg.seed), cfg.min_visible)
    sim_robot = cfg.sim_robot or cfg.robot
    overrides = {"hoap1_bridge": {"robot": sim_robot}, "stereo_camera": {"robot": sim_robot}}
    log.info(f"lvs explore: {len(poses)} poses ({len(j3_values)} j3 x {cfg.points}), simulated robot {sim_robot}, "
             f"recording {', '.join(EXPLORE_TOPICS)} to {out_bag}")
    log_dir = pathlib.Path(cfg.log_dir)
    wall0 = time.monotonic()
    seen = {"stamp": -1, "pose_at": None}
    refused: list[str] = []
    last = None
    rate_hz = 30.0
    period_ns = int(round(1e9 / rate_hz))     # the lockstep frame period (sim/lockstep.py)
    with GraphSession(log_dir, cfg.robot, rate_hz=rate_hz, overrides=overrides,
                      startup_timeout=cfg.startup_timeout) as session:
        from sensor_msgs.msg import JointState
        wanted = {"q": None}
        names = [*LEG_JOINTS, REDUNDANT_JOINT]

        def binocular(msg):
            seen["stamp"] = max(seen["stamp"], _ns(msg.header.stamp))

        def joint_states(msg):
            # the first frame of the pose: joint_states reporting the pose just set
            if wanted["q"] is None or seen["pose_at"] is not None:
                return
            pos = dict(zip(msg.name, msg.position))
            q = [pos.get(n, math.nan) for n in names]
            if np.allclose(q, wanted["q"], atol=1e-6, rtol=0.0):
                seen["pose_at"] = _ns(msg.header.stamp)
        session.node.create_subscription(BinocularState, common.BINOCULAR, binocular, common.RECORD_QOS)
        session.node.create_subscription(JointState, common.JOINT_STATES, joint_states, common.RECORD_QOS)
        session.pause(True)
        recording = BagRecording(out_bag, log_dir, topics=EXPLORE_TOPICS)
        wrote = ""
        try:
            session.wait_until(lambda: not recording.missing(session.node), cfg.startup_timeout,
                               f"the recorder of {out_bag} to subscribe")
            for k, q in enumerate(poses):
                session.set_parameters("hoap1_bridge", {"pybullet.start_positions": [float(v) for v in q],
                                                        "pybullet.fixate_point": [0.0, 0.0, 0.0],
                                                        "pybullet.joint_offsets": [0.0, 0.0, 0.0, 0.0]})
                wanted["q"], seen["pose_at"] = [float(v) for v in q], None
                result = session.call(session.reset_client, Reset.Request(), "hoap1_bridge reset")
                if not result.success:   # the simulated robot's cameras cannot fixate its tip there
                    refused.append(result.message)
                    continue
                session.wait_until(lambda: seen["pose_at"] is not None, cfg.pose_timeout,
                                   f"the joint_states of pose {k + 1}")
                last = seen["pose_at"] + (cfg.frames_per_pose - 1) * period_ns
                session.wait_until(lambda: seen["stamp"] >= last, cfg.pose_timeout,
                                   f"{cfg.frames_per_pose} frames of pose {k + 1}")
                if (k + 1) % 20 == 0 or k + 1 == len(poses):
                    log.info(f"  {k + 1}/{len(poses)} poses, wall {time.monotonic() - wall0:.0f} s")
            # the last pose's frames after `last` still count for it (pair_samples' settle_after)
            if last is not None:
                session.wait_until(lambda: seen["stamp"] >= last + 2 * period_ns, cfg.pose_timeout, "the last frames")
            wrote = recording.stop(spin=session.spin)
        finally:
            if not recording.dead():
                try:
                    recording.stop()
                except RuntimeError as exc:
                    log.warning(f"  {exc}")
    log.info(f"  {wrote}" + (f"; {len(refused)} resets refused (first: {refused[0]})" if refused else ""))
    return {"bag": str(out_bag), "poses": len(poses), "resets_refused": len(refused),
            "j3_deg": np.degrees(j3_values).round(4).tolist(),
            "points": cfg.points, "seed": cfg.seed, "robot": cfg.robot, "sim_robot": sim_robot,
            "table": str(table_path), "rejected_draws": rejected, "wall_s": round(time.monotonic() - wall0, 1)}


# ---------- a robot that differs from its URDF ----------
def _matrix_rpy(M: np.ndarray) -> tuple[float, float, float]:
    """URDF rpy (R = Rz(y) Ry(p) Rx(r)) of a rotation matrix."""
    pitch = math.asin(max(-1.0, min(1.0, -M[2, 0])))
    return math.atan2(M[2, 1], M[2, 2]), pitch, math.atan2(M[1, 0], M[0, 0])


def variant_urdf(source, out, length_scale: float = 1.1, offsets: dict | None = None,
                 joints=("j2_knee_pitch", "tip_marker_joint"), links=("thigh_link", "shank_link")) -> pathlib.Path:
    """A copy of the URDF `source` whose leg links are length_scale times as long (the origins of
    `joints`, the joints at the far ends of the links, and the visuals and inertials of `links`
    scaled along the link) and whose joints in `offsets` (name -> angle [rad]) have their zero
    turned by that angle about their axis (the true link is at reading + offset). Written to
    out; the source file is not changed."""
    tree = ET.parse(source)
    root = tree.getroot()
    for el in root.findall("joint"):
        origin = el.find("origin")
        if el.get("name") in joints and origin is not None:
            xyz = np.array(origin.get("xyz", "0 0 0").split(), float) * length_scale
            origin.set("xyz", " ".join(f"{v:.9g}" for v in xyz))
        if el.get("name") in (offsets or {}):
            if origin is None:
                origin = ET.SubElement(el, "origin")
            axis = np.array(el.find("axis").get("xyz").split(), float)
            M = rpy_matrix(np.array(origin.get("rpy", "0 0 0").split(), float)) \
                @ axis_angle_matrix(axis, offsets[el.get("name")])
            origin.set("rpy", " ".join(f"{v:.12g}" for v in _matrix_rpy(M)))
    for el in root.findall("link"):
        if el.get("name") not in links:
            continue
        for part in list(el.findall("visual")) + list(el.findall("collision")) + list(el.findall("inertial")):
            origin = part.find("origin")
            if origin is not None:
                xyz = np.array(origin.get("xyz", "0 0 0").split(), float) * length_scale
                origin.set("xyz", " ".join(f"{v:.9g}" for v in xyz))
            cyl = part.find("geometry/cylinder")
            if cyl is not None:
                cyl.set("length", f"{float(cyl.get('length')) * length_scale:.9g}")
    out = pathlib.Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tree.write(out, xml_declaration=True, encoding="utf-8")
    return out


# ---------- the measured case: the table of the wrong URDF against the table of a bag ----------
def _quartiles(v) -> list | None:
    return [round(float(x), 3) for x in np.percentile(v, [25, 50, 75])] if len(v) else None


def _stats(rows: list[dict]) -> dict:
    conv = [r for r in rows if r["converged"]]
    ttc = [r["time_to_converge_s"] for r in conv]
    mm = [r["final_error_mm"] for r in rows if r["final_error_mm"] is not None and math.isfinite(r["final_error_mm"])]
    return {"runs": len(rows), "converged": len(conv), "rate": round(len(conv) / max(1, len(rows)), 3),
            "time_to_converge_s_q25_q50_q75": _quartiles(ttc), "final_error_mm_q25_q50_q75": _quartiles(mm),
            "final_error_mm_converged_q50": _quartiles([r["final_error_mm"] for r in conv])[1] if conv else None,
            "reasons": {k: sum(r["reason"] == k for r in rows) for k in sorted({r["reason"] for r in rows})}}


def compare_tables(true_urdf: str, tables: dict, j3_deg=(0.0, 30.0, 60.0), pairs: int = 50, seed: int = 0,
                   time_limit: float = 8.0, graph_runs: int = 0, graph_j3_deg: float = 30.0,
                   log_dir: str = "out/bagfit/logs", out=sys.stdout) -> dict:
    """Servo the robot of true_urdf (in-process model, core.simulate: truth = true_urdf) with
    each table of `tables` (name -> path) over the same pairs: `pairs` start/target pairs per
    j3, sampled in Table 2's region on the true robot (reachable, in view, the marker in sight
    as lvs sweep draws them). With graph_runs, also the first graph_runs // len(tables) pairs
    at graph_j3_deg through the lockstep graph, whose bridge and cameras run true_urdf and
    whose controller (robot hoap1) uses each table in turn."""
    from ..core import baselines, fit, simulate
    from ..core.lvs_table import load_table
    from ..core.visibility import MIN_VISIBLE
    true = LegEyeModel(load_robot(true_urdf))
    loaded = {name: load_table(path) for name, path in tables.items()}
    cfg = simulate.SimConfig(time_limit=time_limit)
    doc = {"true_urdf": str(true_urdf), "tables": {k: str(v) for k, v in tables.items()}, "pairs_per_j3": pairs,
           "seed": seed, "time_limit_s": time_limit, "model": {}, "graph": {}}
    drawn = {}
    for ji, j3d in enumerate(j3_deg):
        rng = np.random.default_rng([seed, ji, int(round(j3d * 1000))])
        drawn[j3d], _ = simulate.sample_pairs(true, math.radians(j3d), pairs, rng, fit.PAPER_SPHERICAL_REGION,
                                              0.020, min_visible=MIN_VISIBLE)
    for name, table in loaded.items():
        law = baselines.controller("lvs", true, table)
        rows = []
        for j3d, ps in drawn.items():
            for pi, p in enumerate(ps):
                r = simulate.simulate(true, law, p.start_joints, math.radians(j3d), p.target_xyz, config=cfg)
                rows.append({"j3_deg": j3d, "pair": pi, "converged": r.converged, "reason": r.reason,
                             "time_to_converge_s": r.time_to_converge_s, "final_error_mm": r.final_error_mm,
                             "final_error_px": r.final_error_px})
        doc["model"][name] = {"all": _stats(rows), **{f"j3={j3d:g}": _stats([r for r in rows if r["j3_deg"] == j3d])
                                                       for j3d in drawn}, "rows": rows}
        s = doc["model"][name]["all"]
        print(f"model, {name}: {s['converged']}/{s['runs']} converged, time to converge q25/q50/q75 "
              f"{s['time_to_converge_s_q25_q50_q75']} s, final error {s['final_error_mm_q25_q50_q75']} mm, "
              f"{s['reasons']}", file=out, flush=True)
    if graph_runs:
        from .graph_session import GraphSession
        from .scenarios import RunSpec
        per = max(1, graph_runs // len(tables))
        ps = drawn.get(graph_j3_deg) or simulate.sample_pairs(
            true, math.radians(graph_j3_deg), per, np.random.default_rng([seed, 99]), fit.PAPER_SPHERICAL_REGION,
            0.020, min_visible=MIN_VISIBLE)[0]
        for name, path in tables.items():
            overrides = {"hoap1_bridge": {"robot": str(true_urdf)}, "stereo_camera": {"robot": str(true_urdf)},
                         "lvs_controller": {"table": str(path)}}
            rows = []
            with GraphSession(pathlib.Path(log_dir) / name, "hoap1", overrides=overrides) as session:
                for pi, p in enumerate(ps[:per]):
                    spec = RunSpec(math.radians(graph_j3_deg), tuple(map(float, p.start_joints)),
                                   tuple(map(float, p.target_xyz)), f"pair {pi}")
                    r = session.run(spec, true, seconds=time_limit, hold=0.0)
                    rows.append({"j3_deg": graph_j3_deg, "pair": pi, "converged": r.converged,
                                 "reason": "converged" if r.converged else r.final_state,
                                 "time_to_converge_s": r.time_to_converge_s, "final_error_mm": r.final_error_mm,
                                 "final_error_px": r.final_error_px, "wall_s": round(r.wall_s, 1)})
                    print(f"graph, {name}, pair {pi}: converged {r.converged}, t {r.time_to_converge_s}, "
                          f"{r.final_error_mm:.2f} mm, {r.final_error_px:.2f} px, wall {r.wall_s:.0f} s",
                          file=out, flush=True)
            doc["graph"][name] = {"all": _stats(rows), "rows": rows}
    return doc


def main(argv=None) -> int:
    """python -m lvs_ros.experiments.explore --true-urdf U --table NAME=PATH ... : compare_tables."""
    import argparse
    import json
    ap = argparse.ArgumentParser(prog="python -m lvs_ros.experiments.explore", description=compare_tables.__doc__)
    ap.add_argument("--true-urdf", required=True)
    ap.add_argument("--table", action="append", required=True, metavar="NAME=PATH")
    ap.add_argument("--j3", type=float, nargs="+", default=[0.0, 30.0, 60.0])
    ap.add_argument("--pairs", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-limit", type=float, default=8.0)
    ap.add_argument("--graph-runs", type=int, default=0)
    ap.add_argument("--graph-j3", type=float, default=30.0)
    ap.add_argument("--log-dir", default="out/bagfit/logs")
    ap.add_argument("--json", required=True)
    args = ap.parse_args(argv)
    tables = dict(t.split("=", 1) for t in args.table)
    doc = compare_tables(args.true_urdf, tables, args.j3, args.pairs, args.seed, args.time_limit,
                         args.graph_runs, args.graph_j3, args.log_dir)
    pathlib.Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    pathlib.Path(args.json).write_text(json.dumps(doc, indent=1, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
