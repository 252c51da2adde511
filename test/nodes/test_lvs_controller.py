"""lvs_controller alone: synthetic binocular states and joint states in, commands out."""
import math

import numpy as np
import pytest

from lvs_ros.core.lvs_table import load_table
from lvs_ros.core.urdf_model import load_robot, share_dir
from ros_helpers import spin_until

GAIN = 3.0
PERIOD_NS = 33_333_333      # the synthetic inputs' frame period [ns]


@pytest.fixture
def controller(ros_node, launch_node):
    from lvs_interfaces.msg import BinocularState, ServoStatus
    from sensor_msgs.msg import JointState
    got = {"cmd": [], "status": []}
    ros_node.create_subscription(JointState, "lvs/joint_velocity_command", got["cmd"].append, 10)
    ros_node.create_subscription(ServoStatus, "lvs/servo_status", got["status"].append, 10)
    pub_b = ros_node.create_publisher(BinocularState, "lvs/binocular", 10)
    pub_j = ros_node.create_publisher(JointState, "joint_states", 10)
    proc = launch_node("lvs_controller", params={"gain": GAIN, "max_velocity": [50.0, 50.0, 50.0]})

    def drive(V, Vd, j3=0.3, tip_valid=True, age=0.0, until=lambda s: True, timeout=30.0, target_confidence=1.0,
              target_detail=""):
        got["cmd"].clear()
        got["status"].clear()

        last = {"ns": None}

        def tick():
            # a camera's pace, 30 Hz by this node's clock: spin_until calls tick() after every
            # message, and a burst of stamps a millisecond apart would make the controller's
            # period (the median stamp interval) and so its stale limit tiny (a busy-machine run
            # halted a fresh input as stale at "limit 8 frames = 0.006 s")
            now = ros_node.get_clock().now()
            if last["ns"] is not None and now.nanoseconds - last["ns"] < PERIOD_NS:
                return bool(got["status"]) and until(got["status"][-1])
            last["ns"] = now.nanoseconds
            js = JointState(name=["j3_hip_rotation"], position=[j3])
            js.header.stamp = now.to_msg()
            pub_j.publish(js)
            b = BinocularState(tip=list(V), target=list(Vd), tip_valid=tip_valid, target_valid=True,
                               tip_confidence=float(tip_valid), target_confidence=target_confidence,
                               target_detail=target_detail)
            b.header.stamp = (now - rclpy_duration(age)).to_msg()
            pub_b.publish(b)
            return bool(got["status"]) and until(got["status"][-1])
        assert spin_until(ros_node, tick, timeout, step=0.03), proc.log()
        status = got["status"][-1]
        # the command published with that status (on a loaded machine a later watchdog step
        # may already have published another): the one with the status's velocities
        spin_until(ros_node, lambda: any(list(c.velocity) == list(status.command) for c in got["cmd"]), 5.0)
        matching = [c for c in got["cmd"] if list(c.velocity) == list(status.command)]
        assert matching, (status, got["cmd"][-3:])
        return matching[-1], status
    return drive


def rclpy_duration(seconds):
    from rclpy.duration import Duration
    return Duration(nanoseconds=int(seconds * 1e9))


def test_command_equals_minus_lambda_R_error(controller):
    table = load_table(share_dir() / "config" / "hoap1_lvs_table.yaml", load_robot("hoap1").sha256)
    V, Vd, j3 = np.array([0.20, 0.05, 1.10]), np.array([0.21, 0.03, 1.12]), 0.3
    cmd, status = controller(V, Vd, j3, until=lambda s: s.state_name == "RUNNING")
    R, _ = table.interpolate(j3)
    expected = -GAIN * R @ (V - Vd)
    assert list(cmd.name) == ["j0_hip_yaw", "j1_hip_pitch", "j2_knee_pitch"]
    assert np.allclose(cmd.velocity, expected, atol=1e-12)
    assert status.gain == GAIN and status.j3 == pytest.approx(j3)
    assert np.allclose(status.error, V - Vd) and status.error_norm == pytest.approx(np.linalg.norm(V - Vd))


