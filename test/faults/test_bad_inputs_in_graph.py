"""Bad inputs of every kind into the running simulated graph (lockstep, the leg servoing), the
node/message combinations test/nodes does not cover: stereo_camera's joint_states and
lvs/target_position, the controller's joint_states and binocular states from the future, and
commands to the bridge with NaN, a wrong length, 100 and -50 rad/s. After each case every node
is alive and new frames keep coming; over the whole module no joint moves faster than its
URDF velocity limit or stands past a position limit (the bridge's joint_states and
lvs/sim/joint_states), and the servo converges once the inputs are good again.

The injector is a second writer of what it injects: each case's publisher lives for that case
only, and the bridge runs with command_source: any (a teleop tool's setting), so that the bad
commands reach its guard; a second joint_states writer holds the leg while it lasts (test_
command_safety.py tests those rules)."""
from __future__ import annotations

import math
import time

import pytest

from faults.fault_helpers import NODES, GraphRig, LimitWatch, moving_overrides
from lvs_ros.core.kinematics import LEG_JOINTS, REDUNDANT_JOINT

MARK = "fault_injection"      # frame_id of every injected message: the watch skips them
INJECT_S = 1.5                # [s] wall, each case


def _stamp_ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class Rig(GraphRig):
    def __init__(self, tmp):
        from geometry_msgs.msg import PointStamped
        from lvs_interfaces.msg import BinocularState, ServoStatus, StereoFeatures
        from sensor_msgs.msg import JointState
        from lvs_ros.ros import common
        overrides, self.target = moving_overrides()
        overrides["hoap1_bridge"]["command_source"] = "any"
        super().__init__(tmp, overrides, "fault_injector")
        n = self.node
        self.watch = LimitWatch(n)
        self.watch_on = self.watch.on_joints
        self.watch.on_joints = lambda topic, m: None if m.header.frame_id == MARK else self.watch_on(topic, m)
        self.features = None
        self.status = []
        self.stamp = None       # newest frame stamp of the bridge
        n.create_subscription(StereoFeatures, common.FEATURES, self._features, common.RECORD_QOS)
        n.create_subscription(ServoStatus, common.STATUS, self.status.append, common.RECORD_QOS)
        n.create_subscription(JointState, common.JOINT_STATES, self._joints, common.RECORD_QOS)
        self.topics = {     # a case's publisher is created for it (inject)
            "sim_joints": (JointState, "lvs/sim/joint_states"),
            "joints": (JointState, common.JOINT_STATES),
            "target": (PointStamped, common.TARGET_POSITION),
            "binocular": (BinocularState, common.BINOCULAR),
            "command": (JointState, common.COMMAND),
        }
        self.qos = common.STREAM_QOS
        self.wait(lambda: self.features is not None and self.stamp is not None, 90.0, "the graph")

    def _features(self, msg):
        self.features = msg

    def _joints(self, msg):
        if msg.header.frame_id != MARK:
            self.stamp = msg.header.stamp

    def wait(self, predicate, timeout, what):
        end = time.monotonic() + timeout
        while not predicate():
            assert not self.dead(), self.dead()
            assert time.monotonic() < end, f"timed out waiting for {what}"
            self.executor.spin_once(timeout_sec=0.02)

    def inject(self, topic, make, seconds=INJECT_S, period=0.01):
        """Publish make(newest frame stamp) every `period` s for `seconds` of wall time, from a
        publisher of this case's own (matched first), destroyed at the end."""
        pub = self.node.create_publisher(*self.topics[topic], self.qos)
        self.wait(lambda: pub.get_subscription_count() > 0, 30.0, f"a subscriber of {topic}")
        try:
            self._inject(pub, make, seconds, period)
        finally:
            self.node.destroy_publisher(pub)

    def _inject(self, pub, make, seconds, period):
        end = time.monotonic() + seconds
        nxt = 0.0
        while time.monotonic() < end:
            if time.monotonic() >= nxt:
                msg = make(self.stamp)
                pub.publish(msg)
                nxt = time.monotonic() + period
            self.executor.spin_once(timeout_sec=period / 2)

    def frames_continue(self, timeout=30.0):
        """New tracked frames of the bridge's own stamps still come after the injection
        (an injected stamp from the future is not one of them)."""
        now = _stamp_ns(self.stamp)
        def ok():
            return now + 3 * 33_000_000 < _stamp_ns(self.features.header.stamp) < now + 10_000_000_000
        self.wait(ok, timeout, "new frames after the injection")


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    r = Rig(tmp_path_factory.mktemp("bad_inputs"))
    yield r
    r.close()


# ---------- message builders: each takes the newest frame stamp ----------
ALL = [*LEG_JOINTS, REDUNDANT_JOINT]


def joints(position=(0.1, 0.6, 1.4, 0.5), names=ALL, velocity=None, future_s=0.0):
    from sensor_msgs.msg import JointState
    from lvs_ros.ros.common import stamp_from_ns

    def make(stamp):
        m = JointState(name=list(names), position=[float(v) for v in position],
                       velocity=[float(v) for v in (velocity if velocity is not None else [0.0] * len(position))])
        m.header.frame_id = MARK
        m.header.stamp = stamp_from_ns(_stamp_ns(stamp) + int(future_s * 1e9))
        return m
    return make


def point(xyz, frame="base_link"):
    from geometry_msgs.msg import PointStamped

    def make(stamp):
        m = PointStamped()
        m.header.frame_id = frame
        m.header.stamp = stamp
        m.point.x, m.point.y, m.point.z = map(float, xyz)
        return m
    return make


