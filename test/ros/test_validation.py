"""ros/validation.py: every malformed variant of every message the nodes take (pure: message
objects, no processes, no rclpy)."""
import math
import sys
import types

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped
from lvs_interfaces.msg import BinocularState, StereoFeatures
from sensor_msgs.msg import CameraInfo, Image, JointState

from lvs_ros.ros import validation as v

NAN, INF = float("nan"), float("inf")
CAM = ["left_camera_pan", "right_camera_pan", "camera_tilt"]
ALL = CAM + ["j3_hip_rotation"]


def ns(**kw):
    return types.SimpleNamespace(**kw)


def test_the_module_needs_no_rclpy():
    import subprocess
    code = ("import sys; import lvs_ros.ros.validation; "
            "sys.exit(1 if any(m == 'rclpy' or m.startswith('rclpy.') for m in sys.modules) else 0)")
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_check_is_truthy_and_has_a_one_line_reason():
    assert v.OK and v.OK.ok and not v.bad("x") and v.bad("x").reason == "x"
    r = v.joint_state(JointState(name=["a"], position=[]), ["a"])
    assert not r and r.reason and "\n" not in r.reason


# ---------- JointState ----------

def js(name=ALL, position=(0.1, -0.1, 0.9, 0.0), velocity=(), effort=()):
    return JointState(name=list(name), position=list(position), velocity=list(velocity), effort=list(effort))


def test_good_joint_states_pass():
    assert v.joint_state(js(), CAM)
    assert v.joint_state(js(velocity=[0.0] * 4, effort=[1.0] * 4), CAM)
    assert v.joint_state(js(), [])                        # no names asked: all values checked
    # a NaN on a joint the node does not use is not its business
    assert v.joint_state(js(position=(0.1, -0.1, 0.9, NAN)), CAM)
    assert v.joint_state(js(velocity=[0, 0, 0, 0], effort=[NAN] * 4), CAM)
    assert np.allclose(v.joint_values(js(), ["camera_tilt", "left_camera_pan"]), [0.9, 0.1])


@pytest.mark.parametrize("msg, word", [
    (js(position=()), "position has 0 values for 4 names"),
    (js(position=(0.1, 0.2)), "position has 2 values"),
    (js(position=(0.1, 0.2, 0.3, 0.4, 0.5)), "position has 5 values"),
    (js(velocity=(0.0, 0.0)), "velocity has 2 values"),
    (js(effort=(0.0,) * 5), "effort has 5 values"),
    (js(name=CAM, position=(0.1, 0.2, 0.3)), None),                 # fine: no j3 asked here
    (js(name=["left_camera_pan", "camera_tilt", "x", "y"]), "right_camera_pan"),
    (js(name=[]), "no joint named"),
    (js(name=["left_camera_pan", "left_camera_pan", "right_camera_pan", "camera_tilt"]), "named twice"),
    (js(name=["", "right_camera_pan", "camera_tilt", "left_camera_pan"]), "empty"),
    (js(position=(NAN, -0.1, 0.9, 0.0)), "left_camera_pan is not finite"),
    (js(position=(0.1, INF, 0.9, 0.0)), "not finite"),
    (js(position=(0.1, -0.1, -INF, 0.0)), "not finite"),
])
def test_malformed_joint_states(msg, word):
    r = v.joint_state(msg, CAM)
    if word is None:
        assert r
    else:
        assert not r and word in r.reason, r.reason


@pytest.mark.parametrize("msg", [
    ns(name=["a"], position="x", velocity=[], effort=[]),
    ns(name=["a"], position=[[1.0]], velocity=[], effort=[]),
    ns(name=["a"], position=["1.0"], velocity=[], effort=[]),
    ns(name=["a"], position=[None], velocity=[], effort=[]),
    ns(name=["a"], position=[True], velocity=[], effort=[]),
    ns(name=[1], position=[1.0], velocity=[], effort=[]),
    ns(name=None, position=[1.0], velocity=[], effort=[]),
    ns(name=["a"], position=None, velocity=[], effort=[]),
    ns(name=["a"], position=[1.0]),                                  # no velocity field at all
    ns(),
    None,
    42,
])
def test_joint_states_that_are_not_even_joint_states(msg):
    r = v.joint_state(msg, ["a"])
    assert not r and r.reason


