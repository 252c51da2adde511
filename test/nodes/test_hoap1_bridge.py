"""hoap1_bridge alone (pybullet backend): joint limits and the command timeout on the wall
clock (pybullet.clock: realtime), and the lockstep simulated clock driven by a stand-in pipeline."""
import time

import numpy as np
import pytest

from lvs_ros.core.urdf_model import load_robot
from lvs_ros.ros import common
from ros_helpers import spin_until

# The commands come from the test's own node, not from lvs_controller: as a teleop tool's.
TELEOP = {"command_source": "any", "gaze_command_source": "any"}


def enable(ros_node, proc, data=True):
    """~/enable of the ros2_control backend (it starts disarmed)."""
    from std_srvs.srv import SetBool
    client = ros_node.create_client(SetBool, "hoap1_bridge/enable")
    assert spin_until(ros_node, client.service_is_ready, 30.0), proc.log()
    future = client.call_async(SetBool.Request(data=data))
    assert spin_until(ros_node, future.done, 10.0), proc.log()
    return future.result()


def test_stops_at_the_urdf_joint_limit_and_after_the_command_timeout(ros_node, launch_node):
    from sensor_msgs.msg import JointState
    upper = load_robot("hoap1").joint("j0_hip_yaw").upper
    states = []
    ros_node.create_subscription(JointState, "joint_states", states.append, 50)
    cmd_pub = ros_node.create_publisher(JointState, "lvs/joint_velocity_command", 10)
    proc = launch_node("hoap1_bridge", params={**TELEOP, "pybullet.start_positions": [1.0, 0.6, 1.4, 0.0],
                                               "pybullet.clock": "realtime"})
    assert spin_until(ros_node, lambda: bool(states), 30.0), proc.log()
    names = list(states[-1].name)
    for n in ("j0_hip_yaw", "j3_hip_rotation", "left_camera_pan", "camera_tilt", "neck_pan"):
        assert n in names

    def j0():
        return states[-1].position[names.index("j0_hip_yaw")]

    def push():
        cmd_pub.publish(JointState(name=["j0_hip_yaw", "j1_hip_pitch", "j2_knee_pitch"], velocity=[1.0, 0.0, 0.0]))
        return False
    start = time.monotonic()
    spin_until(ros_node, push, 2.0, step=0.02)       # 2 s at 1 rad/s would pass the 1.2 rad limit
    assert time.monotonic() - start >= 2.0
    assert j0() <= upper + 0.01 and j0() > upper - 0.05
    # back off, then stop commanding: the joint must stop within the timeout
    def back():
        cmd_pub.publish(JointState(name=["j0_hip_yaw", "j1_hip_pitch", "j2_knee_pitch"], velocity=[-0.5, 0.0, 0.0]))
        return False
    spin_until(ros_node, back, 0.6, step=0.02)
    spin_until(ros_node, lambda: False, 0.5)          # well past the 0.1 s timeout
    a = j0()
    spin_until(ros_node, lambda: False, 1.0)
    assert abs(j0() - a) < 1e-3 and j0() < upper - 0.1


def test_non_finite_commands_are_refused(ros_node, launch_node):
    from sensor_msgs.msg import JointState
    states = []
    ros_node.create_subscription(JointState, "joint_states", states.append, 50)
    cmd_pub = ros_node.create_publisher(JointState, "lvs/joint_velocity_command", 10)
    proc = launch_node("hoap1_bridge", params={**TELEOP, "pybullet": {"clock": "realtime"}})   # nested: as a parameter file
    assert spin_until(ros_node, lambda: bool(states), 30.0), proc.log()
    before = np.array(states[-1].position)

    def nan_cmd():
        cmd_pub.publish(JointState(name=["j0_hip_yaw", "j1_hip_pitch", "j2_knee_pitch"],
                                   velocity=[float("nan"), 1.0, 1.0]))
        return False
    spin_until(ros_node, nan_cmd, 1.0, step=0.02)
    assert np.allclose(np.array(states[-1].position), before, atol=2e-3)
    assert proc.proc.poll() is None


