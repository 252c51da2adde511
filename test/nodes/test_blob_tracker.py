"""blob_tracker alone: synthetic stereo images in, StereoFeatures out."""
import math
import re

import numpy as np
import pytest

from ros_helpers import Counts, spin_until

YELLOW = (255, 230, 0)
RED = (255, 0, 0)
W, H = 160, 120


def disc_image(discs, background=(255, 255, 255), supersample=8):
    """Anti-aliased discs (u, v, radius [px], rgb) with their exact pixel coverage."""
    s = supersample
    ys, xs = (np.mgrid[0:H * s, 0:W * s] + 0.5) / s - 0.5
    image = np.empty((H, W, 3))
    image[:] = background
    for u, v, r, rgb in discs:
        cover = (((xs - u) ** 2 + (ys - v) ** 2) <= r * r).reshape(H, s, W, s).mean(axis=(1, 3))
        image += cover[..., None] * (np.asarray(rgb, float) - image)
    return np.clip(np.round(image), 0, 255).astype(np.uint8)


def image_msg(rgb, stamp, frame_id, encoding="rgb8", pad=0):
    from sensor_msgs.msg import Image
    data = rgb if encoding != "bgr8" else rgb[:, :, ::-1]
    rows = np.zeros((H, W * 3 + pad), np.uint8)
    rows[:, :W * 3] = np.ascontiguousarray(data).reshape(H, W * 3)
    msg = Image(height=H, width=W, encoding=encoding, is_bigendian=0, step=W * 3 + pad)
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.data = rows.tobytes()
    return msg


class Rig:
    """Publishes left/right images from the test node and collects lvs/features."""

    def __init__(self, node):
        from lvs_interfaces.msg import StereoFeatures
        from sensor_msgs.msg import Image
        from lvs_ros.ros import common
        self.node = node
        self.left = node.create_publisher(Image, common.LEFT_IMAGE, common.IMAGE_QOS)
        self.right = node.create_publisher(Image, common.RIGHT_IMAGE, common.IMAGE_QOS)
        self.features = []
        node.create_subscription(StereoFeatures, common.FEATURES, self.features.append, common.STREAM_QOS)
        self.sec = 1000

    def stamp(self):
        from builtin_interfaces.msg import Time
        self.sec += 1
        return Time(sec=self.sec, nanosec=123456789)

    def pair(self, left_rgb, right_rgb, encoding="rgb8", pad=0):
        """Publish one stereo pair with a new common stamp; return the stamp."""
        stamp = self.stamp()
        self.left.publish(image_msg(left_rgb, stamp, "left_camera_optical_frame", encoding, pad))
        self.right.publish(image_msg(right_rgb, stamp, "right_camera_optical_frame", encoding, pad))
        return stamp

    def result_for(self, left_rgb, right_rgb, timeout=20.0, **kw):
        """Publish pairs until the tracker answers one of them; the answer's stamp is one of
        ours (the tracker may join the graph after the first pairs)."""
        sent = set()

        def answered():
            return any((f.header.stamp.sec, f.header.stamp.nanosec) in sent for f in self.features)

        def tick():
            if not answered():
                s = self.pair(left_rgb, right_rgb, **kw)
                sent.add((s.sec, s.nanosec))
            return answered()
        assert spin_until(self.node, tick, timeout, step=0.1), "no features from blob_tracker"
        return next(f for f in self.features if (f.header.stamp.sec, f.header.stamp.nanosec) in sent)


@pytest.fixture
def rig(ros_node, launch_node):
    proc = launch_node("blob_tracker")
    rig = Rig(ros_node)
    rig.proc = proc
    yield rig
    assert proc.proc.poll() is None, proc.log()


@pytest.mark.parametrize("encoding,pad", [("rgb8", 0), ("bgr8", 0), ("rgb8", 5)])
def test_centroids_flags_areas_and_stamp(rig, encoding, pad):
    left = disc_image([(60.3, 50.7, 5.0, YELLOW), (100.2, 40.4, 6.0, RED)])
    right = disc_image([(45.8, 52.1, 4.5, YELLOW), (85.6, 41.9, 6.5, RED)])
    f = rig.result_for(left, right, encoding=encoding, pad=pad)
    assert f.header.frame_id == "left_camera_optical_frame"
    assert list(f.tip) == pytest.approx([60.3, 45.8, 50.7, 52.1], abs=0.1)
    assert list(f.target) == pytest.approx([100.2, 85.6, 40.4, 41.9], abs=0.1)
    assert list(f.tip_found) == [True, True] and list(f.target_found) == [True, True]
    assert list(f.tip_area) == pytest.approx([math.pi * 25, math.pi * 4.5 ** 2], rel=0.05)
    assert list(f.target_area) == pytest.approx([math.pi * 36, math.pi * 6.5 ** 2], rel=0.05)


