"""Soak: the simulated graph under `lvs launch sim` with the leg at rest on its target, for
minutes; what leaks, what flaps, what exceeds a limit (docs/reliability.md).

  python -m lvs_ros.bench.soak [--minutes 10] [--rate 30] [--realtime] [--j3-deg 0]
                               [--warmup 30] [--out soak.json] [--log-dir DIR]

The graph starts converged: pybullet.start_positions = inverse kinematics of the target (the middle of
Table 2's region unless --target), the cameras fixate the tip there. `lvs launch sim` runs as
a child process (default: lockstep at pybullet.real_time_factor 1; --realtime: the wall clock), and a
monitor node of this process counts

  * servo state transitions and halts (lvs/servo_status; every change of state_name),
  * commands above the URDF velocity limit (lvs/joint_velocity_command, per joint) and
    non-finite ones (a command the bridge's guard has to stop),
  * joint positions past a URDF position limit (joint_states and lvs/sim/joint_states),
  * node deaths and respawns (the launcher's output),

and samples each node's RSS [kB] (psutil) and CPU [% of one core] over the
first and the last minute after the warm-up. Wall-clock durations; the simulated time covered
is reported from the bridge's stamps. Needs ROS_DOMAIN_ID of your own (a whole graph).
"""
from __future__ import annotations

import argparse
import json
import math
import pathlib
import re
import sys
import threading
import time

import numpy as np

from ..process import Process, executable
from .procstat import loadavg, process_cpu_s, rss_kb

NODES = ("hoap1_bridge", "stereo_camera", "blob_tracker", "binocular_space", "lvs_controller")


def sample(pids: dict[str, int]) -> dict:
    return {name: {"rss_kb": rss_kb(pid), "cpu_s": process_cpu_s(pid)} for name, pid in pids.items()}


def cpu_percent(a: dict, b: dict, seconds: float) -> dict:
    out = {}
    for name in a:
        ca, cb = a[name]["cpu_s"], b.get(name, {}).get("cpu_s")
        out[name] = None if ca is None or cb is None else round(100.0 * (cb - ca) / seconds, 1)
    return out


class LaunchProcess:
    """`lvs launch sim ...` as a child (lvs_ros.process: its own process group, the output in
    log_path); a thread follows the log for the node pids, deaths and respawns it prints."""

    def __init__(self, args: list[str], log_path: pathlib.Path):
        self.process = Process("lvs launch", [str(executable("lvs")), "launch", "sim", *args], log_path)
        self.proc = self.process.proc
        self.pids: dict[str, int] = {}
        self.deaths: list[str] = []
        self.respawned: list[str] = []
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self):
        with open(self.process.log_path) as log:
            partial = ""
            while True:
                partial += log.readline()
                if partial.endswith("\n"):
                    self._line(partial)
                    partial = ""
                elif self.done.is_set():
                    return
                else:                           # nothing new, or a line still being written
                    time.sleep(0.1)

    def _line(self, line: str) -> None:
        m = re.match(r"\s+\[(\d+)\] (\w+)", line)
        if m:
            self.pids[m.group(2)] = int(m.group(1))
        m = re.match(r"lvs launch: (\w+) exited with status", line)
        if m:
            self.deaths.append(line.strip())
        if line.startswith("lvs launch: respawned"):
            self.respawned.append(line.strip())

    def stop(self, timeout: float = 30.0) -> int:
        """SIGINT (the launcher stops its nodes), a second one, then SIGKILL to the group."""
        code = self.process.stop(timeout)
        self.done.set()
        self.thread.join(5.0)
        return code