def test_ros2_control_backend_maps_names_limits_and_times_out(ros_node, launch_node):
    """A stand-in for a real robot's ros2_control: it publishes its joint_states under its own
    joint names; the bridge must republish them under ours and send limited velocities to the
    forward command controller, in the ros2_control.joint_name_map order, and zeros after the timeout."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    robot_names = ["R_HIP_Y", "R_HIP_P", "R_KNEE", "R_HIP_R"]
    upper = load_robot("hoap1").joint("j1_hip_pitch").upper
    commands, ours = [], []
    ros_node.create_subscription(Float64MultiArray, "leg_velocity_controller/commands", commands.append, 50)
    ros_node.create_subscription(JointState, "joint_states", ours.append, 50)
    robot_pub = ros_node.create_publisher(JointState, "robot/joint_states", 10)
    cmd_pub = ros_node.create_publisher(JointState, "lvs/joint_velocity_command", 10)
    proc = launch_node("hoap1_bridge", params={**TELEOP, "backend": "ros2_control",
                                               "ros2_control.joint_name_map": robot_names})
    positions = [0.1, upper, 1.0, 0.2]      # j1 sits at its upper limit
    enable(ros_node, proc)

    def robot_and_command(vel):
        robot_pub.publish(JointState(name=robot_names, position=positions))
        cmd_pub.publish(JointState(name=["j0_hip_yaw", "j1_hip_pitch", "j2_knee_pitch"], velocity=vel))
        return bool(commands) and bool(ours)
    assert spin_until(ros_node, lambda: robot_and_command([0.3, 0.5, -0.2]), 30.0), proc.log()
    spin_until(ros_node, lambda: robot_and_command([0.3, 0.5, -0.2]) and False, 0.5)
    last = list(commands[-1].data)
    assert last == pytest.approx([0.3, 0.0, -0.2])      # j1 may not pass its limit
    names = list(ours[-1].name)
    assert set(names) >= {"j0_hip_yaw", "j1_hip_pitch", "j2_knee_pitch", "j3_hip_rotation"}
    assert ours[-1].position[names.index("j3_hip_rotation")] == pytest.approx(0.2)
    # no more commands: zeros once the timeout has passed
    def robot_only():
        robot_pub.publish(JointState(name=robot_names, position=positions))
        return False
    spin_until(ros_node, robot_only, 0.6)
    assert list(commands[-1].data) == [0.0, 0.0, 0.0]


def test_ros2_control_backend_sends_guarded_camera_commands_to_the_gaze_controller(ros_node, launch_node):
    """Active gaze on a real robot: lvs/gaze_command goes to ros2_control.gaze_controller under
    the robot's camera joint names' order, cut at the URDF's limits like the leg's (the right
    pan at its upper limit may not go further), and zeros after the timeout."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    robot_names = ["R_HIP_Y", "R_HIP_P", "R_KNEE", "R_HIP_R"]
    eye_names = ["EYE_L_PAN", "EYE_R_PAN", "EYE_TILT"]
    pan_upper = load_robot("hoap1").joint("right_camera_pan").upper
    commands = []
    ros_node.create_subscription(Float64MultiArray, "eye_velocity_controller/commands", commands.append, 50)
    robot_pub = ros_node.create_publisher(JointState, "robot/joint_states", 10)
    gaze_pub = ros_node.create_publisher(JointState, "lvs/gaze_command", 10)
    proc = launch_node("hoap1_bridge", params={**TELEOP, "backend": "ros2_control",
                                               "ros2_control.joint_name_map": robot_names,
                                               "ros2_control.gaze_controller": "eye_velocity_controller",
                                               "ros2_control.gaze_joint_name_map": eye_names})
    positions = [0.1, 0.5, 1.0, 0.2, 0.0, pan_upper, 0.4]
    enable(ros_node, proc)

    def robot_and_gaze(vel):
        robot_pub.publish(JointState(name=robot_names + eye_names, position=positions))
        gaze_pub.publish(JointState(name=["left_camera_pan", "right_camera_pan", "camera_tilt"], velocity=vel))
        return bool(commands) and any(commands[-1].data)
    assert spin_until(ros_node, lambda: robot_and_gaze([0.3, 0.5, -0.2]), 30.0), proc.log()
    assert list(commands[-1].data) == pytest.approx([0.3, 0.0, -0.2])   # the right pan held at its limit

    def robot_only():
        robot_pub.publish(JointState(name=robot_names + eye_names, position=positions))
        return False
    spin_until(ros_node, robot_only, 0.6)                                 # past command_timeout
    assert list(commands[-1].data) == [0.0, 0.0, 0.0]