def test_missing_blobs_are_not_found_nan(rig):
    left = disc_image([(60.3, 50.7, 5.0, YELLOW)])                 # no target on the left
    right = disc_image([(85.6, 41.9, 6.5, RED)])                   # no marker on the right
    f = rig.result_for(left, right)
    assert list(f.tip_found) == [True, False] and list(f.target_found) == [False, True]
    assert f.tip[0] == pytest.approx(60.3, abs=0.1) and f.tip[2] == pytest.approx(50.7, abs=0.1)
    assert math.isnan(f.tip[1]) and math.isnan(f.tip[3]) and f.tip_area[1] == 0.0
    assert math.isnan(f.target[0]) and math.isnan(f.target[2]) and f.target_area[0] == 0.0
    assert f.target[1] == pytest.approx(85.6, abs=0.1)


def test_pairs_by_exact_stamp_and_survives_bad_encodings(rig):
    from builtin_interfaces.msg import Time
    a = disc_image([(60.0, 50.0, 5.0, YELLOW)])
    b = disc_image([(70.0, 55.0, 5.0, YELLOW)])
    rig.result_for(a, a)   # the tracker is up and matched with us
    before = rig.sec       # answers to pairs sent until now may still come
    # left and right with stamps 1 ns apart: never a pair
    for k in range(3):
        stamp = rig.stamp()
        other = Time(sec=stamp.sec, nanosec=stamp.nanosec + 1)
        rig.left.publish(image_msg(a, stamp, "l"))
        rig.right.publish(image_msg(a, other, "r"))
    # an unsupported encoding on both sides: rejected with an error, no crash
    stamp = rig.stamp()
    for pub in (rig.left, rig.right):
        msg = image_msg(a, stamp, "x")
        msg.encoding = "mono16"
        pub.publish(msg)
    # then a good pair, right image first
    stamp = rig.stamp()
    rig.right.publish(image_msg(b, stamp, "r"))
    rig.left.publish(image_msg(a, stamp, "l"))
    key = (stamp.sec, stamp.nanosec)
    assert spin_until(rig.node, lambda: any((f.header.stamp.sec, f.header.stamp.nanosec) == key
                                            for f in rig.features), 20.0)
    later = [f for f in rig.features if f.header.stamp.sec > before]
    assert len(later) == 1, [f.header.stamp for f in later]
    f = later[0]
    assert f.tip[0] == pytest.approx(60.0, abs=0.1) and f.tip[1] == pytest.approx(70.0, abs=0.1)
    assert spin_until(rig.node, lambda: "mono16" in rig.proc.log(), 10.0)
    assert rig.proc.proc.poll() is None


def test_thresholds_are_parameters(ros_node, launch_node):
    """Green blobs become the 'target' with other HSV parameters, as a real rig may need."""
    green = (0, 200, 0)   # h = 60
    launch_node("blob_tracker", params={"target_hsv_low": [50, 100, 60], "target_hsv_high": [70, 255, 255],
                                        "min_area": 100.0})
    rig = Rig(ros_node)
    image = disc_image([(60.3, 50.7, 7.0, green), (100.0, 60.0, 5.0, YELLOW)])
    f = rig.result_for(image, image)
    assert list(f.target_found) == [True, True]
    assert f.target[0] == pytest.approx(60.3, abs=0.1)
    assert list(f.tip_found) == [False, False]   # pi 5^2 = 79 px^2 < min_area


def test_thresholds_change_at_runtime_and_are_validated(ros_node, launch_node):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    launch_node("blob_tracker", params={"min_area": 100.0})
    rig = Rig(ros_node)
    image = disc_image([(100.2, 60.7, 5.0, YELLOW)])    # 79 px^2
    assert list(rig.result_for(image, image).tip_found) == [False, False]
    client = ros_node.create_client(SetParameters, "/blob_tracker/set_parameters")
    assert client.wait_for_service(timeout_sec=20.0)

    def set_param(name, value):
        kind = ParameterType.PARAMETER_DOUBLE if isinstance(value, float) else ParameterType.PARAMETER_INTEGER_ARRAY
        pv = ParameterValue(type=kind, double_value=value) if isinstance(value, float) else \
            ParameterValue(type=kind, integer_array_value=value)
        future = client.call_async(SetParameters.Request(parameters=[Parameter(name=name, value=pv)]))
        assert spin_until(ros_node, future.done, 20.0)
        return future.result().results[0].successful
    assert not set_param("tip_hsv_low", [200, 150, 100])    # h is 0..179
    assert not set_param("min_area", -1.0)
    assert set_param("min_area", 50.0)
    f = rig.result_for(image, image)
    assert list(f.tip_found) == [True, True] and f.tip[0] == pytest.approx(100.2, abs=0.1)