def test_joint_commands():
    names = ["j0_hip_yaw", "j1_hip_pitch", "j2_knee_pitch"]
    good = JointState(name=names, velocity=[0.1, -0.2, 0.3])
    assert v.joint_command(good, names)
    assert np.allclose(v.joint_values(good, names, "velocity"), [0.1, -0.2, 0.3])
    assert not v.joint_command(JointState(name=names, velocity=[0.1, 0.2]), names)
    assert not v.joint_command(JointState(name=names), names)                      # no velocities
    assert not v.joint_command(JointState(name=names, velocity=[0.1, NAN, 0.3]), names)
    assert not v.joint_command(JointState(name=names[:2], velocity=[0.1, 0.2]), names)
    assert not v.joint_command(JointState(name=names, velocity=[0.0] * 3, position=[0.0]), names)
    # positions are not needed in a command but, when given, one per name
    assert v.joint_command(JointState(name=names, velocity=[0.0] * 3, position=[0.0] * 3), names)
    reordered = JointState(name=names[::-1], velocity=[3.0, 2.0, 1.0])
    assert v.joint_command(reordered, names)
    assert np.allclose(v.joint_values(reordered, names, "velocity"), [1.0, 2.0, 3.0])


# ---------- stamps ----------

def t(sec, nanosec=0):
    return Time(sec=sec, nanosec=nanosec)


def test_stamp_seconds():
    assert v.stamp_seconds(t(12, 500_000_000)) == 12.5
    assert v.stamp_seconds(3.25) == 3.25
    for stamp in (ns(sec=1, nanosec=1_000_000_000), ns(sec=-1, nanosec=0), ns(sec=1.5, nanosec=0),
                  ns(sec=1, nanosec=-1), ns(sec="1", nanosec=0), ns(sec=True, nanosec=0), ns(), "now"):
        with pytest.raises(Exception):
            v.stamp_seconds(stamp)


@pytest.mark.parametrize("stamp, ok, word", [
    (t(100), True, ""),
    (t(99, 600_000_000), True, ""),          # 0.4 s old
    (t(99, 400_000_000), False, "old"),      # 0.6 s old
    (t(0), False, "old"),                    # never stamped
    (t(100, 40_000_000), True, ""),          # 40 ms ahead: within the tolerance
    (t(100, 60_000_000), False, "future"),
    (t(130), False, "future"),               # 30 s ahead
    (NAN, False, "finite"),
    (INF, False, "finite"),
    (ns(sec=100, nanosec=2_000_000_000), False, "malformed"),
    (None, False, "malformed"),
])
def test_stamp_age(stamp, ok, word):
    r = v.stamp_age(stamp, 100.0, max_age=0.5, future_tolerance=0.05)
    assert bool(r) == ok and word in r.reason


def test_stamp_gate_refuses_repeats_out_of_order_old_and_future():
    g = v.StampGate(max_age=0.5, future_tolerance=0.05)
    assert g.admit(t(100), 100.0)
    r = g.admit(t(100), 100.01)
    assert not r and "repeats" in r.reason
    r = g.admit(t(99, 900_000_000), 100.01)
    assert not r and "older than the last" in r.reason
    assert g.admit(t(100, 10_000_000), 100.02)
    assert not g.admit(t(200), 100.03) and g.last == 100.01          # a refused stamp is not taken
    assert not g.admit(t(90), 100.03)
    assert g.check(t(100, 20_000_000), 100.03) and g.last == 100.01  # check() does not take it
    assert g.admit(t(100, 20_000_000), 100.03)


def test_stamp_gate_allow_repeat_and_no_age_limit():
    g = v.StampGate(max_age=math.inf, future_tolerance=0.05, allow_repeat=True)
    assert g.admit(t(1), 1e9) and g.admit(t(1), 1e9)
    assert not g.admit(t(0, 500), 1e9)
    assert not g.admit(t(1_000_000_001), 1e9)


