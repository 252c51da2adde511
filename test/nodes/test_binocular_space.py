"""binocular_space alone: synthetic features, CameraInfo and joint states in, V out; malformed
inputs of every kind over the topics: the node survives, says so, and flags the points invalid."""
import math
import re

import pytest

from ros_helpers import spin_until


def publish_inputs(node, features, fx=250.0, cx=159.5, cy=119.5, angles=(0.05, -0.03, 0.9), d=(), model="plumb_bob"):
    from sensor_msgs.msg import CameraInfo, JointState
    from lvs_interfaces.msg import StereoFeatures
    pubs = {
        "info_l": node.create_publisher(CameraInfo, "stereo/left/camera_info", 10),
        "info_r": node.create_publisher(CameraInfo, "stereo/right/camera_info", 10),
        "js": node.create_publisher(JointState, "joint_states", 10),
        "f": node.create_publisher(StereoFeatures, "lvs/features", 10),
    }
    info = CameraInfo(width=320, height=240, k=[fx, 0.0, cx, 0.0, fx, cy, 0.0, 0.0, 1.0],
                      distortion_model=model if d else "", d=list(d))
    js = JointState(name=["left_camera_pan", "right_camera_pan", "camera_tilt", "j3_hip_rotation"],
                    position=[*angles, 0.0])

    def tick():
        for m in (info, js, features):
            m.header.stamp = node.get_clock().now().to_msg()
        pubs["info_l"].publish(info)
        pubs["info_r"].publish(info)
        pubs["js"].publish(js)
        pubs["f"].publish(features)
    return tick


def run(node, launch_node, features, params=None, **kw):
    from lvs_interfaces.msg import BinocularState
    got = []
    node.create_subscription(BinocularState, "lvs/binocular", got.append, 10)
    proc = launch_node("binocular_space", params=params)
    tick = publish_inputs(node, features, **kw)
    ok = spin_until(node, lambda: (tick() or True) and len(got) >= 2, 30.0, step=0.05)
    assert ok, proc.log()
    return got[-1]


def test_hand_computed_V(ros_node, launch_node):
    from lvs_interfaces.msg import StereoFeatures
    # tip: u_L = 169.5, u_R = 149.5, v_L = 129.5, v_R = 139.5 -> X = (10, -10), Y = (10, 20) px
    f = StereoFeatures(tip=[169.5, 149.5, 129.5, 139.5], tip_found=[True, True], tip_area=[30.0, 30.0],
                       target=[159.5, 159.5, 119.5, 119.5], target_found=[True, True], target_area=[9.0, 9.0])
    msg = run(ros_node, launch_node, f)
    # hoap1's camera_tilt turns about +y: a joint position of 0.9 rad tilts the eyes down,
    # alpha_D = -0.9 (delta positive upward, eq. 1); image Y grows downward, so eq. 2's
    # vertical term is -(Y_L + Y_R) / 2f.
    # gamma = (0.05 + 0.03) + 20/250, theta = 0.01 + 0, delta = -0.9 - 30/500
    assert list(msg.tip) == pytest.approx([0.08 + 0.08, 0.01, -0.9 - 0.06], abs=1e-12)
    assert list(msg.target) == pytest.approx([0.08, 0.01, -0.9], abs=1e-12)
    assert list(msg.camera_angles) == pytest.approx([0.05, -0.03, -0.9])
    assert msg.tip_valid and msg.target_valid


def test_zero_distortion_gives_exactly_the_pinhole_V(ros_node, launch_node):
    """D = 0 reported (plumb_bob, five zeros): the same V, to the bit, as no D at all."""
    from lvs_interfaces.msg import StereoFeatures
    f = StereoFeatures(tip=[169.5, 149.5, 129.5, 139.5], tip_found=[True, True], tip_area=[30.0, 30.0],
                       target=[12.25, 300.5, 20.75, 230.0], target_found=[True, True], target_area=[9.0, 9.0])
    msg = run(ros_node, launch_node, f, d=[0.0] * 5)
    from lvs_ros.core.binocular import binocular_from_image, image_vector
    for name in ("tip", "target"):
        uv = getattr(f, name)
        expected = binocular_from_image((0.05, -0.03, -0.9), *image_vector(*uv, 159.5, 159.5, 119.5, 119.5), f=250.0,
                                        f_y=250.0)
        assert list(getattr(msg, name)) == expected.tolist()