def test_bad_thresholds_exit_nonzero(ros_node, launch_node):
    proc = launch_node("blob_tracker", params={"tip_hsv_low": [20, 150]})
    assert spin_until(ros_node, lambda: proc.proc.poll() is not None, 20.0)
    assert proc.proc.returncode == 1 and "tip_hsv_low = [20, 150] has 2 elements, needs 3" in proc.log()


def test_image_geometry_is_checked():
    """image_error names every malformed geometry: empty, short step, data shorter
    or longer than height x step; image_array raises ValueError, never cv2.error."""
    from lvs_ros.nodes.blob_tracker import image_array, image_error
    good = image_msg(disc_image([(60.0, 50.0, 5.0, YELLOW)]), _time(), "l", pad=2)
    assert image_error(good) is None and image_array(good).shape == (H, W, 3)
    cases = {
        "empty 0x0": dict(height=0, width=0, step=0, data=b""),
        "empty 160x0": dict(height=0, step=W * 3, data=b""),
        "empty 0x120": dict(width=0, step=0, data=b""),
        "step 479 < 3 x width": dict(step=W * 3 - 1),
        "not height x step": dict(data=bytes(good.data) + b"\0"),
        "not height x step ": dict(data=bytes(good.data)[:-1]),
    }
    for expected, change in cases.items():
        msg = image_msg(disc_image([]), _time(), "l", pad=2)
        for k, v in change.items():
            setattr(msg, k, v)
        error = image_error(msg)
        assert error is not None and expected.split(" ")[0] in error, (expected, error)
        with pytest.raises(ValueError):
            image_array(msg)


def _time():
    from builtin_interfaces.msg import Time
    return Time(sec=1, nanosec=0)


def test_malformed_images_are_rejected_without_a_crash(rig):
    """0 x 0 rgb8 images (blob_tracker died of a cv2.error), data longer or shorter
    than height x step, a short step: each rejected with one clear error line, counted, at
    most one line per 5 s, and the tracker goes on with the next good pair."""
    counts = Counts(rig.node)
    good = disc_image([(60.0, 50.0, 5.0, YELLOW)])
    rig.result_for(good, good)
    before = rig.sec
    bad = []
    for change in (dict(height=0, width=0, step=0, data=b""),
                   dict(data=bytes(image_msg(good, _time(), "x").data) + b"\0\0\0"),
                   dict(data=bytes(image_msg(good, _time(), "x").data)[:-3]),
                   dict(step=W * 3 - 3)):
        for _ in range(5):   # a burst: still one line per 5 s
            stamp = rig.stamp()
            for pub in (rig.left, rig.right):
                msg = image_msg(good, stamp, "x")
                for k, v in change.items():
                    setattr(msg, k, v)
                pub.publish(msg)
            bad.append(stamp)
            spin_until(rig.node, lambda: False, 0.05, step=0.01)   # best-effort images: pace them
    f = rig.result_for(good, disc_image([(70.0, 55.0, 5.0, YELLOW)]))
    assert f.tip[0] == pytest.approx(60.0, abs=0.1) and f.tip[1] == pytest.approx(70.0, abs=0.1)
    assert not any(x.header.stamp.sec in {s.sec for s in bad} for x in rig.features)
    assert all(x.header.stamp.sec <= before or x.header.stamp.sec > bad[-1].sec for x in rig.features)
    assert spin_until(rig.node, lambda: "empty 0x0 image" in rig.proc.log(), 10.0), rig.proc.log()
    log = rig.proc.log()
    assert log.count("image rejected") <= 2, log   # throttled: the first, maybe one more
    assert re.search(r"image rejected: .* \(1 images rejected so far\)", log), log
    # its /diagnostics count both: the two good pairs tracked, the bad images rejected
    assert spin_until(rig.node, lambda: counts.latest.get("blob_tracker", {}).get("images_rejected", 0) >= 1
                      and counts.latest["blob_tracker"]["frames_tracked"] >= 2, 20.0), counts.latest
    assert rig.proc.proc.poll() is None


