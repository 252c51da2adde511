"""Helpers of the fault-injection suite: a graph file of the test's own (remappings, respawn
flags), the joint-limit watch over what the bridge publishes, and a few message builders."""
from __future__ import annotations

import copy
import math
import pathlib
import subprocess
import sys

import numpy as np
import yaml

from lvs_ros.core.joint_guard import JointLimits
from lvs_ros.core.kinematics import LEG_JOINTS, LegEyeModel
from lvs_ros.core.urdf_model import load_robot, share_dir

NODES = ("hoap1_bridge", "stereo_camera", "blob_tracker", "binocular_space", "lvs_controller")
MODEL = LegEyeModel(load_robot("hoap1"))
LIMITS = JointLimits.from_robot(MODEL.robot, list(LEG_JOINTS))
# Physics velocities of a joint the guard holds at its URDF limit come back from PyBullet's
# motor within its numerical slack (measured: up to 3.00047 rad/s on j2 for a 3.0 rad/s limit,
# 1.6e-4 of it, while the guard commanded exactly 3.0); a command above the limit executed
# unscaled would be far beyond (100 rad/s).
VELOCITY_TOLERANCE = 1e-3      # [relative to the limit]
POSITION_TOLERANCE = 1e-9      # [rad]


def write_graph(path: pathlib.Path, remappings: dict | None = None, respawn: dict | None = None) -> str:
    """A copy of config/sim_graph.yaml with extra remappings {exe: {from: to}} and respawn
    flags {exe: respawn_delay [s]}; returns its path (Graph and lvs launch take it)."""
    doc = yaml.safe_load((share_dir() / "config" / "sim_graph.yaml").read_text())
    doc = copy.deepcopy(doc)
    for entry in doc["nodes"]:
        exe = entry["executable"]
        if remappings and exe in remappings:
            entry.setdefault("remappings", {}).update(remappings[exe])
        if respawn and exe in respawn:
            entry["respawn"] = True
            entry["respawn_delay"] = float(respawn[exe])
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(doc))
    return str(path)


class LimitWatch:
    """Subscribes the bridge's joint_states and lvs/sim/joint_states; counts positions past a
    URDF limit and physics velocities above the URDF velocity limit."""

    def __init__(self, node):
        from sensor_msgs.msg import JointState
        from lvs_ros.ros import common
        from lvs_ros.nodes.hoap1_bridge import JOINTS_TRUTH
        self.messages = 0
        self.past_position = []        # (topic, joint, q)
        self.over_velocity = []        # (topic, joint, v)
        self.max_speed_ratio = 0.0
        self.last_truth = None
        self.truth_speeds = []         # (stamp [s], max |v| of j0..j2 [rad/s]) of every true state
        for topic in (common.JOINT_STATES, JOINTS_TRUTH):
            node.create_subscription(JointState, topic, lambda m, t=topic: self.on_joints(t, m),
                                     common.RECORD_QOS)
        self.truth_topic = JOINTS_TRUTH

    def on_joints(self, topic, msg):
        self.messages += 1
        names = list(msg.name)
        for k, joint in enumerate(LIMITS.names):
            if joint not in names:
                continue
            i = names.index(joint)
            if topic == self.truth_topic and i < len(msg.position):
                q = msg.position[i]
                if not (LIMITS.lower[k] - POSITION_TOLERANCE <= q <= LIMITS.upper[k] + POSITION_TOLERANCE):
                    self.past_position.append((topic, joint, q))
            if i < len(msg.velocity):
                v = msg.velocity[i]
                self.max_speed_ratio = max(self.max_speed_ratio, abs(v) / LIMITS.velocity[k])
                if not abs(v) <= LIMITS.velocity[k] * (1.0 + VELOCITY_TOLERANCE):
                    self.over_velocity.append((topic, joint, v))
        if topic == self.truth_topic:
            self.last_truth = msg
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            self.truth_speeds.append((stamp, float(self.speeds().max())))

    def speeds(self) -> np.ndarray | None:
        """|velocity| of j0..j2 in the newest true joint_states [rad/s]."""
        m = self.last_truth
        if m is None:
            return None
        names = list(m.name)
        return np.array([abs(m.velocity[names.index(j)]) for j in LIMITS.names])

    def report(self) -> str:
        return (f"{self.messages} joint_states; past a position limit: {self.past_position[:5]} "
                f"({len(self.past_position)}); above the velocity limit: {self.over_velocity[:5]} "
                f"({len(self.over_velocity)}); max |v|/limit {self.max_speed_ratio:.4f}")


def at_rest_overrides(j3: float = 0.0, target=None) -> tuple[dict, np.ndarray]:
    """Graph overrides with the leg started on its target (start = IK of the target)."""
    from lvs_ros.core.fit import region_centre
    target = np.asarray(target if target is not None else region_centre(MODEL), float)
    start = MODEL.inverse_kinematics(target, j3)
    return ({"hoap1_bridge": {"pybullet.start_positions": [*map(float, start), float(j3)]},
             "stereo_camera": {"pybullet.target_xyz": [float(v) for v in target]}}, target)


def moving_overrides(j3: float = math.radians(30)) -> tuple[dict, np.ndarray]:
    """Overrides of a run that takes a few seconds (the out-of-view test's pair)."""
    def sp(r, phi, psi):
        return MODEL.spherical_to_cartesian(r, math.radians(phi), math.radians(psi))
    start = MODEL.inverse_kinematics(sp(0.15, 80, 70), j3)
    target = sp(0.19, 110, 50)
    fixate = (MODEL.tip_position(start, j3) + target) / 2
    return ({"hoap1_bridge": {"pybullet.start_positions": [*map(float, start), float(j3)],
                              "pybullet.fixate_point": [float(v) for v in fixate]},
             "stereo_camera": {"pybullet.target_xyz": [float(v) for v in target]}}, target)


def relay(*args) -> subprocess.Popen:
    """python -m lvs_ros.bench.frame_relay ARGS (stdout and stderr to a pipe)."""
    return subprocess.Popen([sys.executable, "-m", "lvs_ros.bench.frame_relay", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


RELAYED = {"blob_tracker": {"stereo/left/image_raw": "lvs/relayed/left/image_raw",
                            "stereo/right/image_raw": "lvs/relayed/right/image_raw"}}


class GraphRig:
    """The simulated graph of a test module (its own graph file, `overrides`) and a test node
    of its own in a context of its own, spun by `executor`; dead() lists the nodes that died,
    close() stops everything."""

    def __init__(self, tmp, overrides: dict, node_name: str):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from lvs_ros.launcher import Graph
        self.tmp = tmp
        self.graph = Graph(write_graph(tmp / "graph.yaml"), tmp / "logs", overrides).start()
        self.rclpy = rclpy
        self.ctx = rclpy.context.Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node(node_name, context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)

    def dead(self):
        return [f"{p.name} (status {p.proc.returncode}):\n{self.graph.tail(p)}" for p in self.graph.dead()]

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.shutdown(context=self.ctx)
        self.graph.stop()