@pytest.mark.parametrize("model, d", [("plumb_bob", (-0.25, 0.05, 0.001, -0.002, 0.0)),
                                      ("equidistant", (-0.02, 0.004, -0.0015, 0.0002))])     # a fisheye
def test_distorted_points_are_undistorted_before_eq2(ros_node, launch_node, model, d):
    import numpy as np
    from lvs_interfaces.msg import StereoFeatures
    from lvs_ros.core.binocular import binocular_from_image, image_vector
    from lvs_ros.core.calibration import undistort_points
    from lvs_ros.core.camera import Intrinsics
    f = StereoFeatures(tip=[20.5, 300.0, 15.0, 220.0], tip_found=[True, True], tip_area=[30.0, 30.0],
                       target=[159.5, 159.5, 119.5, 119.5], target_found=[True, True], target_area=[9.0, 9.0])
    msg = run(ros_node, launch_node, f, d=d, model=model)
    K = Intrinsics.from_k(320, 240, [250.0, 0.0, 159.5, 0.0, 250.0, 119.5, 0.0, 0.0, 1.0], d, model)
    (ul, vl), (ur, vr) = undistort_points([[20.5, 15.0], [300.0, 220.0]], K)
    expected = binocular_from_image((0.05, -0.03, -0.9), *image_vector(ul, ur, vl, vr, 159.5, 159.5, 119.5, 119.5),
                                    f=250.0)
    pinhole = binocular_from_image((0.05, -0.03, -0.9), *image_vector(20.5, 300.0, 15.0, 220.0, 159.5, 159.5,
                                                                      119.5, 119.5), f=250.0)
    assert list(msg.tip) == pytest.approx(expected.tolist(), abs=1e-9)
    assert np.abs(expected - pinhole).max() > 0.02          # the corners move: it matters
    assert list(msg.target) == pytest.approx([0.08, 0.01, -0.9], abs=1e-12)   # the centre does not


def test_camera_bias_and_lost_target(ros_node, launch_node):
    from lvs_interfaces.msg import StereoFeatures
    nan = float("nan")
    f = StereoFeatures(tip=[159.5, 159.5, 119.5, 119.5], tip_found=[True, True], tip_area=[30.0, 30.0],
                       target=[nan, 159.5, nan, 119.5], target_found=[False, True], target_area=[0.0, 9.0])
    msg = run(ros_node, launch_node, f, params={"camera_angle_bias": [0.01, 0.0, -0.02]})
    assert list(msg.tip) == pytest.approx([0.09, 0.015, -0.92], abs=1e-12)
    assert list(msg.camera_angles) == pytest.approx([0.06, -0.03, -0.92])
    assert not msg.target_valid and all(math.isnan(v) for v in msg.target)


def test_the_trackers_confidence_passes_on_as_the_smaller_of_the_two_images(ros_node, launch_node):
    from lvs_interfaces.msg import StereoFeatures
    nan = float("nan")
    f = StereoFeatures(tip=[169.5, 149.5, 129.5, 139.5], tip_found=[True, True], tip_area=[30.0, 30.0],
                       tip_confidence=[0.25, 1.0], tip_detail="a rival nearby",
                       target=[nan, 159.5, nan, 119.5], target_found=[False, True], target_area=[0.0, 9.0],
                       target_confidence=[0.0, 0.5], target_detail="a ring in the right image only")
    msg = run(ros_node, launch_node, f)
    assert msg.tip_valid and msg.tip_confidence == 0.25 and msg.tip_detail == "a rival nearby"
    # a point that is not valid has no confidence, whatever one image says
    assert not msg.target_valid and msg.target_confidence == 0.0
    assert msg.target_detail == "a ring in the right image only"


# ---------- malformed inputs over the topics ----------

GOOD_TIP = [169.5, 149.5, 129.5, 139.5]