def test_robust_tracker_reports_two_markers_as_ambiguous_with_confidence_zero(ros_node, launch_node):
    """Two discs of the marker's colour and size in both eyes at the same rows: neither is
    guessed; the tip is lost in both images, confidence 0, and the reason says why."""
    launch_node("blob_tracker", params={"robust": True, "target_model": "blob"})
    rig = Rig(ros_node)
    image = disc_image([(40.0, 50.0, 6.0, YELLOW), (110.0, 52.0, 6.0, YELLOW), (80.0, 90.0, 7.0, RED)])
    f = rig.result_for(image, image)
    assert list(f.tip_found) == [False, False] and list(f.tip_confidence) == [0.0, 0.0]
    assert f.tip_detail.startswith("ambiguous"), f.tip_detail
    # the one red disc is the target, sure, without a reason
    assert list(f.target_found) == [True, True] and list(f.target_confidence) == [1.0, 1.0]
    assert f.target_detail == "" and f.target[0] == pytest.approx(80.0, abs=0.1)
    # one marker only: found, confidence 1
    rig.features.clear()
    image = disc_image([(40.0, 50.0, 6.0, YELLOW), (80.0, 90.0, 7.0, RED)])
    f = rig.result_for(image, image)
    assert list(f.tip_found) == [True, True] and list(f.tip_confidence) == [1.0, 1.0] and f.tip_detail == ""


@pytest.mark.parametrize("on", [True, False])
def test_debug_image_only_when_asked(ros_node, launch_node, on):
    from sensor_msgs.msg import Image
    launch_node("blob_tracker", params={"debug_image": on})
    rig = Rig(ros_node)
    got = []
    ros_node.create_subscription(Image, "/blob_tracker/debug_image", got.append, 10)
    image = disc_image([(40.0, 50.0, 6.0, YELLOW), (80.0, 90.0, 7.0, RED)])
    rig.result_for(image, image)
    for _ in range(5):      # more answered frames: a debug image would have come with them
        rig.result_for(image, image)
    spin_until(ros_node, lambda: bool(got), 2.0 if not on else 10.0, step=0.1)
    if not on:
        assert got == []
        return
    assert got, "no ~/debug_image with debug_image true"
    msg = got[-1]
    assert (msg.width, msg.height, msg.encoding, msg.step) == (2 * W, H, "rgb8", 6 * W)
    picture = np.frombuffer(bytes(msg.data), np.uint8).reshape(H, 2 * W, 3)
    # the right half holds the right image: its marker is drawn on, its far corner untouched
    assert tuple(picture[H - 2, 2 * W - 3]) == (255, 255, 255)
    assert not np.array_equal(picture[:, :W], image)


# ---------- unsynchronised eyes, images against their CameraInfo ----------

def later(stamp, ns):
    from lvs_ros.ros import common
    return common.stamp_from_ns(common.stamp_to_ns(stamp) + ns)


def test_skewed_stamps_pair_within_max_pair_skew_and_the_unpaired_are_counted(ros_node, launch_node):
    proc = launch_node("blob_tracker", params={"max_pair_skew": 0.010})
    rig, counts = Rig(ros_node), Counts(ros_node)
    a = disc_image([(60.0, 50.0, 5.0, YELLOW)])
    b = disc_image([(70.0, 55.0, 5.0, YELLOW)])
    rig.result_for(a, a)
    skews = {}
    for skew_ms in (5, 20, 9, 15):
        stamp = rig.stamp()
        rig.left.publish(image_msg(a, stamp, "l"))
        rig.right.publish(image_msg(b, later(stamp, skew_ms * 1_000_000), "r"))
        skews[(stamp.sec, stamp.nanosec)] = skew_ms
        spin_until(ros_node, lambda: False, 0.3)     # the image QoS keeps 2: one frame at a time
    stamp = rig.stamp()          # an exact pair after them: everything before has been handled
    rig.left.publish(image_msg(a, stamp, "l"))
    rig.right.publish(image_msg(b, stamp, "r"))
    done = (stamp.sec, stamp.nanosec)
    assert spin_until(ros_node, lambda: any((f.header.stamp.sec, f.header.stamp.nanosec) == done
                                            for f in rig.features), 20.0), proc.log()
    paired = {(f.header.stamp.sec, f.header.stamp.nanosec) for f in rig.features} & set(skews)
    assert {skews[k] for k in paired} == {5, 9}          # within 10 ms; 15 and 20 ms never pair
    for f in rig.features:
        if (f.header.stamp.sec, f.header.stamp.nanosec) in paired:
            assert f.tip[0] == pytest.approx(60.0, abs=0.1) and f.tip[1] == pytest.approx(70.0, abs=0.1)

    def counted():
        c = counts.latest.get("blob_tracker", {})
        return c.get("unpaired_images", 0) >= 4 and c.get("frames_tracked", 0) >= 3
    assert spin_until(ros_node, counted, 20.0), counts.latest
    c = counts.latest["blob_tracker"]
    assert c["unpaired_images"] == 4                     # both eyes' frames of the 20 and 15 ms pairs
    assert c["largest_pair_skew_us"] == 9000
    assert "found no partner within max_pair_skew = 0.01 s" in proc.log()


