"""Who may move the leg, over real topics on the running simulated graph (lockstep): a
future-stamped zero command does not switch the servo off; a stamped and an unstamped intruder
on the command topic do not drive the leg and are named; a second hoap1_bridge and a second
lvs_controller are named and the leg is held; the emergency stop holds the leg until it is
released and ~/reset is called. After each case the servo reaches a new target. Measured values
are printed (pytest -s)."""
from __future__ import annotations

import time

import numpy as np
import pytest

from faults.fault_helpers import GraphRig, LimitWatch, at_rest_overrides
from lvs_ros.core.kinematics import LEG_JOINTS
from lvs_ros.ros import common

J0 = LEG_JOINTS[0]
INTRUDER_RATE = 50.0        # [Hz] as the reproduction
INTRUDER_S = 3.0            # [s] wall
# j0 may move by what the servo itself does while the intruder is on (it is held: nothing);
# an intruder in control moved it 0.9 rad in 5 s
FOLLOW_TOLERANCE = 0.01     # [rad]
SIM_SECONDS = 1e8           # stamps beyond this are not the lockstep graph's (a realtime bridge's)


class Rig(GraphRig):
    def __init__(self, tmp):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PointStamped
        from lvs_interfaces.msg import ServoStatus
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Bool
        from lvs_ros.nodes.hoap1_bridge import JOINTS_TRUTH
        overrides, self.target = at_rest_overrides()
        super().__init__(tmp, overrides, "safety_monitor")
        n = self.node
        self.watch = LimitWatch(n)
        self.status = []
        self.diagnostics = {}        # status name -> newest DiagnosticStatus
        self.truth = None            # newest lvs/sim/joint_states of the lockstep bridge
        self.stamp = None            # its stamp
        n.create_subscription(ServoStatus, common.STATUS, self.status.append, common.RECORD_QOS)
        n.create_subscription(DiagnosticArray, common.DIAGNOSTICS, self._diag, common.RECORD_QOS)
        n.create_subscription(JointState, JOINTS_TRUTH, self._truth, common.RECORD_QOS)
        self.target_pub = n.create_publisher(PointStamped, common.TARGET_POSITION, common.STREAM_QOS)
        self.estop_pub = n.create_publisher(Bool, common.ESTOP, common.ESTOP_QOS)
        self.PointStamped, self.JointState, self.Bool = PointStamped, JointState, Bool
        self.targets = 0
        self.wait(lambda: self.last() == "CONVERGED", 120.0, "the first convergence")

    def _diag(self, msg):
        for s in msg.status:
            self.diagnostics[s.name] = s

    def _truth(self, msg):
        if msg.header.stamp.sec < SIM_SECONDS:
            self.truth, self.stamp = msg, msg.header.stamp

    def bridge(self) -> dict:
        """hoap1_bridge's newest counts and state on /diagnostics, as one dict."""
        out = {}
        for part in ("counts", "state"):
            s = self.diagnostics.get(f"hoap1_bridge: {part}")
            if s is not None:
                out.update({kv.key: kv.value for kv in s.values}, **({"message": s.message} if part == "state" else {}))
        return out

    def j0(self) -> float:
        return float(self.truth.position[list(self.truth.name).index(J0)])

    def last(self):
        return self.status[-1].state_name if self.status else None

    def spin(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def wait(self, predicate, timeout, what):
        end = time.monotonic() + timeout
        while not predicate():
            assert not self.dead(), self.dead()
            assert time.monotonic() < end, f"timed out waiting for {what}; last status {self.last()}: " \
                f"{self.status[-1].detail if self.status else ''}; bridge {self.bridge()}"
            self.executor.spin_once(timeout_sec=0.02)

    def new_target_is_reached(self, timeout=120.0):
        """A target 1.5 cm from the last one (up, then down): the servo converges on it."""
        self.targets += 1
        offset = np.array([0.0, 0.0, 0.015 if self.targets % 2 else 0.0])
        m = self.PointStamped()
        m.header.frame_id = "base_link"
        m.point.x, m.point.y, m.point.z = map(float, self.target + offset)
        n = len(self.status)
        for _ in range(5):
            self.target_pub.publish(m)
            self.spin(0.05)
        self.wait(lambda: any(s.state_name == "RUNNING" for s in self.status[n:]), 30.0, "the new target")
        k = next(i for i in range(n, len(self.status)) if self.status[i].state_name == "RUNNING")
        self.wait(lambda: self.status[-1].state_name == "CONVERGED" and len(self.status) > k, timeout,
                  "CONVERGED on the new target")

    def intruder(self, name):
        """A node of another name in this process (as another process on the domain would be)."""
        return self.rclpy.create_node(name, context=self.ctx)

    def command(self, velocity, stamp=None):
        m = self.JointState(name=list(LEG_JOINTS), velocity=[float(v) for v in velocity])
        if stamp is not None:
            m.header.stamp = stamp
        return m


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    r = Rig(tmp_path_factory.mktemp("command_safety"))
    yield r
    r.close()


def test_a_future_stamped_zero_command_is_refused_and_the_servo_reaches_a_new_target(rig):
    """The reproduction: one zero command stamped sec = 2e9 from another process. Refused
    (counted on /diagnostics); the servo still reaches the next target."""
    node = rig.intruder("future_stamper")
    pub = node.create_publisher(rig.JointState, common.COMMAND, common.STREAM_QOS)
    rig.executor.add_node(node)
    rig.wait(lambda: pub.get_subscription_count() > 0, 30.0, "the bridge's subscription")
    before = int(rig.bridge().get("refused_future_stamp", 0))
    from builtin_interfaces.msg import Time
    pub.publish(rig.command([0.0, 0.0, 0.0], Time(sec=2_000_000_000)))
    rig.wait(lambda: int(rig.bridge().get("refused_future_stamp", 0)) > before, 30.0, "the refusal counted")
    rig.executor.remove_node(node)
    node.destroy_node()
    rig.wait(lambda: rig.bridge().get("state") == "running", 30.0, "the one-shot writer gone")
    rig.new_target_is_reached()
    print(f"\nfuture stamp: refused_future_stamp {rig.bridge()['refused_future_stamp']}, then converged")


@pytest.mark.parametrize("stamped", [True, False], ids=["stamped", "unstamped"])
def test_an_intruder_on_the_command_topic_does_not_drive_the_leg_and_is_named(rig, stamped):
    """0.5 rad/s on j0 at 50 Hz for 3 s from a node that is not lvs_controller, stamped with the
    newest frame's stamp or not at all, published from the moment its publisher exists (the
    race with discovery): j0 does not follow, the bridge names the writer on /diagnostics and
    the servo in servo_status (HALTED_COMMAND_CONFLICT); once it is gone the servo converges."""
    node = rig.intruder("intruder")
    pub = node.create_publisher(rig.JointState, common.COMMAND, common.STREAM_QOS)
    rig.executor.add_node(node)
    n = len(rig.status)
    q0 = rig.j0()
    moved, sent = 0.0, 0
    end = time.monotonic() + INTRUDER_S
    while time.monotonic() < end:
        pub.publish(rig.command([0.5, 0.0, 0.0], rig.stamp if stamped else None))
        sent += 1
        rig.spin(1.0 / INTRUDER_RATE)
        moved = max(moved, abs(rig.j0() - q0))
    named = rig.bridge()
    conflicts = [s for s in rig.status[n:] if s.state_name == "HALTED_COMMAND_CONFLICT"]
    rig.executor.remove_node(node)
    node.destroy_node()
    print(f"\nintruder {'stamped' if stamped else 'unstamped'}: {sent} commands at 0.5 rad/s, j0 moved "
          f"{moved:.5f} rad at most; bridge: {named.get('hold_reason')!r}, refused_conflict "
          f"{named.get('refused_conflict')}; servo: {conflicts[-1].detail if conflicts else None!r}")
    assert moved < FOLLOW_TOLERANCE, moved
    assert "/intruder" in named.get("hold_reason", ""), named
    assert conflicts and "/intruder" in conflicts[-1].detail
    rig.wait(lambda: rig.bridge().get("state") == "running", 30.0, "the intruder gone")
    rig.new_target_is_reached()
    assert not rig.watch.over_velocity and not rig.watch.past_position, rig.watch.report()


@pytest.mark.parametrize("exe", ["lvs_controller", "hoap1_bridge"])
def test_a_second_controller_or_bridge_is_named_and_the_leg_held(rig, exe):
    """A second lvs_controller (same name: two writers of the commands) or a second
    hoap1_bridge (pybullet, realtime: a second writer of joint_states) started by hand on the
    domain: named on the bridge's /diagnostics and in servo_status, the leg still; once it is
    stopped the servo converges on a new target."""
    from lvs_ros.process import Process, node_command
    params = {"use_sim_time": True} if exe == "lvs_controller" else {"pybullet.clock": "realtime"}
    # the second bridge's true states away from the camera (it would render that robot)
    remaps = {"lvs/sim/joint_states": "lvs/second/sim_joint_states"} if exe == "hoap1_bridge" else None
    proc = Process(f"second_{exe}", node_command(exe, params=params, remaps=remaps),
                   rig.tmp / f"second_{exe}.log")
    try:
        n = len(rig.status)
        rig.wait(lambda: f"/{exe}" in rig.bridge().get("hold_reason", ""), 90.0, f"the second {exe} named")
        rig.wait(lambda: any(s.state_name == "HALTED_COMMAND_CONFLICT" for s in rig.status[n:]), 30.0,
                 "HALTED_COMMAND_CONFLICT")
        q0 = rig.j0()
        rig.spin(1.0)
        held = abs(rig.j0() - q0)
        detail = next(s.detail for s in reversed(rig.status) if s.state_name == "HALTED_COMMAND_CONFLICT")
        print(f"\nsecond {exe}: bridge {rig.bridge()['hold_reason']!r}; servo {detail!r}; j0 moved "
              f"{held:.6f} rad in 1 s")
        assert held < 1e-4
    finally:
        proc.stop()
    rig.wait(lambda: rig.bridge().get("state") == "running", 60.0, f"the second {exe} gone")
    rig.new_target_is_reached()


def test_the_emergency_stop_holds_until_released_and_reset(rig):
    """lvs/estop true: every command zeroed (the servo HALTED_ESTOP); false: still held (the
    bridge waits for ~/reset, which is refused while the stop is pressed, and says so on
    lvs/bridge_hold: the servo stays HALTED_ESTOP with that detail); ~/reset: the servo
    converges on a new target."""
    from std_srvs.srv import Trigger
    client = rig.node.create_client(Trigger, "/hoap1_bridge/reset")
    rig.wait(client.service_is_ready, 30.0, "~/reset")

    def reset():
        future = client.call_async(Trigger.Request())
        rig.wait(future.done, 30.0, "the reset")
        return future.result()
    n = len(rig.status)
    rig.estop_pub.publish(rig.Bool(data=True))
    rig.wait(lambda: rig.bridge().get("hold_reason") == "emergency stop", 30.0, "the e-stop on /diagnostics")
    rig.wait(lambda: rig.last() == "HALTED_ESTOP", 30.0, "HALTED_ESTOP")
    refused = reset()
    assert not refused.success and "still pressed" in refused.message
    # a new target while stopped: the leg does not go
    q0 = rig.j0()
    m = rig.PointStamped()
    m.header.frame_id = "base_link"
    m.point.x, m.point.y, m.point.z = map(float, rig.target + [0.0, 0.0, 0.015])
    rig.target_pub.publish(m)
    rig.spin(1.5)
    assert abs(rig.j0() - q0) < 1e-4
    rig.estop_pub.publish(rig.Bool(data=False))
    rig.wait(lambda: "released" in rig.bridge().get("hold_reason", ""), 30.0, "the release")
    rig.wait(lambda: "~/reset" in rig.status[-1].detail, 30.0, "the servo told of the reset needed")
    assert rig.last() == "HALTED_ESTOP"
    rig.spin(1.0)
    assert abs(rig.j0() - q0) < 1e-4, "released but not reset: the leg must stay still"
    done = reset()
    assert done.success, done.message
    rig.wait(lambda: rig.bridge().get("state") == "running", 30.0, "running after the reset")
    assert any(s.state_name == "HALTED_ESTOP" for s in rig.status[n:])
    rig.new_target_is_reached()


def test_a_table_with_r_times_1000_is_refused_at_start(tmp_path):
    """The reproduction's R(j3) x 1000: lvs_controller exits with status 1 and the reason."""
    import yaml
    from lvs_ros.core.urdf_model import share_dir
    from lvs_ros.process import Process, node_command
    doc = yaml.safe_load((share_dir() / "config" / "hoap1_lvs_table.yaml").read_text())
    doc["R"][3] = (np.array(doc["R"][3]) * 1000).tolist()
    path = tmp_path / "x1000.yaml"
    path.write_text(yaml.safe_dump(doc))
    proc = Process("lvs_controller", node_command("lvs_controller", params={"table": str(path)}),
                   tmp_path / "controller.log")
    end = time.monotonic() + 60.0
    while proc.running() and time.monotonic() < end:
        time.sleep(0.1)
    log = proc.log()
    assert proc.stop() == 1, log
    assert "does not describe this robot" in log and "x1000.yaml" in log, log
    print("\n" + next(line for line in log.splitlines() if "does not describe" in line))