class Rig:
    """The test's publishers of binocular_space's inputs and its received states by stamp."""

    def __init__(self, node):
        from sensor_msgs.msg import CameraInfo, JointState
        from lvs_interfaces.msg import BinocularState, StereoFeatures
        self.node = node
        self.pub = {
            "left": node.create_publisher(CameraInfo, "stereo/left/camera_info", 10),
            "right": node.create_publisher(CameraInfo, "stereo/right/camera_info", 10),
            "js": node.create_publisher(JointState, "joint_states", 10),
            "f": node.create_publisher(StereoFeatures, "lvs/features", 10),
        }
        self.states = {}
        node.create_subscription(BinocularState, "lvs/binocular",
                                 lambda m: self.states.__setitem__(self.key(m.header.stamp), m), 10)

    @staticmethod
    def key(stamp):
        return (stamp.sec, stamp.nanosec)

    def stamp(self, ahead=0.0):
        from rclpy.duration import Duration
        return (self.node.get_clock().now() + Duration(nanoseconds=int(ahead * 1e9))).to_msg()

    def info(self, side="left", **kw):
        from sensor_msgs.msg import CameraInfo
        base = dict(width=320, height=240, k=[250.0, 0.0, 159.5, 0.0, 250.0, 119.5, 0.0, 0.0, 1.0])
        base.update(kw)
        m = CameraInfo(**base)
        m.header.stamp = self.stamp()
        self.pub[side].publish(m)

    def joints(self, **kw):
        from sensor_msgs.msg import JointState
        base = dict(name=["left_camera_pan", "right_camera_pan", "camera_tilt", "j3_hip_rotation"],
                    position=[0.05, -0.03, 0.9, 0.0])
        base.update(kw)
        m = JointState(**base)
        m.header.stamp = self.stamp()
        self.pub["js"].publish(m)

    def features(self, ahead=0.0, stamp=None, **kw):
        from lvs_interfaces.msg import StereoFeatures
        base = dict(tip=GOOD_TIP, tip_found=[True, True], tip_area=[30.0, 30.0],
                    target=[159.5, 159.5, 119.5, 119.5], target_found=[True, True], target_area=[9.0, 9.0])
        base.update(kw)
        m = StereoFeatures(**base)
        m.header.stamp = stamp if stamp is not None else self.stamp(ahead)
        self.pub["f"].publish(m)
        return self.key(m.header.stamp)

    def answer(self, send, timeout=10.0):
        """Call send() (which publishes and returns a features key) until a state answers one
        of the keys it returned; that state."""
        keys = []

        def done():
            keys.append(send())
            return any(k in self.states for k in keys)
        assert spin_until(self.node, done, timeout, step=0.05), "no BinocularState came"
        return next(self.states[k] for k in keys if k in self.states)

    def answer_where(self, send, accept, timeout=10.0):
        """Call send() until a state answering one of its keys satisfies accept(state); that
        state. For inputs on different topics (CameraInfo, joint_states, features), which DDS
        does not order among each other: the node must come to the answer, not at once."""
        keys, seen = [], []

        def done():
            keys.append(send())
            seen[:] = [self.states[k] for k in keys if k in self.states]
            return any(accept(m) for m in seen)
        assert spin_until(self.node, done, timeout, step=0.05), \
            f"no accepted BinocularState in {timeout} s ({len(seen)} answers, last {seen[-1] if seen else None})"
        return next(m for m in seen if accept(m))

    def good(self):
        """Good inputs on every topic until the node answers with valid points (a bad message
        sent before may still be on its way on another topic); that state."""
        def send():
            self.info("left")
            self.info("right")
            self.joints()
            return self.features()
        return self.answer_where(send, valid)


def invalid(msg):
    return (not msg.tip_valid and not msg.target_valid
            and all(math.isnan(x) for x in list(msg.tip) + list(msg.target)))


def valid(msg):
    return msg.tip_valid and msg.target_valid and list(msg.tip) == pytest.approx([0.16, 0.01, -0.96], abs=1e-12)


@pytest.fixture
def rig(ros_node, launch_node):
    proc = launch_node("binocular_space", params={"max_input_age": 0.5})
    r = Rig(ros_node)
    r.proc = proc
    assert valid(r.good()), proc.log()
    yield r
    assert r.proc.proc.poll() is None, "binocular_space died:\n" + r.proc.log()