def publish_info(node, size=(W, H)):
    from sensor_msgs.msg import CameraInfo
    from lvs_ros.ros import common
    info = CameraInfo(width=size[0], height=size[1], k=[100.0, 0, (size[0] - 1) / 2, 0, 100.0, (size[1] - 1) / 2, 0, 0, 1])
    pubs = [node.create_publisher(CameraInfo, t, common.CAMERA_INFO_QOS) for t in (common.LEFT_INFO, common.RIGHT_INFO)]
    return lambda: [p.publish(info) for p in pubs]


def raw_image(rgb, stamp, frame_id="f"):
    from lvs_ros.ros import cdr
    return cdr.encode(stamp.sec, stamp.nanosec, frame_id, rgb)


def test_images_not_of_their_camera_info_size_are_refused_as_lost_features(ros_node, launch_node):
    proc = launch_node("blob_tracker")
    rig = Rig(ros_node)
    info = publish_info(ros_node, size=(2 * W, 2 * H))   # the camera says 320x240, the images are 160x120
    a = disc_image([(60.0, 50.0, 5.0, YELLOW)])

    def tick():
        info()
        rig.pair(a, a)
        return any(not any(f.tip_found) for f in rig.features)
    assert spin_until(ros_node, tick, 20.0, step=0.1), proc.log()
    lost = [f for f in rig.features if not any(f.tip_found)]
    assert all(math.isnan(v) for v in lost[-1].tip)
    for _ in range(5):
        tick()
    assert len(re.findall("its CameraInfo says 320x240", proc.log())) == 1   # one warning, rate-limited
    assert "160x120 image" in proc.log()


def test_a_burst_of_huge_frames_is_refused_and_the_memory_returns(ros_node, launch_node):
    import psutil
    from lvs_ros.ros import common
    from sensor_msgs.msg import Image
    proc = launch_node("blob_tracker")
    rig, counts = Rig(ros_node), Counts(ros_node)
    a = disc_image([(60.0, 50.0, 5.0, YELLOW)])
    for _ in range(3):
        rig.result_for(a, a)
    process = psutil.Process(proc.proc.pid)
    before = process.memory_info().rss
    huge = np.full((3000, 4000, 3), 255, np.uint8)
    pubs = {side: ros_node.create_publisher(Image, topic, common.IMAGE_QOS)
            for side, topic in (("left", common.LEFT_IMAGE), ("right", common.RIGHT_IMAGE))}
    for _ in range(4):
        stamp = rig.stamp()
        for pub in pubs.values():
            pub.publish(raw_image(huge, stamp))
        spin_until(ros_node, lambda: False, 0.2)
    assert spin_until(ros_node, lambda: counts.latest.get("blob_tracker", {}).get("images_rejected", 0) >= 2,
                      60.0), (counts.latest, proc.log())
    assert "4000x3000 image is over max_image_pixels = 1228800" in proc.log()
    for _ in range(3):
        rig.result_for(a, a)      # still tracking
    spin_until(ros_node, lambda: False, 1.0)
    after = process.memory_info().rss
    assert after < 1.2 * before, (before, after)


# ---------- the tip prior: joint_states + URDF + CameraInfo ----------

class JointFrames:
    """Stereo frames to blob_tracker, each after a joint state of the angles q (every joint the
    tip prior reads) and the CameraInfo of publish_info."""

    def __init__(self, ros_node, proc, model, q):
        from sensor_msgs.msg import JointState
        from lvs_ros.core import tip_prior
        from lvs_ros.ros import common
        self.node, self.proc, self.q = ros_node, proc, q
        self.rig = Rig(ros_node)
        self.joints = ros_node.create_publisher(JointState, common.JOINT_STATES, common.STREAM_QOS)
        self.info = publish_info(ros_node)
        self.names = list(tip_prior.prior_joints(model))

    def frame(self, left, right, joint_age=0.0, nan=False, with_info=True):
        """One joint state joint_age [s] before the next stamp, then the images at that stamp:
        the features answering them."""
        from builtin_interfaces.msg import Time
        from sensor_msgs.msg import JointState
        rig, node = self.rig, self.node
        sec = rig.sec + 1
        js = JointState(name=self.names, position=[float("nan") if nan and n == "j1_hip_pitch" else float(self.q[n])
                                                   for n in self.names])
        ns = sec * 1_000_000_000 + 123456789 - round(joint_age * 1e9)
        js.header.stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        if with_info:
            self.info()
        self.joints.publish(js)
        spin_until(node, lambda: False, 0.1)    # the joint state is in before the images
        stamp = rig.pair(left, right)
        key = (stamp.sec, stamp.nanosec)
        match = [f for f in rig.features if (f.header.stamp.sec, f.header.stamp.nanosec) == key]
        spin_until(node, lambda: match or match.extend(
            f for f in rig.features if (f.header.stamp.sec, f.header.stamp.nanosec) == key), 2.0)
        return match[0] if match else None

    def answer(self, left, right, **kw):
        for _ in range(30):     # the tracker may join the graph after the first frames
            f = self.frame(left, right, **kw)
            if f is not None:
                return f
        raise AssertionError(f"no features from blob_tracker: {self.proc.log()}")