def test_stamp_gate_restarts_when_the_clock_goes_back():
    g = v.StampGate(max_age=0.5, future_tolerance=0.05)
    assert g.admit(t(500), 500.0)
    assert g.admit(t(0, 10_000_000), 0.02)     # the simulation was reset: time starts again
    assert not g.admit(t(0, 5_000_000), 0.02)  # and the order holds again from there
    g.reset()
    assert g.admit(t(0, 5_000_000), 0.02)


@pytest.mark.parametrize("max_age, tol", [(0.0, 0.05), (-1.0, 0.05), (NAN, 0.05), (0.5, -0.01), (0.5, NAN), (0.5, INF)])
def test_stamp_gate_configuration_errors(max_age, tol):
    with pytest.raises(ValueError):
        v.StampGate(max_age, tol)


# ---------- Image ----------

def img(w=4, h=3, enc="rgb8", step=None, data=None, big=0):
    bpp = v.ENCODING_BYTES.get(enc, 3)
    step = w * bpp if step is None else step
    data = bytes(h * step) if data is None else data
    return Image(width=w, height=h, encoding=enc, step=step, data=data, is_bigendian=big)


def test_good_images_pass():
    assert v.image(img())
    assert v.image(img(step=16, data=bytes(48)))                    # padded rows
    assert v.image(img(enc="mono8"))
    assert v.image(img(enc="mono16", big=1))
    assert v.image(img(w=640, h=480), encodings=("rgb8", "bgr8"), max_pixels=640 * 480)


@pytest.mark.parametrize("msg, kw, word", [
    (img(w=0, h=0, step=0, data=b""), {}, "empty image"),
    (img(w=0, h=3, step=0, data=b""), {}, "empty image"),
    (img(w=4, h=0, data=b""), {}, "empty image"),
    (img(step=11), {}, "step 11 < width 4 x 3"),
    (img(step=0, data=b""), {}, "step 0"),
    (img(data=bytes(35)), {}, "data is short"),
    (img(data=b""), {}, "data is short"),
    (img(data=bytes(37)), {}, "data is long"),
    (img(step=16, data=bytes(36)), {}, "data is short"),             # padding forgotten
    (img(enc="rgb9"), {}, "unknown encoding"),
    (img(enc=""), {}, "unknown encoding"),
    (img(enc="RGB8"), {}, "unknown encoding"),
    (img(enc="mono8"), {"encodings": ("rgb8", "bgr8")}, "not supported"),
    (img(w=640, h=480), {"max_pixels": 1000}, "larger than"),
    (img(big=2), {}, "is_bigendian"),
])
def test_malformed_images(msg, kw, word):
    r = v.image(msg, **kw)
    assert not r and word in r.reason, r.reason


@pytest.mark.parametrize("msg", [
    ns(width=4.0, height=3, step=12, encoding="rgb8", is_bigendian=0, data=bytes(36)),
    ns(width=-4, height=-3, step=12, encoding="rgb8", is_bigendian=0, data=bytes(36)),
    ns(width=4, height=3, step=12, encoding=None, is_bigendian=0, data=bytes(36)),
    ns(width=4, height=3, step=12, encoding="rgb8", is_bigendian=0, data=None),
    ns(width=4, height=3, step=-12, encoding="rgb8", is_bigendian=0, data=bytes(36)),
    ns(width=True, height=3, step=12, encoding="rgb8", is_bigendian=0, data=bytes(36)),
    ns(width=4, height=3),
])
def test_images_that_are_not_images(msg):
    assert not v.image(msg)


# ---------- CameraInfo ----------

def info(w=320, h=240, k=(250.0, 0.0, 159.5, 0.0, 250.0, 119.5, 0.0, 0.0, 1.0), d=(), p=None, model=None):
    m = CameraInfo(width=w, height=h, k=list(k), d=list(d),
                   distortion_model=model if model is not None else "plumb_bob" if d else "")
    m.p = list(p) if p is not None else [k[0], 0.0, k[2], 0.0, 0.0, k[4], k[5], 0.0, 0.0, 0.0, 1.0, 0.0]
    m.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    return m


def K(**change):
    k = dict(fx=250.0, s=0.0, cx=159.5, a=0.0, fy=250.0, cy=119.5, b=0.0, c=0.0, one=1.0)
    k.update(change)
    return tuple(k.values())