def command(velocity, names=LEG_JOINTS):
    from sensor_msgs.msg import JointState

    def make(stamp):
        m = JointState(name=list(names), velocity=[float(v) for v in velocity])
        m.header.stamp = stamp
        m.header.frame_id = MARK
        return m
    return make


def binocular(future_s, tip=(0.16, 0.01, 0.96), target=(0.08, 0.01, 0.9)):
    from lvs_interfaces.msg import BinocularState
    from lvs_ros.ros.common import stamp_from_ns

    def make(stamp):
        m = BinocularState(tip=list(tip), target=list(target), tip_valid=True, target_valid=True)
        m.header.stamp = stamp_from_ns(_stamp_ns(stamp) + int(future_s * 1e9))
        m.header.frame_id = MARK
        return m
    return make


NAN, INF = math.nan, math.inf
CASES = {
    # stereo_camera (its joint_states are lvs/sim/joint_states in the graph)
    "camera_joints_nan": ("sim_joints", joints((NAN, NAN, NAN, NAN))),
    "camera_joints_inf": ("sim_joints", joints((INF, -INF, INF, 0.0))),
    "camera_joints_short": ("sim_joints", joints((0.1, 0.2))),
    "camera_joints_names_only": ("sim_joints", joints(())),
    "camera_joints_huge": ("sim_joints", joints((1e300, -1e300, 1e300, 1e300))),
    "camera_joints_unknown_names": ("sim_joints", joints((0.1, 0.2), names=("a", "b"))),
    "target_nan": ("target", point((NAN, 0.0, 0.0))),
    "target_inf": ("target", point((INF, -INF, 0.0))),
    "target_huge": ("target", point((1e300, 1e300, -1e300))),
    "target_other_frame": ("target", point((0.1, 0.0, -0.1), frame="map")),
    # lvs_controller's joint_states with names but no positions, and its variants
    "controller_joints_j3_without_position": ("joints", joints((), names=(REDUNDANT_JOINT,))),
    "controller_joints_j3_nan": ("joints", joints((NAN,), names=(REDUNDANT_JOINT,))),
    "controller_joints_short": ("joints", joints((0.1,), names=ALL)),
    "controller_joints_future": ("joints", joints((0.1, 0.6, 1.4, 0.5), future_s=30.0)),
    # lvs_controller's binocular states stamped 30 s ahead, and NaN
    "binocular_future": ("binocular", binocular(30.0)),
    "binocular_nan": ("binocular", binocular(0.0, tip=(NAN, 0.0, 1.0))),
    # the bridge's commands, in the running graph
    "command_nan": ("command", command((NAN, 0.5, 0.5))),
    "command_inf": ("command", command((INF, 0.0, 0.0))),
    "command_wrong_length": ("command", command((0.5, 0.5))),
    "command_too_long": ("command", command((0.5, 0.5, 0.5, 0.5), names=(*LEG_JOINTS, "extra"))),
    "command_100_rad_s": ("command", command((100.0, 100.0, 100.0))),
    "command_minus_50_rad_s": ("command", command((-50.0, -50.0, -50.0))),
    "command_plus_50_rad_s": ("command", command((50.0, 50.0, 50.0))),
    "command_unknown_names": ("command", command((1.0, 1.0, 1.0), names=("a", "b", "c"))),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_input_kills_no_node_and_frames_go_on(rig, case):
    topic, make = CASES[case]
    rig.inject(topic, make)
    assert not rig.dead(), rig.dead()
    rig.frames_continue()
    assert not rig.dead(), rig.dead()
    assert not rig.watch.past_position and not rig.watch.over_velocity, rig.watch.report()


def test_after_the_faults_no_limit_was_crossed_and_the_servo_converges(rig):
    """The +-50 rad/s commands left the leg at its joint limits: a new run from the start
    pose (~/reset) on the original target must converge."""
    from std_srvs.srv import Trigger
    rig.inject("target", point(rig.target), seconds=0.5, period=0.05)
    client = rig.node.create_client(Trigger, "/hoap1_bridge/reset")
    rig.wait(client.service_is_ready, 30.0, "~/reset")
    future = client.call_async(Trigger.Request())
    rig.wait(future.done, 30.0, "the reset")
    assert future.result().success, future.result().message
    n = len(rig.status)
    def last():
        return rig.status[-1].state_name if rig.status else None
    try:
        rig.wait(lambda: len(rig.status) > n and last() == "CONVERGED", 120.0, "CONVERGED")
    except AssertionError as exc:
        raise AssertionError(f"{exc}; last status {last()}: {rig.status[-1].detail if rig.status else ''}")
    assert not rig.dead(), rig.dead()
    assert rig.watch.messages > 100
    assert not rig.watch.past_position and not rig.watch.over_velocity, rig.watch.report()
    assert set(NODES) == {p.name for p in rig.graph.procs}


def test_camera_joint_states_from_the_future_do_not_freeze_the_camera(rig):
    """A joint_states stamped 30 s ahead on the camera's input: the camera must go on
    rendering the bridge's frames (stereo_camera keeps rendered_ns, the newest stamp it
    rendered, and skips every frame older than it)."""
    rig.inject("sim_joints", joints((0.1, 0.6, 1.4, 0.5), future_s=30.0), seconds=0.3)
    assert not rig.dead(), rig.dead()
    rig.frames_continue(timeout=20.0)