def test_the_tip_prior_picks_the_marker_beside_a_decoy_and_says_when_there_is_none(ros_node, launch_node):
    """Two yellow discs of the marker's size at the same rows in both eyes (ambiguous without
    a prior); one of them where the joint angles and the URDF put the tip marker (core.tip_prior
    through the published K). With a usable joint state at the image's stamp the marker is
    found there; without one (no CameraInfo yet, stale, NaN) there is no prior, the tip is
    ambiguous, and tip_detail says why; a marker farther than the radius from the prior is
    not the marker."""
    from lvs_ros.core import tip_prior
    from lvs_ros.core.camera import Intrinsics
    from lvs_ros.core.kinematics import LegEyeModel
    from lvs_ros.core.urdf_model import load_robot
    from lvs_ros.experiments.scenarios import default_runs
    model = LegEyeModel(load_robot("hoap1"))
    run = default_runs(model)[1]
    tip = model.tip_position(run.start, run.j3)
    q = {**model.leg_angles(run.start, run.j3), **model.camera_angles(*model.fixation_angles(tip))}
    K = Intrinsics.from_k(W, H, [100.0, 0, (W - 1) / 2, 0, 100.0, (H - 1) / 2, 0, 0, 1])   # publish_info's
    (ul, vl), (ur, vr) = tip_prior.tip_image_points(model, q, K, K)[0]
    proc = launch_node("blob_tracker", params={"robust": True, "window": False, "target_model": "blob",
                                               "tip_prior_radius": 15.0})
    frames, counts = JointFrames(ros_node, proc, model, q), Counts(ros_node)
    answer = frames.answer
    target = [(80.0, 100.0, 7.0, RED)]
    left = disc_image([(ul, vl, 6.0, YELLOW), (ul + 40.0, vl, 6.0, YELLOW), *target])
    right = disc_image([(ur, vr, 6.0, YELLOW), (ur + 40.0, vr, 6.0, YELLOW), *target])
    # no CameraInfo yet: no prior, the two discs are ambiguous
    f = answer(left, right, with_info=False)
    assert not any(f.tip_found), list(f.tip)
    assert f.tip_detail.startswith("ambiguous") and "no tip prior: no left CameraInfo yet" in f.tip_detail, f.tip_detail
    # a joint state at the image's stamp: the disc at the prior is the marker
    f = answer(left, right)
    assert list(f.tip_found) == [True, True] and f.tip_detail == "", f.tip_detail
    assert list(f.tip) == pytest.approx([ul, ur, vl, vr], abs=0.2)
    # one taken 0.05 s before (within tip_prior_max_age 0.1 s): the same
    f = answer(left, right, joint_age=0.05)
    assert list(f.tip_found) == [True, True] and f.tip_detail == "", f.tip_detail
    # 0.5 s before: stale, no prior
    f = answer(left, right, joint_age=0.5)
    assert not any(f.tip_found)
    assert "no tip prior: the joint state before the image is 0.500 s older than it" in f.tip_detail, f.tip_detail
    # a NaN angle: no prior, and why
    f = answer(left, right, nan=True)
    assert not any(f.tip_found)
    assert "no tip prior: joint_states rejected: position of j1_hip_pitch is not finite" in f.tip_detail, f.tip_detail
    # the marker 30 px from where the joint angles put it (the decoy farther still): not the marker
    left = disc_image([(ul - 30.0, vl, 6.0, YELLOW), (ul + 40.0, vl, 6.0, YELLOW), *target])
    right = disc_image([(ur - 30.0, vr, 6.0, YELLOW), (ur + 40.0, vr, 6.0, YELLOW), *target])
    f = answer(left, right)
    assert not any(f.tip_found)
    assert f.tip_detail == "no sphere of its colour and shape within 15 px of where the joint angles put it", f.tip_detail
    assert list(f.target_found) == [True, True]
    # /diagnostics counts the frames without a prior: no CameraInfo (one or more), stale, NaN
    assert spin_until(ros_node, lambda: counts.latest.get("blob_tracker", {}).get("frames_without_tip_prior", 0) >= 3,
                      10.0), counts.latest
    assert proc.proc.poll() is None, proc.log()


