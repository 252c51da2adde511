"""active_gaze alone, over its topics: CameraInfo, joint states and features in, one camera
command per feature message out (its stamp), hand-computed; bad, stale or missing inputs and
`active` false answer with zeros."""
import math

import pytest

from ros_helpers import spin_until

F, CX, CY = 250.0, 159.5, 119.5
CAMERAS = ["left_camera_pan", "right_camera_pan", "camera_tilt"]


class Rig:
    def __init__(self, node):
        from sensor_msgs.msg import CameraInfo, JointState
        from lvs_interfaces.msg import StereoFeatures
        self.node = node
        self.pub = {"left": node.create_publisher(CameraInfo, "stereo/left/camera_info", 10),
                    "right": node.create_publisher(CameraInfo, "stereo/right/camera_info", 10),
                    "js": node.create_publisher(JointState, "joint_states", 10),
                    "f": node.create_publisher(StereoFeatures, "lvs/features", 10)}
        self.commands = {}
        node.create_subscription(JointState, "lvs/gaze_command",
                                 lambda m: self.commands.__setitem__((m.header.stamp.sec, m.header.stamp.nanosec), m), 10)

    def stamp(self, ago=0.0):
        from rclpy.duration import Duration
        return (self.node.get_clock().now() - Duration(nanoseconds=int(ago * 1e9))).to_msg()

    def inputs(self, angles=(0.05, -0.03, 0.9), joints_ago=0.0):
        from sensor_msgs.msg import CameraInfo, JointState
        for side in ("left", "right"):
            m = CameraInfo(width=320, height=240, k=[F, 0.0, CX, 0.0, F, CY, 0.0, 0.0, 1.0])
            m.header.stamp = self.stamp()
            self.pub[side].publish(m)
        js = JointState(name=CAMERAS + ["j3_hip_rotation"], position=[*angles, 0.0])
        js.header.stamp = self.stamp(joints_ago)
        self.pub["js"].publish(js)

    def answer(self, tip, target, tip_found=(True, True), target_found=(True, True), **inputs):
        """Publish inputs and a feature message each tick until 3 have been answered (the first
        may come before the node had every input); the command answering the newest of them."""
        from lvs_interfaces.msg import StereoFeatures
        f = StereoFeatures(tip=list(tip), tip_found=list(tip_found),
                           tip_area=[30.0 if x else 0.0 for x in tip_found],
                           target=list(target), target_found=list(target_found),
                           target_area=[30.0 if x else 0.0 for x in target_found])
        sent = []

        def tick():
            self.inputs(**inputs)
            f.header.stamp = self.stamp()
            sent.append((f.header.stamp.sec, f.header.stamp.nanosec))
            self.pub["f"].publish(f)
            return sum(s in self.commands for s in sent) >= 3

        assert spin_until(self.node, tick, 30.0, step=0.05)
        return [self.commands[s] for s in sent if s in self.commands][-1]


CENTRE = (CX, CX, CY, CY)


@pytest.fixture
def rig(ros_node, launch_node):
    """The node, once it has shown that every input reached it (a command that moves: DDS
    matches the four subscriptions in no set order)."""
    proc = launch_node("active_gaze")
    r = Rig(ros_node)
    r.proc = proc
    assert spin_until(ros_node, lambda: any(r.answer((CX + 40, CX + 40, CY, CY), CENTRE).velocity), 30.0), proc.log()
    return r


def test_hand_computed_commands(rig):
    # tip 40 px right of the centre in both images, target at the centres: the goal is half
    # of the tip's direction, atan(40/250)/2 rad, to the right: both pans at gain 4 x that
    m = rig.answer((CX + 40, CX + 40, CY, CY), CENTRE)
    assert list(m.name) == CAMERAS
    pan = 4.0 * math.atan2(40, F) / 2
    assert list(m.velocity) == pytest.approx([pan, pan, 0.0], abs=1e-9)
    # tip 40 px below the centres: the eyes turn down by gain x atan(40/250)/2; hoap1's tilt
    # joint turns them down for positive angles (axis +y), so its velocity is positive
    m = rig.answer((CX, CX, CY + 40, CY + 40), CENTRE)
    assert list(m.velocity) == pytest.approx([0.0, 0.0, pan], abs=1e-9)
    # far off: the vector is scaled to max_velocity (1 rad/s) as a whole
    m = rig.answer((CX + 150, CX + 150, CY + 100, CY + 100), (CX + 150, CX + 150, CY + 100, CY + 100))
    assert max(abs(v) for v in m.velocity) == pytest.approx(1.0)
    assert m.velocity[0] == pytest.approx(m.velocity[1])


def test_a_point_in_one_image_turns_the_other_camera_toward_it(rig):
    """The target seen in the left image only, 100 px right of the centre; the tip at the
    centres (the eyes fixate it). The target's vergence is guessed as the tip's, so its
    direction is theta_f + atan(100/250), and the goal halfway: both pans at gain 4 x
    atan(0.4)/2, the right camera turning toward where the target must be."""
    nan = float("nan")
    m = rig.answer(CENTRE, (CX + 100, nan, CY, nan), target_found=(True, False))
    pan = 4.0 * math.atan2(100, F) / 2
    assert list(m.velocity) == pytest.approx([pan, pan, 0.0], abs=1e-9)
    # and seen in the right image only, 100 px left of its centre: the same the other way
    m = rig.answer(CENTRE, (nan, CX - 100, nan, CY), target_found=(False, True))
    assert list(m.velocity) == pytest.approx([-pan, -pan, 0.0], abs=1e-9)


def test_bad_stale_or_missing_inputs_and_inactive_answer_zeros(rig, ros_node):
    from rclpy.parameter import Parameter
    nan = float("nan")
    moving = rig.answer((CX + 40, CX + 40, CY, CY), CENTRE)
    assert any(moving.velocity)
    # a found point with NaN coordinates: the message is refused, the eyes hold
    assert not any(rig.answer((nan, CX, CY, CY), CENTRE).velocity)
    # nothing seen
    assert not any(rig.answer((nan,) * 4, (nan,) * 4, tip_found=(False, False),
                              target_found=(False, False)).velocity)
    # camera angles older than max_input_age (1 s): only old joint states come for 1.5 s, the
    # newest good angles age past it
    spin_until(ros_node, lambda: False, 1.5)
    assert not any(rig.answer((CX + 40, CX + 40, CY, CY), CENTRE, joints_ago=3.0).velocity)
    # `active` false at run time
    from rcl_interfaces.srv import SetParameters
    client = ros_node.create_client(SetParameters, "/active_gaze/set_parameters")
    assert spin_until(ros_node, client.service_is_ready, 20.0)
    future = client.call_async(SetParameters.Request(parameters=[Parameter("active", value=False).to_parameter_msg()]))
    assert spin_until(ros_node, future.done, 20.0) and future.result().results[0].successful
    assert not any(rig.answer((CX + 40, CX + 40, CY, CY), CENTRE).velocity)
    assert rig.proc.running()