@pytest.mark.parametrize("bad_joints", [
    dict(position=[]),                                   # names but no positions
    dict(position=[0.05, -0.03]),                        # shorter than the names
    dict(position=[0.05, -0.03, 0.9, 0.0, 1.0]),         # longer than the names
    dict(position=[float("nan"), -0.03, 0.9, 0.0]),
    dict(position=[0.05, float("inf"), 0.9, 0.0]),
    dict(name=["left_camera_pan", "right_camera_pan", "j3_hip_rotation"], position=[0.0, 0.0, 0.0]),
    dict(name=["left_camera_pan", "left_camera_pan", "camera_tilt", "right_camera_pan"]),
    dict(velocity=[0.0]),                                # a velocity array of the wrong length
])
def test_bad_joint_states_make_the_points_invalid_until_good_ones_come(rig, bad_joints):
    def send():
        rig.joints(**bad_joints)
        return rig.features()
    msg = rig.answer_where(lambda: (spin_until(rig.node, lambda: False, 0.05) or True) and send(), invalid)
    assert invalid(msg) and len(msg.camera_angles) == 3
    assert valid(rig.good())
    assert "joint_states: message rejected" in rig.proc.log()


@pytest.mark.parametrize("bad_features", [
    dict(tip=[float("nan"), 149.5, 129.5, 139.5]),
    dict(target=[159.5, float("inf"), 119.5, 119.5]),
    dict(tip=[400.0, 149.5, 129.5, 139.5]),              # outside the 320 x 240 image
    dict(tip=[169.5, 149.5, -50.0, 139.5]),
    dict(tip_area=[-1.0, 30.0]),
    dict(target_area=[0.0, 9.0]),                        # found with no area
    dict(target_area=[float("nan"), 9.0]),
])
def test_bad_features_are_answered_with_invalid_points(rig, bad_features):
    msg = rig.answer(lambda: (rig.joints() or True) and rig.features(**bad_features))
    assert invalid(msg)
    assert valid(rig.good())
    assert "lvs/features: message rejected" in rig.proc.log()


@pytest.mark.parametrize("bad_info", [
    dict(k=[0.0, 0.0, 159.5, 0.0, 250.0, 119.5, 0.0, 0.0, 1.0]),          # fx = 0
    dict(k=[250.0, 0.0, 159.5, 0.0, float("nan"), 119.5, 0.0, 0.0, 1.0]),
    dict(k=[0.0] * 9),                                                    # never filled in
    dict(width=0, height=0),
    dict(k=[250.0, 0.0, 900.0, 0.0, 250.0, 119.5, 0.0, 0.0, 1.0]),        # principal point outside
    dict(d=[0.1, float("nan"), 0.0, 0.0, 0.0]),
])
def test_a_bad_camera_info_makes_the_points_invalid_until_a_good_one(rig, bad_info):
    msg = rig.answer_where(lambda: (rig.info("right", **bad_info) or rig.joints() or True) and rig.features(),
                           invalid)
    assert invalid(msg)
    assert valid(rig.good())
    assert "stereo/right/camera_info: message rejected" in rig.proc.log()


def test_features_with_bad_stamps_are_dropped(ros_node, launch_node):
    from builtin_interfaces.msg import Time
    # max_input_age 3 s, not the fixture's 0.5: a good message must not age out while the node
    # logs the rejections before it (a stall of the machine is not what this test is about)
    rig = Rig(ros_node)
    rig.proc = launch_node("binocular_space", params={"max_input_age": 3.0})
    assert valid(rig.good()), rig.proc.log()
    future = rig.features(ahead=30.0)                    # 30 s ahead
    old = rig.features(ahead=-5.0)                       # older than max_input_age
    first = rig.features()
    out_of_order = rig.features(ahead=-0.2)              # older than the one before it
    # the same stamp again, with the tip lost: were it taken, the state of `first` would change
    rig.features(stamp=Time(sec=first[0], nanosec=first[1]), tip_found=[False, False])
    assert valid(rig.good())                             # every message before was processed
    for key in (future, old, out_of_order):
        assert key not in rig.states
    assert valid(rig.states[first])
    # one warning per topic per 5 s: the first rejection is the one said, the rest counted
    # 30 s less the delivery delay, printed to the millisecond: 30.000 when it was under 0.5 ms
    assert re.search(r"lvs/features: message rejected \(1 so far\): stamp is (29\.9\d\d|30\.000) s in the "
                     r"future", rig.proc.log()), rig.proc.log()


