"""`lvs explore`: move the leg through the table's region in the lockstep graph and record a bag
of lvs/binocular and joint_states, from which `lvs fit --from-bag` fits R(j3), C(j3) with no
kinematic model.

How the leg is moved: not by servoing. The controller stays paused (zero commands) and each
pose is a reset of hoap1_bridge to sampled start_positions (j0..j3), with the cameras
fixating the tip (fixate_point all zero: the bridge fixates the tip where its simulated robot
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
import math
import pathlib
import sys
import time
import xml.etree.ElementTree as ET

import numpy as np

from ..core.kinematics import LEG_JOINTS, REDUNDANT_JOINT, LegEyeModel, WorkspaceError
from ..core.urdf_model import axis_angle_matrix, load_robot, rpy_matrix
from ..process import Process, module_command
from .demo import RECORDER_NODE, BagRecording

EXPLORE_TOPICS = ("/lvs/binocular", "/joint_states")


class TopicRecording(BagRecording):
    """BagRecording of other topics than demo's BAG_TOPICS (lvs record as a process of its
    own, sim time)."""

    def __init__(self, path: pathlib.Path, log_dir: pathlib.Path, topics=EXPLORE_TOPICS,
                 compression: str = "zstd"):
        self.path, self.topics, self.subscribed_at = path, tuple(topics), None
        path.parent.mkdir(parents=True, exist_ok=True)
        self.process = Process("lvs_record", module_command(
            "lvs_ros.bag.recorder", "-o", path, "--compression", compression, "--use-sim-time",
            *self.topics), log_dir / "lvs_record.log", this_package=True)
        self.log_path = self.process.log_path

    def missing(self, node, settle: float = 0.5) -> list[str]:
        missing = [t for t in self.topics
                   if not any(i.node_name == RECORDER_NODE for i in node.get_subscriptions_info_by_topic(t))]
        if missing:
            self.subscribed_at = None
            return missing
        if self.subscribed_at is None:
            self.subscribed_at = time.monotonic()
        return [] if time.monotonic() - self.subscribed_at >= settle else list(self.topics)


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
    from std_srvs.srv import Trigger
    from ..core.lvs_table import load_table
    from ..core.urdf_model import share_dir
    from ..nodes import common
    from .graph_session import GraphSession, _ns

    model = LegEyeModel(load_robot(cfg.robot))
    table_path = pathlib.Path(cfg.table) if cfg.table else share_dir() / "config" / f"{cfg.robot}_lvs_table.yaml"
    table = load_table(table_path)
    j3_values = np.radians(cfg.j3_deg) if cfg.j3_deg else table.j3
    poses, rejected = explore_poses(model, region_of_table(table), j3_values, cfg.points,
                                    np.random.default_rng(cfg.seed), cfg.min_visible)
    sim_robot = cfg.sim_robot or cfg.robot
    overrides = {"hoap1_bridge": {"robot": sim_robot}, "stereo_camera": {"robot": sim_robot}}
    print(f"lvs explore: {len(poses)} poses ({len(j3_values)} j3 x {cfg.points}), simulated robot {sim_robot}, "
          f"recording {', '.join(EXPLORE_TOPICS)} to {out_bag}", file=out, flush=True)
    log_dir = pathlib.Path(cfg.log_dir)
    wall0 = time.monotonic()
    seen = {"stamp": -1, "pose_at": None}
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
        session.node.create_subscription(BinocularState, common.BINOCULAR, binocular, common.STREAM_QOS)
        session.node.create_subscription(JointState, common.JOINT_STATES, joint_states, common.STREAM_QOS)
        session.pause(True)
        recording = TopicRecording(out_bag, log_dir)
        wrote = ""
        try:
            session._wait(lambda: not recording.missing(session.node), cfg.startup_timeout,
                          f"the recorder of {out_bag} to subscribe")
            for k, q in enumerate(poses):
                session.set_parameters("hoap1_bridge", {"start_positions": [float(v) for v in q],
                                                        "fixate_point": [0.0, 0.0, 0.0],
                                                        "joint_offsets": [0.0, 0.0, 0.0, 0.0]})
                wanted["q"], seen["pose_at"] = [float(v) for v in q], None
                result = session._call(session.reset_client, Trigger.Request(), "hoap1_bridge reset")
                if not result.success:
                    raise RuntimeError(result.message)
                session._wait(lambda: seen["pose_at"] is not None, cfg.pose_timeout,
                              f"the joint_states of pose {k + 1}")
                last = seen["pose_at"] + (cfg.frames_per_pose - 1) * period_ns
                session._wait(lambda: seen["stamp"] >= last, cfg.pose_timeout,
                              f"{cfg.frames_per_pose} frames of pose {k + 1}")
                if (k + 1) % 20 == 0 or k + 1 == len(poses):
                    print(f"  {k + 1}/{len(poses)} poses, wall {time.monotonic() - wall0:.0f} s", file=out, flush=True)
            # the last pose's frames after `last` still count for it (pair_samples' settle_after)
            session._wait(lambda: seen["stamp"] >= last + 2 * period_ns, cfg.pose_timeout, "the last frames")
            wrote = recording.stop(spin=session.spin)
        finally:
            if not recording.dead():
                try:
                    recording.stop()
                except RuntimeError as exc:
                    print(f"  {exc}", file=sys.stderr)
    print(f"  {wrote}", file=out, flush=True)
    return {"bag": str(out_bag), "poses": len(poses), "j3_deg": np.degrees(j3_values).round(4).tolist(),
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