def red_discs_at(model, q, K, point):
    """([left image, right image], their (u, v)): a red disc where the cameras at the joint
    angles q (intrinsics K) see the base_link point, inside both images."""
    from lvs_ros.core import tip_prior
    uv = [tip_prior.project_distorted(model.camera_pose(side, q), K, point) for side in ("left", "right")]
    assert all(0 < u < W and 0 < v < H for u, v in uv), uv
    return [disc_image([(u, v, 6.0, RED)]) for u, v in uv], uv


def test_a_target_out_of_the_legs_reach_is_lost_and_so_is_one_that_cannot_be_checked(ros_node, launch_node):
    """target_reach_margin: a red disc where the cameras (the joint state at the image, the
    published K) see the middle of Table 2's region is the target; one where they see a point
    0.1 m beyond the leg's length is not ("beyond the leg's reach"); without CameraInfo or
    with a stale joint state the target is lost with the reason, and /diagnostics counts
    those frames."""
    from lvs_ros.core import fit
    from lvs_ros.core.camera import Intrinsics
    from lvs_ros.core.kinematics import LegEyeModel
    from lvs_ros.core.urdf_model import load_robot
    model = LegEyeModel(load_robot("hoap1"))
    centre = fit.region_centre(model)
    out = centre - model.hip_center
    far = model.hip_center + (fit.reach(model) + 0.1) * out / np.linalg.norm(out)
    j = model.inverse_kinematics(centre + [0.0, 0.0, 0.04], 0.0)
    q = {**model.leg_angles(j, 0.0), **model.camera_angles(*model.fixation_angles(0.5 * (centre + far)))}
    K = Intrinsics.from_k(W, H, [100.0, 0, (W - 1) / 2, 0, 100.0, (H - 1) / 2, 0, 0, 1])   # publish_info's
    proc = launch_node("blob_tracker", params={"robust": True, "window": False, "target_model": "blob",
                                               "target_reach_margin": 0.03})
    frames, counts = JointFrames(ros_node, proc, model, q), Counts(ros_node)

    (near_l, near_r), near_uv = red_discs_at(model, q, K, centre)
    (far_l, far_r), _ = red_discs_at(model, q, K, far)
    f = frames.answer(near_l, near_r, with_info=False)
    assert not any(f.target_found) and f.target_detail == "no reach check: no left CameraInfo yet", f.target_detail
    f = frames.answer(near_l, near_r)
    assert list(f.target_found) == [True, True] and f.target_detail == "", f.target_detail
    assert list(f.target) == pytest.approx([near_uv[0][0], near_uv[1][0], near_uv[0][1], near_uv[1][1]], abs=0.3)
    f = frames.answer(far_l, far_r)
    assert not any(f.target_found)
    assert f.target_detail.startswith("a blob at (") and "m beyond the leg's reach (target_reach_margin 0.03 m)" \
        in f.target_detail, f.target_detail
    f = frames.answer(near_l, near_r, joint_age=0.5)
    assert not any(f.target_found)
    assert f.target_detail.startswith("no reach check: the joint state before the image is 0.500 s older"), \
        f.target_detail
    assert spin_until(ros_node, lambda: counts.latest.get("blob_tracker", {}).get("frames_without_reach_check", 0)
                      >= 2, 10.0), counts.latest
    assert proc.proc.poll() is None, proc.log()


