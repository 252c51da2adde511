"""SIGKILL of each node in turn mid-run, in a graph whose entries say respawn: true: the leg
stops (its true joint velocities fall to zero, and stay there) within 0.1 s of the
image that the last command answering a new frame was computed from (the last good input), the
node is started again by the launcher's supervision
(Graph.supervise), and the servo resumes and converges. The stop time is measured on the
bridge's own stamps: simulated time in lockstep (asserted), wall time with --realtime (only
reported: it depends on the machine's load). Measured values are printed (pytest -s)."""
from __future__ import annotations

import json
import os
import signal
import time

import pytest

from faults.fault_helpers import NODES, LimitWatch, moving_overrides, write_graph
from lvs_ros.launcher import Graph

STOPPED = 1e-3          # [rad/s] every leg joint
STOP_BUDGET = 0.1       # [s] from the last good image to a still leg (config/hoap1_bridge.yaml
                        # command_timeout 0.09 runs from that image's time in lockstep)
RESPAWN_DELAY = 3.0     # [s] wall before the launcher starts the node again
LOCKSTEP_TIMEOUT = 0.2  # [s] wall a frame waits for its command (missed frames step quickly)
STILL_FRAMES = 3        # true states after the first still one before the stop is judged


def _s(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


class Rig:
    def __init__(self, tmp, realtime=False):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from lvs_interfaces.msg import ServoStatus
        from sensor_msgs.msg import JointState
        from lvs_interfaces.srv import Reset
        from lvs_ros.ros import common
        overrides, _ = moving_overrides()
        overrides["hoap1_bridge"]["pybullet.lockstep_timeout"] = LOCKSTEP_TIMEOUT
        path = write_graph(tmp / "graph.yaml", respawn={n: RESPAWN_DELAY for n in NODES})
        self.graph = Graph(path, tmp / "logs", overrides, realtime=realtime).start()
        self.rclpy = rclpy
        self.ctx = rclpy.context.Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node("fault_killer", context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.watch = LimitWatch(self.node)
        self.status = None
        self.states = []                 # every servo state seen, in order
        self.frame_stamp = None          # newest bridge frame [s]
        self.good = []                   # (image stamp, bridge time [s] at arrival) of every
        self.last_source = None          # command answering a new frame with a non-zero velocity
        self.fatal = []
        self.node.create_subscription(ServoStatus, common.STATUS, self._status, common.RECORD_QOS)
        self.node.create_subscription(JointState, common.JOINT_STATES, self._joints, common.RECORD_QOS)
        self.node.create_subscription(JointState, common.COMMAND, self._command, common.RECORD_QOS)
        self.reset_client = self.node.create_client(Reset, "/hoap1_bridge/reset")

    def _joints(self, msg):
        self.frame_stamp = _s(msg.header.stamp)

    def _command(self, msg):
        source = _s(msg.header.stamp)
        if source != self.last_source and any(abs(v) > 0 for v in msg.velocity):
            self.last_source = source
            self.good.append((source, self.frame_stamp))

    def _status(self, msg):
        self.status = msg
        self.states.append(msg.state_name)

    def spin(self, predicate, timeout, what, explain=None):
        end = time.monotonic() + timeout
        while not predicate():
            _, fatal = self.graph.supervise()
            assert not fatal, [self.graph.tail(p) for p in fatal]
            assert time.monotonic() < end, f"timed out after {timeout} s waiting for {what} " \
                                           f"(state {self.status.state_name if self.status else None})" \
                                           + (f"; {explain()}" if explain else "")
            self.executor.spin_once(timeout_sec=0.02)

    def since(self, n_states: int, n_truth: int) -> str:
        """What the monitor saw after the n_states-th status and n_truth-th true state: the
        servo states in order (runs collapsed) and the largest true joint speed."""
        runs = [s for i, s in enumerate(self.states[n_states:]) if i == 0 or s != self.states[n_states + i - 1]]
        speeds = [v for _, v in self.watch.truth_speeds[n_truth:]]
        return (f"{len(self.states) - n_states} statuses since the reset ({' -> '.join(runs) or 'none'}), "
                f"{len(speeds)} true states, fastest {max(speeds, default=float('nan')):.3g} rad/s")

    def reset(self):
        from lvs_interfaces.srv import Reset
        self.spin(self.reset_client.service_is_ready, 60.0, "~/reset")
        f = self.reset_client.call_async(Reset.Request())
        self.spin(f.done, 60.0, "the reset")
        assert f.result().success, f.result().message

    def moving(self):
        v = self.watch.speeds()
        return self.status is not None and self.status.state_name == "RUNNING" and v is not None \
            and v.max() > 0.02

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.shutdown(context=self.ctx)
        self.graph.stop()


def kill_and_measure(rig: Rig, name: str) -> dict:
    marks = (len(rig.states), len(rig.watch.truth_speeds))
    rig.reset()
    first_good = len(rig.good)
    rig.spin(rig.moving, 90.0, "the leg moving", lambda: rig.since(*marks))
    proc = next(p for p in rig.graph.procs if p.name == name)
    respawns = rig.graph.respawns.get(name, 0)
    os.kill(proc.proc.pid, signal.SIGKILL)
    killed = len(rig.watch.truth_speeds) - 1     # the true state that showed the leg moving
    killed_at = rig.watch.truth_speeds[killed][0]
    out = {"node": name}
    if name != "hoap1_bridge":
        rig.spin(lambda: rig.watch.speeds() is not None and rig.watch.speeds().max() < STOPPED,
                 60.0, "the leg to stop")
        # Then STILL_FRAMES more true states: the stop is the first still state after the last
        # one that moved, and the last good image the newest one a command answered before it.
        # Judged on the first still state alone, a monitor could see it before a command still
        # in its queue (one executor, several topics; busy fresh clones measured 0.1333 s).
        seen = len(rig.watch.truth_speeds)
        rig.spin(lambda: len(rig.watch.truth_speeds) >= seen + STILL_FRAMES, 60.0, "the leg to stay still")
        # Whether the launcher restarted the node (RESPAWN_DELAY of wall time) before this
        # monitor saw the still leg depends on the machine's load (it did once at load 15), not
        # on the graph: only reported. The stop itself is judged on the bridge's simulated time.
        out["respawned_before_stop_seen"] = rig.graph.respawns.get(name, 0) > respawns
        after = rig.watch.truth_speeds[killed:]
        last_moving = max(i for i, (_, v) in enumerate(after) if v >= STOPPED)
        stopped_at = after[last_moving + 1][0]
        before = [g for g in rig.good[first_good:] if g[0] < stopped_at]
        assert before, (f"no command with a velocity answered a frame before the stop at {stopped_at} "
                        f"(after the reset: {rig.good[first_good:][:5]})")
        image, arrival = max(before)
        out["stop_after_last_good_s"] = round(stopped_at - image, 4)
        out["stop_after_last_command_s"] = None if arrival is None else round(stopped_at - arrival, 4)
        out["stop_after_kill_s"] = round(stopped_at - killed_at, 4)
        # a late command (for an image before the stop) may move a still leg again: reported
        out["moved_again_after_a_stop"] = any(v < STOPPED for _, v in after[:last_moving])
    rig.spin(lambda: rig.graph.respawns.get(name, 0) > respawns, 60.0, f"{name} respawned")
    t0 = time.monotonic()
    rig.spin(lambda: rig.status is not None and rig.status.state_name == "CONVERGED" and
             rig.graph.respawns.get(name, 0) > respawns, 180.0, "CONVERGED after the respawn")
    out["converged_wall_s_after_respawn"] = round(time.monotonic() - t0, 1)
    return out


@pytest.fixture(scope="module")
def lockstep(tmp_path_factory):
    r = Rig(tmp_path_factory.mktemp("sigkill_lockstep"))
    yield r
    r.close()


# Upstream of the controller a dead node once took 0.30-0.37 s to stop the leg: the
# controller's watchdog republished the last command with its old stamp until the stale rule
# halted, and each repeat re-armed the bridge's command_timeout. The bridge now re-arms it only
# on a command answering a newer image.
@pytest.mark.parametrize("name", ["blob_tracker", "stereo_camera", "binocular_space", "lvs_controller"])
def test_sigkill_upstream_node_stops_the_leg_in_time_and_respawns(lockstep, name):
    m = kill_and_measure(lockstep, name)
    print("\nlockstep", json.dumps(m))
    assert m["stop_after_last_good_s"] <= STOP_BUDGET + 1e-6, m
    assert not lockstep.watch.past_position and not lockstep.watch.over_velocity, lockstep.watch.report()


def test_sigkill_of_the_bridge_respawns_and_the_servo_converges_again(lockstep):
    m = kill_and_measure(lockstep, "hoap1_bridge")
    print("\nlockstep", json.dumps(m))
    assert not lockstep.watch.past_position and not lockstep.watch.over_velocity, lockstep.watch.report()


# On the wall clock (`lvs launch sim --realtime`) the stop time depends on the machine's load:
# it is measured by hand, not asserted here (docs/reliability.md).