def test_halts_on_lost_feature_stale_stamp_and_nan_then_resumes(controller):
    V, Vd = [0.20, 0.05, 1.10], [0.21, 0.03, 1.12]
    for kw, state in ((dict(tip_valid=False), "HALTED_FEATURE_LOST"),
                      (dict(age=1.0), "HALTED_STALE_INPUT"),
                      (dict(V=[math.nan, 0.05, 1.1]), "HALTED_NOT_FINITE"),
                      (dict(j3=1.5), "HALTED_LIMIT")):
        args = {"V": V, "Vd": Vd, **kw}
        cmd, status = controller(args.pop("V"), args.pop("Vd"), until=lambda s: s.state_name == state, **args)
        assert list(cmd.velocity) == [0.0, 0.0, 0.0] and status.state_name == state and status.detail
    cmd, status = controller(V, Vd, until=lambda s: s.state_name == "RUNNING")
    assert np.any(np.array(cmd.velocity) != 0.0)


def test_a_coarse_target_is_never_converged_on_and_the_status_says_why(controller):
    """A target the tracker is not sure of (a ring found by its outline, confidence 0.5) with
    the tip on it: the servo keeps servoing, RUNNING with the reason, for 1.5 s of frames
    (5 x converge_hold); the same target found sure converges."""
    V, Vd = [0.20, 0.05, 1.10], [0.2005, 0.05, 1.1005]      # |V - V_d| = 0.0007 rad < 0.003
    seen = {}

    def frames(s):      # every distinct status of the servo's steps on a frame
        seen[(s.header.stamp.sec, s.header.stamp.nanosec)] = s
        return sum(x.detail.startswith("not converged") for x in seen.values()) >= 45
    controller(V, Vd, target_confidence=0.5, target_detail="coarse: ring outline", until=frames)
    states = [s.state_name for s in seen.values() if s.state_name != "WAITING"]
    assert states and set(states) == {"RUNNING"}, states
    assert {s.detail for s in seen.values() if s.state_name == "RUNNING"} == {
        "not converged: target confidence 0.50 (below 1): coarse: ring outline"}
    cmd, status = controller(V, Vd, until=lambda s: s.state_name == "CONVERGED")
    assert status.detail == ""
    # a confidence that is not one is refused at the door: a safe halt, with the reason
    cmd, status = controller(V, Vd, target_confidence=math.nan, until=lambda s: s.state_name == "HALTED_NOT_FINITE")
    assert list(cmd.velocity) == [0.0, 0.0, 0.0]
    assert "target_confidence [nan] must be in [0, 1]" in status.detail


def test_the_bridges_hold_halts_by_its_reason_not_its_words(controller, ros_node):
    """lvs/bridge_hold (BridgeHold, latched): DISARMED waits, ESTOP halts HALTED_ESTOP,
    COMMAND_CONFLICT halts HALTED_COMMAND_CONFLICT, each with the bridge's detail; NONE frees
    the leg whatever its detail says."""
    from lvs_interfaces.msg import BridgeHold
    from lvs_ros.ros import common
    pub = ros_node.create_publisher(BridgeHold, common.BRIDGE_HOLD, common.LATCHED_QOS)
    V, Vd = [0.20, 0.05, 1.10], [0.21, 0.03, 1.12]
    for reason, detail, state in ((BridgeHold.DISARMED, "disarmed: call ~/enable", "WAITING"),
                                  (BridgeHold.ESTOP, "emergency stop released: call ~/reset", "HALTED_ESTOP"),
                                  (BridgeHold.COMMAND_CONFLICT, "second writer /x", "HALTED_COMMAND_CONFLICT"),
                                  (BridgeHold.NONE, "emergency stop", "RUNNING")):
        pub.publish(BridgeHold(reason=reason, detail=detail))
        # the first WAITING may still be the startup's ("waiting for ..."): wait for the hold's own
        expected = "" if reason == BridgeHold.NONE else detail
        cmd, status = controller(V, Vd, until=lambda s: s.state_name == state and expected in s.detail)
        if reason == BridgeHold.NONE:
            assert np.any(np.array(cmd.velocity) != 0.0) and not status.detail
        else:
            assert list(cmd.velocity) == [0.0, 0.0, 0.0] and detail in status.detail


def test_a_malformed_table_stops_the_node_with_a_clear_error(launch_node, tmp_path):
    bad = tmp_path / "bad_table.yaml"
    bad.write_text("format_version: 1\nR: [1, 2\n")
    proc = launch_node("lvs_controller", params={"table": str(bad)})
    assert proc.proc.wait(60) == 1
    log = proc.log()
    assert "not valid YAML" in log and str(bad) in log and "Traceback" not in log