def test_rows_apart_on_the_epipolar_lines_pair_and_without_the_cameras_they_do_not(ros_node, launch_node):
    """epipolar_rows: a red disc where the cameras of the joint state see a point off the
    fixation, its rows 3.4 px apart in the two images, is the target with row_tolerance 2 px
    along the epipolar lines; without CameraInfo or with a stale joint state the rows' own
    difference refuses it, and /diagnostics counts those frames."""
    from lvs_ros.core import fit
    from lvs_ros.core.camera import Intrinsics
    from lvs_ros.core.kinematics import LegEyeModel
    from lvs_ros.core.urdf_model import load_robot
    model = LegEyeModel(load_robot("hoap1"))
    centre = fit.region_centre(model)
    j = model.inverse_kinematics(centre + [0.0, 0.0, 0.04], 0.0)
    q = {**model.leg_angles(j, 0.0), **model.camera_angles(*model.fixation_angles(centre))}
    K = Intrinsics.from_k(W, H, [100.0, 0, (W - 1) / 2, 0, 100.0, (H - 1) / 2, 0, 0, 1])   # publish_info's
    proc = launch_node("blob_tracker", params={"robust": True, "window": False, "target_model": "blob",
                                               "epipolar_rows": True, "row_tolerance": 2.0})
    frames, counts = JointFrames(ros_node, proc, model, q), Counts(ros_node)
    (left, right), uv = red_discs_at(model, q, K, centre + [0.08, -0.08, 0.08])
    assert abs(uv[0][1] - uv[1][1]) > 3.0, uv
    f = frames.answer(left, right, with_info=False)
    assert not any(f.target_found) and "disagree" in f.target_detail, f.target_detail
    f = frames.answer(left, right)
    assert list(f.target_found) == [True, True] and f.target_detail == "", f.target_detail
    assert list(f.target) == pytest.approx([uv[0][0], uv[1][0], uv[0][1], uv[1][1]], abs=0.3)
    f = frames.answer(left, right, joint_age=0.5)
    assert not any(f.target_found) and "disagree" in f.target_detail, f.target_detail
    assert spin_until(ros_node, lambda: counts.latest.get("blob_tracker", {}).get("frames_without_epipolar_rows", 0)
                      >= 2, 10.0), counts.latest
    assert proc.proc.poll() is None, proc.log()


def test_the_target_follows_the_cameras_of_the_joint_state_and_does_not_jump_without_them(ros_node, launch_node):
    """target_max_jump: a red disc where the cameras of the joint state at the image see a
    still point is the target; after the cameras pan (a new joint state, the disc where the
    panned cameras see the same point, some 20 px away) it is still the target, its last
    position moved by the joint state's camera angles; the same image with the old joint state
    again is a jump ("N px from the target's last position") and the target is lost."""
    from lvs_ros.core import fit
    from lvs_ros.core.camera import Intrinsics
    from lvs_ros.core.kinematics import LegEyeModel
    from lvs_ros.core.urdf_model import load_robot
    model = LegEyeModel(load_robot("hoap1"))
    point = fit.region_centre(model)
    j = model.inverse_kinematics(point + [0.0, 0.0, 0.04], 0.0)
    leg = model.leg_angles(j, 0.0)
    before = {**leg, **model.camera_angles(*model.fixation_angles(point))}
    after = {**leg, **model.camera_angles(*model.fixation_angles(point + [0.0, 0.06, 0.0]))}
    K = Intrinsics.from_k(W, H, [100.0, 0, (W - 1) / 2, 0, 100.0, (H - 1) / 2, 0, 0, 1])   # publish_info's
    proc = launch_node("blob_tracker", params={"robust": True, "window": False, "target_model": "blob",
                                               "target_max_jump": 10.0})
    frames = JointFrames(ros_node, proc, model, before)

    (left, right), uv_before = red_discs_at(model, before, K, point)
    (moved_l, moved_r), uv_after = red_discs_at(model, after, K, point)
    assert min(math.dist(a, b) for a, b in zip(uv_before, uv_after)) > 15.0, (uv_before, uv_after)
    f = frames.answer(left, right)
    assert list(f.target_found) == [True, True] and f.target_detail == "", f.target_detail
    frames.q = after
    f = frames.answer(moved_l, moved_r)
    assert list(f.target_found) == [True, True] and f.target_detail == "", f.target_detail
    assert list(f.target) == pytest.approx([uv_after[0][0], uv_after[1][0], uv_after[0][1], uv_after[1][1]], abs=0.3)
    frames.q = before
    f = frames.answer(moved_l, moved_r)
    assert not any(f.target_found)
    assert re.fullmatch(r"a blob \d+ px from the target's last position \(target_max_jump 10 px\)", f.target_detail), \
        f.target_detail
    assert proc.proc.poll() is None, proc.log()


def test_the_tracker_parameters_reach_the_robust_tracker():
    from lvs_ros.core import stereo_tracking
    from lvs_ros.ros.schemas import BLOB_TRACKER, stereo_tracker_config
    # the schema's defaults are the tracker's
    assert stereo_tracker_config(BLOB_TRACKER.validate({})) == stereo_tracking.StereoTrackerConfig()
    config = stereo_tracker_config(BLOB_TRACKER.validate({"ring_beads": 18, "ring_outline": True, "max_conic_gap": 0.05,
                                                          "coarse_tip": True, "row_tolerance": 8.0}))
    assert (config.ring_beads, config.ring_outline, config.max_conic_gap) == (18, True, 0.05)
    assert (config.coarse_tip, config.row_tolerance) == (True, 8.0)