def test_stale_camera_angles_make_the_points_invalid(rig):
    import time
    time.sleep(0.7)                                      # no joint_states for longer than 0.5 s
    msg = rig.answer(rig.features)
    assert invalid(msg)
    assert "camera joint angles are" in rig.proc.log()
    assert valid(rig.good())


def test_before_any_good_input_nothing_is_published(ros_node, launch_node):
    proc = launch_node("binocular_space")
    r = Rig(ros_node)
    keys = []

    def send():
        r.info("left", k=[0.0] * 9)                      # bad, so never ready
        r.info("right")
        r.joints(position=[])
        keys.append(r.features(tip=[float("nan")] * 4))
        log = proc.log()
        return "waiting for good inputs" in log and all(
            f"{t}: message rejected" in log for t in ("stereo/left/camera_info", "joint_states", "lvs/features"))
    assert spin_until(ros_node, send, 30.0, step=0.1), proc.log()
    assert not r.states and proc.proc.poll() is None


def test_features_are_paired_with_the_camera_angles_of_their_image(rig):
    """Active gaze moves the eyes between frames: a feature message gets the angles of the
    newest joint state stamped at or before its image, not those of a newer one. No race:
    each stage waits until the node shows it has the joint state (its answers), and the
    feature stamps only grow."""
    from rclpy.duration import Duration
    from sensor_msgs.msg import JointState
    names = ["left_camera_pan", "right_camera_pan", "camera_tilt", "j3_hip_rotation"]
    clock = rig.node.get_clock()

    def joints(stamp, pans):
        m = JointState(name=names, position=[*pans, 0.9, 0.0])
        m.header.stamp = stamp.to_msg()
        rig.pub["js"].publish(m)

    def ms(t, k):
        return t + Duration(nanoseconds=int(k * 1e6))
    spin_until(rig.node, lambda: False, 0.6)             # every stamp below newer than the rig's
    t_b = clock.now()
    joints(t_b, (0.05, -0.03))                           # B: the eyes at (0.05, -0.03)
    k = iter(range(1, 10**6))
    msg = rig.answer_where(lambda: rig.features(stamp=ms(t_b, next(k) * 0.01).to_msg()),
                           lambda m: m.tip_valid, timeout=10.0)
    assert list(msg.camera_angles) == pytest.approx([0.05, -0.03, -0.9])
    t = clock.now()
    t_c = ms(t, 90)
    joints(t_c, (0.25, 0.17))                            # C, 90 ms ahead: the eyes turned 0.2 rad
    between = iter(range(1, 80))
    answers = []

    def before_c():
        key = rig.features(stamp=ms(t, next(between)).to_msg())
        if key in rig.states:
            answers.append(rig.states[key])
        return key
    # features stamped between B and C while C arrives: all answered with B's angles
    for _ in range(40):
        before_c()
        spin_until(rig.node, lambda: False, 0.02)
    answers += [rig.states[key] for key in list(rig.states) if key > rig.key(ms(t, 0).to_msg())
                and key < rig.key(t_c.to_msg())]
    assert answers and all(list(m.camera_angles) == pytest.approx([0.05, -0.03, -0.9]) for m in answers)
    # at or after C's stamp: C's angles
    after = iter(range(0, 10**6))

    def at_or_after_c():
        stamp = ms(t_c, next(after) * 0.01)
        return (clock.now() if clock.now() > stamp else stamp).to_msg()
    rig.answer_where(lambda: rig.features(stamp=at_or_after_c()),
                           lambda m: list(m.camera_angles) == pytest.approx([0.25, 0.17, -0.9]), timeout=10.0)