def test_good_camera_info_passes():
    assert v.camera_info(info())
    assert v.camera_info(info(k=K(s=0.5), d=(0.1, -0.01, 0.0, 0.0, 0.0)))   # skew, distortion
    assert v.camera_info(info(k=K(cx=-0.5, cy=239.5)))                      # principal point at the edge


@pytest.mark.parametrize("msg, word", [
    (info(k=K(fx=0.0)), "fx = 0"),
    (info(d=(0.1, 0.0, 0.0)), "D of 3 coefficients for distortion_model 'plumb_bob'"),
    (info(d=(0.1, 0.0, 0.0, 0.0, 0.0), model=""), "distortion_model ''"),
    (info(d=(0.1, 0.0, 0.0, 0.0, 0.0), model="equidistant"), "equidistant 4"),
    (info(k=K(fy=0.0)), "fy = 0"),
    (info(k=K(fx=-250.0)), "> 0"),
    (info(k=K(fx=NAN)), "not finite"),
    (info(k=K(cy=INF)), "not finite"),
    (info(k=(0.0,) * 9), "fx = 0"),                                         # an unfilled CameraInfo
    (info(k=K(one=0.0)), "not a camera matrix"),
    (info(k=K(a=1.0)), "not a camera matrix"),
    (info(k=K(b=1.0)), "not a camera matrix"),
    (info(k=K(cx=400.0)), "outside"),
    (info(k=K(cy=-3.0)), "outside"),
    (info(w=0, h=0), "positive"),
    (info(w=320, h=0), "positive"),
    (info(d=(0.1, NAN, 0.0, 0.0, 0.0)), "D is not finite"),
    (info(p=(NAN,) * 12), "P is not finite"),
])
def test_malformed_camera_info(msg, word):
    r = v.camera_info(msg)
    assert not r and word in r.reason, r.reason


@pytest.mark.parametrize("msg, word", [
    (ns(width=320, height=240, k=[250.0] * 8, d=[], r=[0.0] * 9, p=[0.0] * 12), "K has 8 values"),
    (ns(width=320, height=240, k=None, d=[], r=[0.0] * 9, p=[0.0] * 12), "K is not"),
    (ns(width=320, height=240, k=list(K()), d=[], r=[0.0] * 9, p=[0.0] * 11), "P has 11"),
    (ns(width=320.0, height=240, k=list(K()), d=[], r=[0.0] * 9, p=[0.0] * 12), "positive integers"),
    (ns(width=320, height=240), "malformed"),
])
def test_camera_info_that_cannot_come_over_the_wire(msg, word):
    r = v.camera_info(msg)
    assert not r and word in r.reason, r.reason


# ---------- StereoFeatures ----------

def feat(tip=(169.5, 149.5, 129.5, 139.5), tip_found=(True, True), tip_area=(30.0, 30.0),
         target=(159.5, 159.5, 119.5, 119.5), target_found=(True, True), target_area=(9.0, 9.0)):
    return StereoFeatures(tip=list(tip), tip_found=list(tip_found), tip_area=list(tip_area),
                          target=list(target), target_found=list(target_found), target_area=list(target_area))


SIZES = ((320, 240), (320, 240))


def test_good_features_pass():
    assert v.stereo_features(feat())
    assert v.stereo_features(feat(), SIZES)
    # not found: NaN coordinates and 0 area are what blob_tracker sends
    assert v.stereo_features(feat(target=(NAN, 159.5, NAN, 119.5), target_found=(False, True),
                                  target_area=(0.0, 9.0)), SIZES)
    assert v.stereo_features(feat(tip=(NAN,) * 4, tip_found=(False, False), tip_area=(0.0, 0.0)))
    assert v.stereo_features(feat(tip=(-0.5, 319.5, -0.5, 239.5)), SIZES)        # the corners


@pytest.mark.parametrize("msg, word", [
    (feat(tip=(NAN, 149.5, 129.5, 139.5)), "tip found in the left image at a non-finite"),
    (feat(tip=(169.5, 149.5, 129.5, INF)), "right image at a non-finite"),
    (feat(target=(159.5, -INF, 119.5, 119.5)), "target found in the right"),
    (feat(tip_area=(0.0, 30.0)), "area 0"),
    (feat(tip_area=(-5.0, 30.0)), ">= 0"),
    (feat(target_area=(NAN, 9.0)), "finite"),
    (feat(target_area=(9.0, INF)), "finite"),
    (feat(target_found=(False, True), target_area=(-1.0, 9.0)), ">= 0"),
])
def test_malformed_features(msg, word):
    r = v.stereo_features(msg)
    assert not r and word in r.reason, r.reason


