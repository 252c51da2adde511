"""binocular_space's reasons over the topics: when it cannot turn a frame into V (a rejected
CameraInfo, a rejected joint state, rejected features, camera angles too old) it publishes the
points invalid, and lvs_controller halts with binocular_space's reason in ServoStatus."""
import math

import pytest

from ros_helpers import spin_until

PERIOD_NS = 33_333_333                      # the inputs' frame period [ns]
TIP = [169.5, 149.5, 129.5, 139.5]          # (u_L, u_R, v_L, v_R) [px]
K = [250.0, 0.0, 159.5, 0.0, 250.0, 119.5, 0.0, 0.0, 1.0]
JOINTS = ["left_camera_pan", "right_camera_pan", "camera_tilt", "j3_hip_rotation"]


class Inputs:
    """binocular_space's inputs at a camera's pace, each message editable between frames; the
    ServoStatus messages that came."""

    def __init__(self, node):
        from sensor_msgs.msg import CameraInfo, JointState
        from lvs_interfaces.msg import ServoStatus, StereoFeatures
        self.node = node
        self.pubs = [(node.create_publisher(CameraInfo, f"stereo/{side}/camera_info", 10), side)
                     for side in ("left", "right")]
        self.joints_pub = node.create_publisher(JointState, "joint_states", 10)
        self.features_pub = node.create_publisher(StereoFeatures, "lvs/features", 10)
        self.info = {side: CameraInfo(width=320, height=240, k=list(K)) for side in ("left", "right")}
        self.joints = JointState(name=JOINTS, position=[0.05, -0.03, 0.9, 0.0])
        self.joints_age = 0.0        # [s] the joint state's stamp before the frame's
        self.features = StereoFeatures(tip=TIP, tip_found=[True, True], tip_area=[30.0, 30.0],
                                       tip_confidence=[1.0, 1.0], target=[159.5, 159.5, 119.5, 119.5],
                                       target_found=[True, True], target_area=[9.0, 9.0],
                                       target_confidence=[1.0, 1.0])
        self.status = []
        node.create_subscription(ServoStatus, "lvs/servo_status", self.status.append, 50)
        self.last_ns = -PERIOD_NS

    def tick(self):
        from rclpy.duration import Duration
        now = self.node.get_clock().now()
        if now.nanoseconds - self.last_ns < PERIOD_NS:
            return
        self.last_ns = now.nanoseconds
        for pub, side in self.pubs:
            self.info[side].header.stamp = now.to_msg()
            pub.publish(self.info[side])
        self.joints.header.stamp = (now - Duration(nanoseconds=round(self.joints_age * 1e9))).to_msg()
        self.joints_pub.publish(self.joints)
        self.features.header.stamp = now.to_msg()
        self.features_pub.publish(self.features)

    def until(self, accept, timeout=30.0):
        """Frames until a ServoStatus satisfies accept; that status."""
        self.status.clear()
        ok = spin_until(self.node, lambda: (self.tick() or True) and any(accept(s) for s in self.status),
                        timeout, step=0.01)
        assert ok, sorted({(s.state_name, s.detail) for s in self.status})
        return next(s for s in self.status if accept(s))


def servoing(s):
    return s.state_name in ("RUNNING", "CONVERGED")


@pytest.mark.parametrize("fault,why", [
    (lambda i: i.info["right"].k.__setitem__(0, 0.0), "right CameraInfo rejected: "),
    (lambda i: i.joints.position.__setitem__(0, math.nan),
     "joint_states rejected: position of left_camera_pan is not finite"),
    (lambda i: setattr(i, "joints_age", 0.8), "camera joint angles are "),
    (lambda i: setattr(i.features, "tip_area", [-1.0, 30.0]), "features rejected: "),
])
def test_the_controller_halts_with_binocular_spaces_reason(ros_node, launch_node, fault, why):
    inputs = Inputs(ros_node)
    procs = [launch_node("binocular_space", params={"max_input_age": 0.5}), launch_node("lvs_controller")]
    inputs.until(servoing, 60.0)
    fault(inputs)
    # (old camera angles come with an old j3: the controller's own stale rule may halt first)
    halt = inputs.until(lambda s: s.state_name == "HALTED_FEATURE_LOST")
    assert list(halt.command) == [0.0, 0.0, 0.0]
    assert halt.detail.startswith("tip and target lost: binocular_space: ") and why in halt.detail, halt.detail
    for p in procs:
        assert p.proc.poll() is None, p.log()