def test_lockstep_advances_one_period_per_answered_frame_and_resets(ros_node, launch_node):
    """The test answers every frame the bridge publishes with a stamped command, as the graph
    does: simulated time (/clock and the stamps) advances exactly one period per frame, the
    joint integrates the command of frame n-1 over frame n, and ~/reset starts a new run
    with time still running forward. No wall-clock assumption: the bridge waits for us."""
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from lvs_interfaces.srv import Reset
    rate, v = 30.0, 0.3
    T_ns = int(round(1e9 / rate))
    states, clocks = [], []
    cmd_pub = ros_node.create_publisher(JointState, "lvs/joint_velocity_command", 10)
    answering = {"on": True}

    def on_state(msg):
        states.append(msg)
        if answering["on"]:
            cmd = JointState(name=["j0_hip_yaw", "j1_hip_pitch", "j2_knee_pitch"], velocity=[v, 0.0, 0.0])
            cmd.header.stamp = msg.header.stamp
            cmd_pub.publish(cmd)
    ros_node.create_subscription(JointState, "joint_states", on_state, 50)
    ros_node.create_subscription(Clock, "/clock", clocks.append, 50)
    reset = ros_node.create_client(Reset, "hoap1_bridge/reset")
    proc = launch_node("hoap1_bridge", params={**TELEOP, "pybullet.clock": "lockstep", "pybullet.frame_rate_hz": rate,
                                               "pybullet.real_time_factor": 0.0,
                                               "pybullet.lockstep_timeout": 30.0,
                                               "pybullet.start_positions": [0.0, 0.6, 1.4, 0.0]})
    assert spin_until(ros_node, lambda: len(states) >= 40, 120.0), proc.log()
    stamps = [s.header.stamp.sec * 10**9 + s.header.stamp.nanosec for s in states]
    first = stamps[0]
    assert all(b - a == T_ns for a, b in zip(stamps, stamps[1:40])), stamps[:40]

    def clock_ns():
        return clocks[-1].clock.sec * 10**9 + clocks[-1].clock.nanosec if clocks else -1
    # /clock and joint_states are separate topics: wait for the clock to catch up, not a race
    assert spin_until(ros_node, lambda: clock_ns() >= stamps[39], 30.0), (clock_ns(), stamps[39])
    j0 = [s.position[list(s.name).index("j0_hip_yaw")] for s in states]
    # after the first answered frames the joint moves v * T per frame
    steps = np.diff(j0[5:39])
    assert np.allclose(steps, v * T_ns * 1e-9, rtol=0.05), steps
    # a reset puts the leg back and time runs on
    answering["on"] = False
    future = reset.call_async(Reset.Request())
    assert spin_until(ros_node, future.done, 30.0) and future.result().success, proc.log()
    n = len(states)
    assert spin_until(ros_node, lambda: len(states) > n, 30.0)
    after = states[n]
    assert after.header.stamp.sec * 10**9 + after.header.stamp.nanosec > stamps[-1]
    assert after.position[list(after.name).index("j0_hip_yaw")] == pytest.approx(0.0, abs=1e-6)
    assert first >= 0


def test_lockstep_waits_for_the_gaze_command_and_guards_the_cameras(ros_node, launch_node):
    """Active gaze: with pybullet.lockstep_await_gaze the bridge steps only once the camera
    command answering the awaited frame came too (while only the leg is answered, no frame comes
    for far less than its lockstep_timeout: the wait is the bridge's, not a race of ours); the
    cameras then move by the commanded velocity, scaled as a whole to the URDF's velocity
    limits, and stop short of their position limits. Frames published before this test's
    subscription matched are not needed: the answers go to the stamps it sees."""
    from sensor_msgs.msg import JointState
    robot = load_robot("hoap1")
    rate = 30.0
    T = 1.0 / rate
    T_ns = int(round(1e9 / rate))
    cameras = ["left_camera_pan", "right_camera_pan", "camera_tilt"]
    states = []
    cmd_pub = ros_node.create_publisher(JointState, "lvs/joint_velocity_command", 10)
    gaze_pub = ros_node.create_publisher(JointState, "lvs/gaze_command", 10)
    gaze = {"on": False, "u": [1.0, 0.0, -5.0]}      # tilt at 5 rad/s: 2.5 x its URDF limit

    def answer(stamp_ns, leg=True):
        stamp = common.stamp_from_ns(stamp_ns)
        if leg:
            cmd = JointState(name=["j0_hip_yaw", "j1_hip_pitch", "j2_knee_pitch"], velocity=[0.0, 0.0, 0.0])
            cmd.header.stamp = stamp
            cmd_pub.publish(cmd)
        if gaze["on"]:
            g = JointState(name=cameras, velocity=gaze["u"])
            g.header.stamp = stamp
            gaze_pub.publish(g)

    def on_state(msg):
        states.append(msg)
        answer(common.stamp_to_ns(msg.header.stamp))
    ros_node.create_subscription(JointState, "lvs/sim/joint_states", on_state, 50)
    proc = launch_node("hoap1_bridge", params={**TELEOP, "pybullet.clock": "lockstep", "pybullet.frame_rate_hz": rate,
                                               "pybullet.real_time_factor": 0.0,
                                               "pybullet.lockstep_timeout": 20.0,
                                               "pybullet.lockstep_await_gaze": True})
    assert spin_until(ros_node, lambda: bool(states), 60.0), proc.log()
    spin_until(ros_node, lambda: False, 2.0)         # frame 1 needs no answer: let it come
    n = len(states)
    spin_until(ros_node, lambda: False, 2.0)
    assert len(states) == n, "stepped without the gaze command"
    gaze["on"] = True
    newest = common.stamp_to_ns(states[-1].header.stamp)
    for stamp in (newest - T_ns, newest):             # the awaited frame's answer, late, and this one's
        answer(stamp, leg=False)
    assert spin_until(ros_node, lambda: len(states) >= n + 60, 120.0), proc.log()
    run = states[n:]

    def q(msg, name):
        return msg.position[list(msg.name).index(name)]
    # scaled as a whole to the tilt's limit: (1, 0, -5) * 2/5 = (0.4, 0, -2) rad/s
    scale = robot.joint("camera_tilt").velocity / 5.0
    pan = [q(s, "left_camera_pan") for s in run]
    tilt = [q(s, "camera_tilt") for s in run]
    assert np.allclose(np.diff(pan[3:11]), 1.0 * scale * T, rtol=0.1), np.diff(pan[3:11])
    assert all(abs(q(s, "right_camera_pan") - q(run[0], "right_camera_pan")) < 1e-3 for s in run)
    lower = robot.joint("camera_tilt").lower
    assert min(tilt) >= lower - 1e-3                                  # stopped at its limit, margin kept
    assert tilt[-1] == pytest.approx(lower + 0.02, abs=0.01)          # joint_limit_margin 0.02 rad
    assert proc.running()