@pytest.mark.parametrize("tip", [(320.0, 149.5, 129.5, 139.5), (169.5, -1.0, 129.5, 139.5),
                                 (169.5, 149.5, 240.0, 139.5), (169.5, 149.5, 129.5, -0.6), (1e9, 0, 0, 0)])
def test_features_outside_the_image(tip):
    assert v.stereo_features(feat(tip=tip))                       # no sizes given: not checked
    r = v.stereo_features(feat(tip=tip), SIZES)
    assert not r and "outside" in r.reason


def fns(**kw):
    base = dict(tip=[1.0, 2.0, 3.0, 4.0], tip_found=[True, True], tip_area=[1.0, 1.0],
                target=[1.0, 2.0, 3.0, 4.0], target_found=[True, True], target_area=[1.0, 1.0],
                tip_confidence=[1.0, 1.0], target_confidence=[1.0, 1.0])
    base.update(kw)
    return ns(**base)


@pytest.mark.parametrize("msg, word", [
    (fns(tip=[1.0, 2.0, 3.0]), "tip has 3 values"),
    (fns(target=[1.0] * 5), "target has 5 values"),
    (fns(tip_found=[True]), "2 booleans"),
    (fns(tip_found=[1, 1]), "2 booleans"),
    (fns(target_found=["yes", "no"]), "2 booleans"),
    (fns(tip_area=[1.0]), "tip_area has 1"),
    (fns(tip=None), "not a list"),
    (fns(tip="1234"), "not a list"),
    (ns(tip=[1.0] * 4), "malformed"),
    (fns(tip_confidence=[1.0]), "tip_confidence has 1"),
    (fns(target_confidence=[0.5, NAN]), "must be in [0, 1]"),
    (fns(tip_confidence=[1.5, 1.0]), "must be in [0, 1]"),
])
def test_features_that_cannot_come_over_the_wire(msg, word):
    r = v.stereo_features(msg)
    assert not r and word in r.reason, r.reason


# ---------- BinocularState ----------

def bino(tip=(0.16, 0.01, 0.96), tip_valid=True, target=(0.08, 0.01, 0.9), target_valid=True,
         camera_angles=(0.05, -0.03, 0.9), tip_confidence=1.0, target_confidence=1.0):
    return BinocularState(tip=list(tip), tip_valid=tip_valid, target=list(target),
                          target_valid=target_valid, camera_angles=list(camera_angles),
                          tip_confidence=tip_confidence, target_confidence=target_confidence)


def test_good_binocular_states_pass():
    assert v.binocular_state(bino())
    assert v.binocular_state(bino(tip=(NAN,) * 3, tip_valid=False))
    # nothing valid: the camera angles may be unknown too (binocular_space's "invalid" state)
    assert v.binocular_state(bino(tip=(NAN,) * 3, tip_valid=False, target=(NAN,) * 3,
                                  target_valid=False, camera_angles=(NAN,) * 3))


@pytest.mark.parametrize("msg, word", [
    (bino(tip=(NAN, 0.01, 0.96)), "tip is flagged valid but is not finite"),
    (bino(target=(0.08, INF, 0.9)), "target is flagged valid"),
    (bino(tip=(0.16, 0.01, 4.0)), "beyond pi"),
    (bino(target=(-7.0, 0.0, 0.0)), "beyond pi"),
    (bino(camera_angles=(NAN, 0.0, 0.9)), "camera_angles are not finite"),
    (bino(tip_valid=False, camera_angles=(0.0, INF, 0.9)), "camera_angles"),
    (bino(target_confidence=NAN), "target_confidence [nan] must be in [0, 1]"),
    (bino(tip_confidence=1.5), "tip_confidence [1.5] must be in [0, 1]"),
    (bino(tip_confidence=-0.1), "must be in [0, 1]"),
    (bino(tip_valid=False, tip=(NAN,) * 3, tip_confidence=INF), "must be in [0, 1]"),
])
def test_malformed_binocular_states(msg, word):
    r = v.binocular_state(msg)
    assert not r and word in r.reason, r.reason