class SoakCounters:
    """The soak's subscriptions: counts what the graph publishes (see the module docstring)."""

    def __init__(self, node, limits):
        from lvs_interfaces.msg import ServoStatus
        from sensor_msgs.msg import JointState
        from ..ros import common
        from ..nodes.hoap1_bridge import JOINTS_TRUTH
        self.limits = limits
        self.states: dict[str, int] = {}
        self.transitions: list[tuple[float, str, str]] = []
        self.last_state = None
        self.commands = 0
        self.over_limit = 0
        self.non_finite = 0
        self.max_ratio = 0.0          # max over commands and joints of |u| / URDF limit
        self.joint_msgs = 0
        self.past_limit = 0
        self.worst_past = 0.0         # [rad] furthest past a limit
        self.first_stamp = self.last_stamp = None
        node.create_subscription(ServoStatus, common.STATUS, self.on_status, common.STREAM_QOS)
        node.create_subscription(JointState, common.COMMAND, self.on_command, common.STREAM_QOS)
        node.create_subscription(JointState, common.JOINT_STATES, self.on_joints, common.STREAM_QOS)
        node.create_subscription(JointState, JOINTS_TRUTH, self.on_truth, common.STREAM_QOS)

    def on_status(self, msg):
        name = msg.state_name
        self.states[name] = self.states.get(name, 0) + 1
        if name != self.last_state:
            self.transitions.append((time.monotonic(), self.last_state, name))
            self.last_state = name

    def on_command(self, msg):
        self.commands += 1
        names = list(msg.name)
        for k, joint in enumerate(self.limits.names):
            if joint not in names or names.index(joint) >= len(msg.velocity):
                continue
            u = msg.velocity[names.index(joint)]
            if not math.isfinite(u):
                self.non_finite += 1
                continue
            ratio = abs(u) / self.limits.velocity[k]
            self.max_ratio = max(self.max_ratio, ratio)
            self.over_limit += int(ratio > 1.0)

    def _check_positions(self, msg):
        names = list(msg.name)
        for k, joint in enumerate(self.limits.names):
            if joint in names and names.index(joint) < len(msg.position):
                q = msg.position[names.index(joint)]
                past = max(self.limits.lower[k] - q, q - self.limits.upper[k])
                if past > 0:
                    self.past_limit += 1
                    self.worst_past = max(self.worst_past, past)

    def on_joints(self, msg):
        self.joint_msgs += 1
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        self.first_stamp = stamp if self.first_stamp is None else self.first_stamp
        self.last_stamp = stamp

    def on_truth(self, msg):
        self._check_positions(msg)

    def halts(self, after: float = -math.inf) -> dict:
        out: dict[str, int] = {}
        for t, _, name in self.transitions:
            if t >= after and name.startswith("HALTED"):
                out[name] = out.get(name, 0) + 1
        return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lvs_ros.bench.soak", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=10.0, help="soak length after the warm-up [min]")
    ap.add_argument("--warmup", type=float, default=30.0, help="wall seconds before the first sample")
    ap.add_argument("--rate", type=float, default=30.0, help="camera frame rate [Hz]")
    ap.add_argument("--realtime", action="store_true", help="lvs launch sim --realtime (wall clock)")
    ap.add_argument("--j3-deg", type=float, default=0.0, help="redundant joint [deg]")
    ap.add_argument("--target", type=float, nargs=3, help="target [m] (default: the region's centre)")
    ap.add_argument("--window", type=float, default=60.0,
                    help="CPU sampling window at the start and at the end [s]")
    ap.add_argument("--out", help="write the summary as JSON here")
    ap.add_argument("--log-dir", default=None, help="node logs (default log/soak-<time>)")
    args = ap.parse_args(argv)

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from ..core.fit import region_centre
    from ..core.joint_guard import JointLimits
    from ..core.kinematics import LEG_JOINTS, LegEyeModel
    from ..core.urdf_model import load_robot

    model = LegEyeModel(load_robot("hoap1"))
    j3 = math.radians(args.j3_deg)
    target = np.array(args.target) if args.target else region_centre(model)
    start = model.inverse_kinematics(target, j3)
    limits = JointLimits.from_robot(model.robot, list(LEG_JOINTS))
    log_dir = pathlib.Path(args.log_dir or f"log/soak-{time.strftime('%Y%m%d-%H%M%S')}")
    log_dir.mkdir(parents=True, exist_ok=True)

    def flt(xs):
        return "[" + ",".join(repr(float(x)) for x in xs) + "]"
    launch_args = ["--log-dir", str(log_dir / "nodes"),
                   "-p", f"hoap1_bridge.pybullet.start_positions:={flt([*start, j3])}",
                   "-p", f"hoap1_bridge.pybullet.frame_rate_hz:={args.rate!r}",
                   "-p", f"stereo_camera.rate_hz:={args.rate!r}",
                   "-p", f"stereo_camera.pybullet.target_xyz:={flt(target)}"]
    if args.realtime:
        launch_args.append("--realtime")

    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("lvs_soak_monitor", context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    mon = SoakCounters(node, limits)
    launch = LaunchProcess(launch_args, log_dir / "launch.log")

    def spin_for(seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end and launch.proc.poll() is None:
            executor.spin_once(timeout_sec=0.05)

    summary: dict = {"mode": "realtime" if args.realtime else "lockstep, real_time_factor 1",
                     "rate_hz": args.rate, "j3_deg": args.j3_deg, "target_m": target.round(5).tolist(),
                     "start_deg": np.degrees(start).round(3).tolist(), "loadavg_start": loadavg()}
    try:
        spin_for(args.warmup)
        if launch.proc.poll() is not None or set(launch.pids) != set(NODES):
            raise RuntimeError(f"the graph did not come up: {launch.deaths or launch.pids}")
        pids = dict(launch.pids)
        t0 = time.monotonic()
        stamp0, commands0, transitions0 = mon.last_stamp, mon.commands, len(mon.transitions)
        state0 = mon.last_state
        s0 = sample(pids)
        spin_for(args.window)
        s1 = sample(pids)
        total = args.minutes * 60.0
        next_print = time.monotonic() + 60.0
        while time.monotonic() - t0 < total - args.window and launch.proc.poll() is None:
            spin_for(min(5.0, total - args.window - (time.monotonic() - t0)))
            if time.monotonic() >= next_print:
                next_print += 60.0
                print(f"soak: {(time.monotonic() - t0) / 60:.1f} min, state {mon.last_state}, "
                      f"{len(mon.transitions) - transitions0} transitions, RSS "
                      f"{ {n: rss_kb(p) for n, p in pids.items()} } kB", flush=True)
        s2 = sample(pids)
        spin_for(args.window)
        s3 = sample(pids)
        t1 = time.monotonic()
        wall = t1 - t0
        soak_transitions = [(round(t - t0, 2), a, b) for t, a, b in mon.transitions if t >= t0]
        summary.update({
            "wall_s": round(wall, 1),
            "sim_s": None if stamp0 is None or mon.last_stamp is None else round(mon.last_stamp - stamp0, 1),
            "state_at_start": state0, "state_at_end": mon.last_state,
            "transitions": len(soak_transitions), "transition_list": soak_transitions[:50],
            "halts": mon.halts(after=t0),
            "commands": mon.commands - commands0,
            "commands_over_velocity_limit": mon.over_limit, "non_finite_commands": mon.non_finite,
            "max_command_over_limit_ratio": round(mon.max_ratio, 4),
            "joint_positions_past_limit": mon.past_limit, "worst_past_limit_rad": mon.worst_past,
            "node_deaths": launch.deaths, "respawns": launch.respawned,
            "rss_kb_start": {n: s0[n]["rss_kb"] for n in pids},
            "rss_kb_end": {n: s3[n]["rss_kb"] for n in pids},
            "rss_growth_percent": {n: None if not (s0[n]["rss_kb"] and s3[n]["rss_kb"]) else
                                   round(100.0 * (s3[n]["rss_kb"] - s0[n]["rss_kb"]) / s0[n]["rss_kb"], 2)
                                   for n in pids},
            "cpu_percent_first_window": cpu_percent(s0, s1, args.window),
            "cpu_percent_last_window": cpu_percent(s2, s3, args.window),
            "loadavg_end": loadavg(),
        })
    finally:
        code = launch.stop()
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    summary["launch_exit"] = code
    text = json.dumps(summary, indent=1)
    print(text)
    if args.out:
        pathlib.Path(args.out).write_text(text + "\n")
    return 0 if not summary.get("node_deaths") and summary.get("wall_s") else 1


if __name__ == "__main__":
    sys.exit(main())