def test_ros2_control_starts_disarmed_and_sends_nothing_until_enabled(ros_node, launch_node):
    """Launching never moves a real leg: with robot joint_states and commands coming, the
    bridge sends the controller nothing and says "disarmed" on /diagnostics and lvs/bridge_hold
    (DISARMED, latched) until ~/enable (data: true); then the guarded command goes out and the
    hold is NONE; data: false stops the sending again and says DISARMED."""
    from diagnostic_msgs.msg import DiagnosticArray
    from lvs_interfaces.msg import BridgeHold
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    robot_names = ["R_HIP_Y", "R_HIP_P", "R_KNEE", "R_HIP_R"]
    commands, diags = [], []
    ros_node.create_subscription(Float64MultiArray, "leg_velocity_controller/commands", commands.append, 50)
    ros_node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 50)
    holds = []
    ros_node.create_subscription(BridgeHold, common.BRIDGE_HOLD, holds.append, common.LATCHED_QOS)
    robot_pub = ros_node.create_publisher(JointState, "robot/joint_states", 10)
    cmd_pub = ros_node.create_publisher(JointState, "lvs/joint_velocity_command", 10)
    proc = launch_node("hoap1_bridge", params={**TELEOP, "backend": "ros2_control",
                                               "ros2_control.joint_name_map": robot_names})

    def feed():
        robot_pub.publish(JointState(name=robot_names, position=[0.1, 0.5, 1.0, 0.2]))
        cmd_pub.publish(JointState(name=["j0_hip_yaw", "j1_hip_pitch", "j2_knee_pitch"], velocity=[0.3, 0.0, 0.0]))
        return False

    def bridge_says(word):
        return any(s.name.startswith("hoap1_bridge") and word in s.message for d in diags for s in d.status)
    assert spin_until(ros_node, lambda: feed() or bridge_says("disarmed"), 30.0), proc.log()
    spin_until(ros_node, feed, 1.5)
    assert commands == [], "sent to the robot while disarmed"
    assert holds and holds[-1].reason == BridgeHold.DISARMED and "~/enable" in holds[-1].detail, holds
    assert enable(ros_node, proc).message == "armed"
    assert spin_until(ros_node, lambda: feed() or (bool(commands) and commands[-1].data[0] > 0), 10.0), proc.log()
    assert list(commands[-1].data) == pytest.approx([0.3, 0.0, 0.0])
    assert spin_until(ros_node, lambda: holds[-1].reason == BridgeHold.NONE, 5.0), holds
    assert holds[-1].detail == ""
    enable(ros_node, proc, data=False)
    spin_until(ros_node, feed, 0.3)
    n = len(commands)
    spin_until(ros_node, feed, 1.0)
    assert len(commands) == n, "sent to the robot after it was disarmed"
    assert holds[-1].reason == BridgeHold.DISARMED, holds