SURE = dict(tip_confidence=1.0, target_confidence=1.0)


@pytest.mark.parametrize("msg, word", [
    (ns(tip=[0.1, 0.2], tip_valid=True, target=[0.1] * 3, target_valid=True, camera_angles=[0.0] * 3, **SURE), "tip has 2"),
    (ns(tip=[0.1] * 3, tip_valid=1, target=[0.1] * 3, target_valid=True, camera_angles=[0.0] * 3, **SURE), "boolean"),
    (ns(tip=[0.1] * 3, tip_valid=True, target=[0.1] * 3, target_valid="no", camera_angles=[0.0] * 3, **SURE), "boolean"),
    (ns(tip=[0.1] * 3, tip_valid=True, target=[0.1] * 3, target_valid=True, camera_angles=[0.0] * 4, **SURE),
     "camera_angles has 4"),
    (ns(tip=[0.1] * 3, tip_valid=True), "malformed"),
    (ns(tip=[0.1] * 3, tip_valid=True, target=[0.1] * 3, target_valid=True, camera_angles=[0.0] * 3,
        tip_confidence="1", target_confidence=1.0), "tip_confidence is not a list of numbers"),
])
def test_binocular_states_that_cannot_come_over_the_wire(msg, word):
    r = v.binocular_state(msg)
    assert not r and word in r.reason, r.reason


# ---------- PointStamped ----------

def pt(x=0.1, y=-0.05, z=-0.2, frame="base_link"):
    m = PointStamped()
    m.point.x, m.point.y, m.point.z = x, y, z
    m.header.frame_id = frame
    return m


def test_points():
    assert v.point_stamped(pt())
    assert v.point_stamped(pt(), frame_id="base_link", max_norm=1.0)
    assert v.point_stamped(pt(frame=""))                             # no frame asked
    for msg, kw, word in [(pt(x=NAN), {}, "not finite"), (pt(z=INF), {}, "not finite"),
                          (pt(frame="map"), {"frame_id": "base_link"}, "frame 'map'"),
                          (pt(frame=""), {"frame_id": "base_link"}, "frame ''"),
                          (pt(x=5.0), {"max_norm": 1.0}, "further than"),
                          (ns(point=ns(x=0.0, y=0.0)), {}, "malformed"),
                          (ns(point=ns(x="0", y=0.0, z=0.0)), {}, "not a list")]:
        r = v.point_stamped(msg, **kw)
        assert not r and word in r.reason, r.reason


# ---------- RejectionLog and guarded ----------

class FakeLogger:
    def __init__(self):
        self.lines = []

    def warning(self, text):
        self.lines.append(text)


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_rejections_are_counted_and_rate_limited_per_topic():
    log, clock = FakeLogger(), FakeClock()
    rl = v.RejectionLog(log, period=5.0, clock=clock)
    assert rl.accept("a", v.OK) and not log.lines
    for _ in range(10):
        assert not rl.accept("a", v.bad("broken"))
        clock.t += 0.1
    assert rl.counts["a"] == 10 and len(log.lines) == 1
    assert log.lines[0] == "a: message rejected (1 so far): broken"
    assert not rl.accept("b", v.bad("other"))                       # another topic: its own limit
    assert len(log.lines) == 2 and log.lines[1].startswith("b:")
    clock.t = 5.01
    rl.reject("a", "broken again")
    assert len(log.lines) == 3
    assert log.lines[2] == "a: message rejected (11 so far, 10 since the last warning): broken again"


def test_guarded_callbacks_survive_any_exception():
    log = FakeLogger()
    rl = v.RejectionLog(log, clock=FakeClock())
    seen = []

    def callback(msg):
        seen.append(msg)
        return msg.position[5]

    cb = v.guarded(callback, rl, "joint_states")
    assert cb(JointState(name=["a"], position=[1.0])) is None
    assert rl.counts["joint_states"] == 1 and "IndexError" in log.lines[0]
    assert cb(ns(position=[0, 1, 2, 3, 4, 7])) == 7 and len(seen) == 2
