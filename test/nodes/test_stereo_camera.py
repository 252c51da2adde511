"""stereo_camera alone: the pybullet backend posed by joint_states, and the opencv backend on
two video files."""
import math
import time
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from ros_helpers import Counts, spin_until

from lvs_ros.core import tracking
from lvs_ros.core.camera import Intrinsics, project
from lvs_ros.core.fit import PAPER_JOINT_REGION_DEG
from lvs_ros.core.kinematics import LEG_JOINTS, REDUNDANT_JOINT, LegEyeModel
from lvs_ros.core.urdf_model import RobotModel, urdf_path

W, H, VFOV = 160, 120, 1.0


class Frames:
    """Collects images and CameraInfo of both sides by header stamp."""

    def __init__(self, node):
        from sensor_msgs.msg import CameraInfo, Image
        from lvs_ros.ros import common
        self.by_stamp = {}
        self.count = 0
        for key, kind, topic in (("left", Image, common.LEFT_IMAGE), ("right", Image, common.RIGHT_IMAGE),
                                 ("left_info", CameraInfo, common.LEFT_INFO),
                                 ("right_info", CameraInfo, common.RIGHT_INFO)):
            node.create_subscription(kind, topic, lambda m, k=key: self.add(k, m), common.IMAGE_QOS)

    def add(self, key, msg):
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        self.by_stamp.setdefault(stamp, {})[key] = msg
        self.count += key == "left"

    def complete(self):
        """Stereo frames with both images and both infos, oldest first."""
        return [f for _, f in sorted(self.by_stamp.items()) if len(f) == 4]

    def eyes(self):
        """Stereo frames of eyes stamped each on its own (the opencv backend): the n-th left
        image and CameraInfo (one stamp) with the n-th right ones, oldest first."""
        sides = {side: [(k, f) for k, f in sorted(self.by_stamp.items()) if {side, f"{side}_info"} <= f.keys()]
                 for side in ("left", "right")}
        return [{**lf, **rf} for (_, lf), (_, rf) in zip(sides["left"], sides["right"])]


def rgb(msg):
    assert msg.encoding == "rgb8" and msg.step == 3 * msg.width
    return np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.width, 3)


def marker_only_urdf(tmp_path):
    """The hoap1 preset with every material but the marker's transparent (TinyRenderer skips
    it): the whole marker is in view, with nothing of the leg in front of it."""
    tree = ET.parse(urdf_path("hoap1"))
    for material in tree.getroot().findall("material"):
        if material.get("name") != "yellow":
            color = material.find("color")
            color.set("rgba", " ".join(color.get("rgba").split()[:3] + ["0"]))
    path = tmp_path / "marker_only.urdf"
    tree.write(path)
    return path


def pose(model, offset=(0.08, -0.06, 0.05)):
    """The centre of the paper's joint region, cameras fixating the tip and turned by offset."""
    j = np.radians(np.mean(PAPER_JOINT_REGION_DEG, axis=1))
    tip = model.tip_position(j, 0.0)
    a = model.fixation_angles(tip) + np.asarray(offset)
    return {**model.leg_angles(j, 0.0), **model.camera_angles(*a)}, tip


def joint_state_publisher(node, q):
    from sensor_msgs.msg import JointState
    from lvs_ros.ros import common
    pub = node.create_publisher(JointState, common.JOINT_STATES, common.STREAM_QOS)
    msg = JointState(name=list(q), position=[float(v) for v in q.values()])
    return lambda: pub.publish(msg)


TICK_PERIOD = 1.0 / 30.0   # [s] between the inputs wait_frame's tick publishes


def wait_frame(node, frames, predicate, tick=lambda: None, timeout=60.0):
    """Spin (calling tick at most every TICK_PERIOD: spin_until checks after every message,
    and a flood of joint_states kept a busy machine's camera from rendering in 20 s) until a
    complete frame satisfies predicate; return it. timeout [s]: an upper bound only."""
    hit = []
    last = [-math.inf]

    def check():
        if time.monotonic() - last[0] >= TICK_PERIOD:
            last[0] = time.monotonic()
            tick()
        for f in frames.complete():
            if predicate(f):
                hit.append(f)
                return True
        return False
    assert spin_until(node, check, timeout, step=0.05)
    return hit[0]


def blob_at(frame, model, q, K, point, ranges, tol=0.5):
    for side in ("left", "right"):
        u, v, visible = project(model.camera_pose(side, q), K, point)
        blob = tracking.find_blob(rgb(frame[side]), ranges)
        if not (visible and blob.found and abs(blob.u - u) < tol and abs(blob.v - v) < tol):
            return False
    return True


def test_pybullet_frames_marker_at_the_projected_tip(ros_node, launch_node, tmp_path):
    urdf = marker_only_urdf(tmp_path)
    model = LegEyeModel(RobotModel.from_file(urdf))
    K = Intrinsics.from_vertical_fov(W, H, VFOV)
    q, tip = pose(model)
    frames = Frames(ros_node)
    counts = Counts(ros_node)
    proc = launch_node("stereo_camera", params={"robot": str(urdf), "width": W, "height": H,
                                                "vertical_fov": VFOV, "rate_hz": 15.0})
    # no joint_states: it waits (and says so) instead of publishing, and counts no frame
    assert spin_until(ros_node, lambda: "waiting for joint_states" in proc.log(), 20.0), proc.log()
    assert spin_until(ros_node, lambda: "stereo_camera" in ros_node.get_node_names(), 20.0)
    assert spin_until(ros_node, lambda: "stereo_camera" in counts.latest, 20.0)
    assert counts.latest["stereo_camera"] == {"frames_published": 0} and frames.count == 0
    frame = wait_frame(ros_node, frames, lambda f: True, joint_state_publisher(ros_node, q))
    # its /diagnostics count the frames it published
    assert spin_until(ros_node, lambda: counts.latest["stereo_camera"]["frames_published"] >= 1, 20.0)
    for side in ("left", "right"):
        image, info = frame[side], frame[f"{side}_info"]
        assert image.header == info.header
        assert image.header.frame_id == f"{side}_camera_optical_frame"
        assert (image.width, image.height, image.encoding) == (W, H, "rgb8")
        assert len(image.data) == W * H * 3
        assert (info.width, info.height) == (W, H)
        assert list(info.k) == pytest.approx(K.k) and list(info.p) == pytest.approx(K.p)
        assert info.distortion_model == "plumb_bob" and list(info.d) == [0.0] * 5
    assert frame["left"].header.stamp == frame["right"].header.stamp
    # every frame is rendered at the pose of the joint_states: the marker where FK puts it
    assert blob_at(frame, model, q, K, tip, tracking.TIP_HSV)
    assert proc.stop() == 0
    assert "stereo frames published" in proc.log()


def test_pybullet_target_from_parameter_topic_and_runtime_parameter(ros_node, launch_node):
    from geometry_msgs.msg import PointStamped
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from lvs_ros.ros import common
    model = LegEyeModel(RobotModel.from_file(urdf_path("hoap1")))
    K = Intrinsics.from_vertical_fov(W, H, VFOV)
    q, tip = pose(model, offset=(0.0, 0.0, 0.0))
    cams = np.mean([model.camera_pose(s, q)[:3, 3] for s in ("left", "right")], axis=0)
    # points between the tip and the cameras: nothing of the robot in front of them
    first, second, third = (tip + f * (cams - tip) + d for f, d in (
        (0.3, np.zeros(3)), (0.35, np.array([0.0, 0.02, 0.0])), (0.25, np.array([0.01, -0.015, 0.0]))))
    frames = Frames(ros_node)
    proc = launch_node("stereo_camera", params={"robot": "hoap1", "width": W, "height": H, "vertical_fov": VFOV,
                                                "rate_hz": 15.0, "pybullet.target_xyz": first.tolist(),
                                                "pybullet.target_shape": "sphere"})
    publish_joints = joint_state_publisher(ros_node, q)

    def target_at(point):
        return lambda f: blob_at(f, model, q, K, point, tracking.TARGET_HSV)
    wait_frame(ros_node, frames, target_at(first), publish_joints)
    # the target topic moves it
    pub = ros_node.create_publisher(PointStamped, common.TARGET_POSITION, common.STREAM_QOS)
    msg = PointStamped()
    msg.header.frame_id = "base_link"
    msg.point.x, msg.point.y, msg.point.z = map(float, second)

    def tick():
        publish_joints()
        pub.publish(msg)
    wait_frame(ros_node, frames, target_at(second), tick)
    # and so does the parameter, at runtime; a start-only parameter is refused
    client = ros_node.create_client(SetParameters, "/stereo_camera/set_parameters")
    assert client.wait_for_service(timeout_sec=20.0)
    request = SetParameters.Request(parameters=[
        Parameter(name="pybullet.target_xyz", value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=third.tolist())),
        ])
    future = client.call_async(request)
    assert spin_until(ros_node, future.done, 20.0)
    assert future.result().results[0].successful
    wait_frame(ros_node, frames, target_at(third), publish_joints)
    future = client.call_async(SetParameters.Request(parameters=[
        Parameter(name="width", value=ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=64))]))
    assert spin_until(ros_node, future.done, 20.0)
    assert not future.result().results[0].successful
    # the old, un-namespaced name is no parameter: rclpy refuses it, the node's log names the new one
    future = client.call_async(SetParameters.Request(parameters=[
        Parameter(name="target_xyz", value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=first.tolist()))]))
    assert spin_until(ros_node, future.done, 20.0)
    result = future.result().results[0]
    assert not result.successful and "undeclared" in result.reason
    assert spin_until(ros_node, lambda: "nearest declared name: 'pybullet.target_xyz'" in proc.log(), 10.0), proc.log()


def write_video(path, bgr, frames, size=(64, 48)):
    import cv2
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, size)
    assert writer.isOpened()
    for k in range(frames):
        image = np.zeros((size[1], size[0], 3), np.uint8)
        image[:] = bgr
        image[:4, :4 * (k + 1)] = 255   # frame number, for telling frames apart
        writer.write(image)
    writer.release()


@pytest.mark.parametrize("loop", [True, False])
def test_opencv_backend_on_video_files(ros_node, launch_node, tmp_path, loop):
    n = 5
    left, right = tmp_path / "left.avi", tmp_path / "right.avi"
    write_video(left, (0, 0, 200), n)      # BGR: red
    write_video(right, (200, 0, 0), n)     # BGR: blue
    frames = Frames(ros_node)
    proc = launch_node("stereo_camera", params={
        "backend": "opencv", "opencv": {"left_device": str(left), "right_device": str(right), "loop_video": loop},
        "width": 64, "height": 48, "vertical_fov": VFOV, "rate_hz": 20.0})
    if loop:   # more frames than the files hold
        assert spin_until(ros_node, lambda: len(frames.eyes()) > 2 * n, 30.0), proc.log()
    else:
        assert spin_until(ros_node, lambda: "end of the video" in proc.log(), 30.0), proc.log()
        spin_until(ros_node, lambda: False, 0.5)
        assert len(frames.eyes()) <= n
        assert proc.proc.poll() is None   # still up, publishing nothing
    K = Intrinsics.from_vertical_fov(64, 48, VFOV)
    for frame in frames.eyes():
        left, right = rgb(frame["left"]), rgb(frame["right"])
        assert left.shape == right.shape == (48, 64, 3)
        # each eye is stamped when its frame was grabbed: the left first, the right after it,
        # within the same timer call (well under a period of 50 ms)
        t = {k: frame[k].header.stamp.sec + frame[k].header.stamp.nanosec * 1e-9 for k in ("left", "right")}
        assert 0.0 <= t["right"] - t["left"] < 0.05
        assert list(frame["left_info"].k) == pytest.approx(K.k)
        # converted to RGB: red on the left, blue on the right (MJPG is lossy)
        assert np.abs(left[30, 30].astype(int) - [200, 0, 0]).max() < 25
        assert np.abs(right[30, 30].astype(int) - [0, 0, 200]).max() < 25
    assert proc.stop() == 0


def test_opencv_backend_exits_nonzero_on_a_missing_device(ros_node, launch_node, tmp_path):
    proc = launch_node("stereo_camera", params={"backend": "opencv",
                                                "opencv.left_device": str(tmp_path / "missing.avi"),
                                                "opencv.right_device": str(tmp_path / "missing.avi")})
    assert spin_until(ros_node, lambda: proc.proc.poll() is not None, 20.0)
    assert proc.proc.returncode != 0
    assert "cannot open the left camera" in proc.log()


def test_unknown_robot_exits_nonzero(ros_node, launch_node):
    proc = launch_node("stereo_camera", params={"robot": "no_such_robot"})
    assert spin_until(ros_node, lambda: proc.proc.poll() is not None, 20.0)
    assert proc.proc.returncode != 0 and "no_such_robot" in proc.log()


# ---------- calibration files, lens distortion, capture skew ----------

def lensed_projection(model, side, q, K, point, d):
    """Pixel of a base_link point in the eye `side` with lens distortion d (OpenCV's model)."""
    import cv2
    pc = np.linalg.solve(model.camera_pose(side, q), np.append(point, 1.0))[:3]
    uv, _ = cv2.projectPoints(pc.reshape(1, 3), np.zeros(3), np.zeros(3), np.array(K.k).reshape(3, 3),
                              np.asarray(d, dtype=float))
    return uv.reshape(2)


def write_calibrations(tmp_path, size=(W, H), fisheye=False):
    """Two calibration files (plumb_bob, or for fisheye equidistant: cv2.fisheye's k1..k4)."""
    from lvs_ros.core import calibration
    from lvs_ros.core.calibration import CameraCalibration
    d = ({"left": (-0.02, 0.004, -0.0015, 0.0002), "right": (0.01, -0.003, 0.0, 0.0005)} if fisheye else
         {"left": (-0.2, 0.05, 0.001, 0.0, 0.0), "right": (-0.1, 0.0, 0.0, 0.002, 0.01)})
    model = "equidistant" if fisheye else "plumb_bob"
    cals = {"left": CameraCalibration(*size, (130.0, 0, 80.5, 0, 131.0, 60.25, 0, 0, 1), d["left"], model,
                                      camera_name="left"),
            "right": CameraCalibration(*size, (128.0, 0, 79.0, 0, 129.0, 59.0, 0, 0, 1), d["right"], model,
                                       camera_name="right")}
    return cals, {side: calibration.write(tmp_path / f"{side}.yaml", cal) for side, cal in cals.items()}


@pytest.mark.parametrize("fisheye", [False, True])
def test_calibration_files_are_published_as_the_camera_info(ros_node, launch_node, tmp_path, fisheye):
    from lvs_ros.ros.camera_info import from_camera_info
    urdf = marker_only_urdf(tmp_path)
    cals, paths = write_calibrations(tmp_path, fisheye=fisheye)
    frames = Frames(ros_node)
    proc = launch_node("stereo_camera", params={
        "robot": str(urdf), "width": W, "height": H, "rate_hz": 15.0,
        "left_camera_info_url": f"file://{paths['left']}", "right_camera_info_url": str(paths["right"])})
    q, _ = pose(LegEyeModel(RobotModel.from_file(urdf)))
    frame = wait_frame(ros_node, frames, lambda f: True, joint_state_publisher(ros_node, q))
    for side in ("left", "right"):
        got = from_camera_info(frame[f"{side}_info"])
        assert got.distortion_model == ("equidistant" if fisheye else "plumb_bob")
        assert got == dataclasses_replace(cals[side], camera_name=f"{side}_camera_optical_frame")
    assert proc.stop() == 0


def dataclasses_replace(obj, **kw):
    import dataclasses
    return dataclasses.replace(obj, **kw)


@pytest.mark.parametrize("bad, field", [
    ("camera_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 2, 3]\n", "camera_matrix.data"),
    ("distortion_model: fancy\n", "distortion_model"),
    (None, "image_width x image_height = 640x480 is not the stream's 160x120"),
    ("missing", "cannot be read"),
])
def test_a_bad_calibration_file_stops_the_node_naming_the_file_and_the_field(ros_node, launch_node, tmp_path,
                                                                              bad, field):
    import yaml
    _, paths = write_calibrations(tmp_path, size=(640, 480) if bad is None else (W, H))
    if bad == "missing":
        paths["right"].unlink()
    elif bad is not None:
        doc = yaml.safe_load(paths["right"].read_text())
        doc.update(yaml.safe_load(bad))
        paths["right"].write_text(yaml.safe_dump(doc))
    params = {"width": W, "height": H, "right_camera_info_url": str(paths["right"])}
    if bad is not None:     # (640x480: the left file would be refused first)
        params["left_camera_info_url"] = str(paths["left"])
    proc = launch_node("stereo_camera", params=params)
    assert spin_until(ros_node, lambda: proc.proc.poll() is not None, 20.0), proc.log()
    assert proc.proc.returncode == 1
    line = [ln for ln in proc.log().splitlines() if "error" in ln]
    assert line and str(paths["right"]) in line[0] and field in line[0], proc.log()


@pytest.mark.parametrize("report", [True, False])
def test_pybullet_lens_distortion_with_and_without_d_reported(ros_node, launch_node, tmp_path, report):
    urdf = marker_only_urdf(tmp_path)
    model = LegEyeModel(RobotModel.from_file(urdf))
    K = Intrinsics.from_vertical_fov(W, H, VFOV)
    d = {"left": (-0.25, 0.0, 0.0, 0.0, 0.0), "right": (-0.15, 0.02, 0.001, -0.001, 0.0)}
    q, tip = pose(model, offset=(0.35, 0.35, 0.3))    # the marker near a corner: the lens moves it
    frames = Frames(ros_node)
    proc = launch_node("stereo_camera", params={
        "robot": str(urdf), "width": W, "height": H, "vertical_fov": VFOV, "rate_hz": 15.0,
        "pybullet": {"distortion": [*d["left"], *d["right"]], "report_distortion": report}})
    frame = wait_frame(ros_node, frames, lambda f: True, joint_state_publisher(ros_node, q))
    ranges = tracking.TIP_HSV
    for side in ("left", "right"):
        info = frame[f"{side}_info"]
        assert list(info.d) == (list(d[side]) if report else [0.0] * 5)
        assert list(info.k) == pytest.approx(K.k)
        blob = tracking.find_blob(rgb(frame[side]), ranges)
        ideal = project(model.camera_pose(side, q), K, tip)[:2]
        lensed = lensed_projection(model, side, q, K, tip, d[side])
        assert blob.found and np.hypot(*(np.array(ideal) - lensed)) > 1.5     # 3x the tolerance below
        assert abs(blob.u - lensed[0]) < 0.5 and abs(blob.v - lensed[1]) < 0.5, (side, blob, lensed, ideal)
    assert proc.stop() == 0


def test_pybullet_capture_skew_renders_the_right_eye_later(ros_node, launch_node, tmp_path):
    from sensor_msgs.msg import JointState
    from lvs_ros.ros import common
    urdf = marker_only_urdf(tmp_path)
    model = LegEyeModel(RobotModel.from_file(urdf))
    K = Intrinsics.from_vertical_fov(W, H, VFOV)
    q, _ = pose(model)
    skew = 0.03
    velocity = {name: 0.0 for name in q}
    velocity.update({LEG_JOINTS[0]: 2.0, LEG_JOINTS[1]: -1.5})    # [rad/s]: 0.06 and 0.045 rad in 30 ms
    frames = Frames(ros_node)
    proc = launch_node("stereo_camera", params={"robot": str(urdf), "width": W, "height": H, "vertical_fov": VFOV,
                                                "rate_hz": 15.0, "pybullet.capture_skew": skew})
    pub = ros_node.create_publisher(JointState, common.JOINT_STATES, common.STREAM_QOS)
    msg = JointState(name=list(q), position=[float(v) for v in q.values()],
                     velocity=[velocity[n] for n in q])
    assert spin_until(ros_node, lambda: pub.publish(msg) or len(frames.eyes()) >= 2, 60.0, step=0.05), proc.log()
    frame = frames.eyes()[-1]
    t = {s: common.stamp_to_ns(frame[s].header.stamp) for s in ("left", "right")}
    assert t["right"] - t["left"] == round(skew * 1e9)
    assert frame["right_info"].header.stamp == frame["right"].header.stamp
    later = {n: a + velocity[n] * skew for n, a in q.items()}
    for side, pose_q in (("left", q), ("right", later)):
        tip = model.tip_position([pose_q[n] for n in LEG_JOINTS], pose_q[REDUNDANT_JOINT])
        u, v, _ = project(model.camera_pose(side, pose_q), K, tip)
        blob = tracking.find_blob(rgb(frame[side]), tracking.TIP_HSV)
        assert abs(blob.u - u) < 0.5 and abs(blob.v - v) < 0.5, (side, blob, u, v)
    assert proc.stop() == 0
def test_pybullet_scene_parameters_reach_the_rendering(ros_node, launch_node):
    """A photo wall, the default decoys, other light and the realistic camera effects: each
    published image is, bit for bit, the offline StereoScene + CameraEffects of the same
    options at the frame's stamp; decoys set again at runtime appear."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from sensor_msgs.msg import JointState
    from lvs_ros.core.fit import region_centre
    from lvs_ros.ros import common
    from lvs_ros.sim.camera_effects import CameraEffects
    from lvs_ros.sim.dressing import Distractor, Lighting, SceneDressing, distractors_yaml
    from lvs_ros.sim.scene import StereoScene
    model = LegEyeModel(RobotModel.from_file(urdf_path("hoap1")))
    K = Intrinsics.from_vertical_fov(W, H, VFOV)
    q, _ = pose(model, offset=(0.0, 0.0, 0.0))
    frames = Frames(ros_node)
    proc = launch_node("stereo_camera", params={
        "robot": "hoap1", "width": W, "height": H, "vertical_fov": VFOV,
        "pybullet": {"trigger": "joint_states", "background": "skimage:coffee", "background_distance": 0.7,
                     "distractors": "default", "camera_effects": "realistic", "camera_effects_seed": 5,
                     "light": {"ambient": 0.6, "diffuse": 0.4, "drift": [0.1, 0.1, 8.0]}}})
    pub = ros_node.create_publisher(JointState, common.JOINT_STATES, common.STREAM_QOS)

    def tick():
        msg = JointState(name=list(q), position=[float(v) for v in q.values()])
        msg.header.stamp = ros_node.get_clock().now().to_msg()
        pub.publish(msg)
    frame = wait_frame(ros_node, frames, lambda f: True, tick)
    t = common.stamp_to_ns(frame["left"].header.stamp) * 1e-9
    dressing = SceneDressing(background="skimage:coffee", background_distance=0.7, distractors="default",
                             lighting=Lighting(ambient=0.6, diffuse=0.4, drift=(0.1, 0.1, 8.0)))
    effects = CameraEffects("realistic", seed=5)
    with StereoScene(urdf_path("hoap1"), K, dressing=dressing) as scene:
        scene.set_target(region_centre(model))
        expected = scene.render(q, t=t)
        for side, image in zip(("left", "right"), expected):
            assert np.array_equal(rgb(frame[side]), effects.apply(image, side, t)), side
        plain = scene.render(q, t=t)[0]
    assert not np.array_equal(rgb(frame["left"]), plain)      # the effects did change it
    # decoys set again at runtime: only one, a yellow ball at a point in view
    ball = (np.mean([model.camera_pose(s, q)[:3, 3] for s in ("left", "right")], axis=0)
            + 0.25 * model.camera_pose("left", q)[:3, 2]).tolist()
    client = ros_node.create_client(SetParameters, "/stereo_camera/set_parameters")
    assert client.wait_for_service(timeout_sec=20.0)
    future = client.call_async(SetParameters.Request(parameters=[Parameter(
        name="pybullet.distractors", value=ParameterValue(
            type=ParameterType.PARAMETER_STRING,
            string_value=distractors_yaml([Distractor("sphere", (1.0, 1.0, 0.0, 1.0), 0.02, tuple(ball))])))]))
    assert spin_until(ros_node, future.done, 20.0)
    assert future.result().results[0].successful
    def yellow_at_ball(f):
        for side in ("left", "right"):
            u, v, _ = project(model.camera_pose(side, q), K, ball)
            mask = tracking.threshold(tracking.to_hsv(rgb(f[side])), tracking.TIP_HSV)
            if not mask[int(round(v)) - 1:int(round(v)) + 2, int(round(u)) - 1:int(round(u)) + 2].all():
                return False
        return True
    assert not yellow_at_ball(frame)
    wait_frame(ros_node, frames, yellow_at_ball, tick)
    # a malformed value is refused at runtime, with the reason
    future = client.call_async(SetParameters.Request(parameters=[Parameter(
        name="pybullet.distractors", value=ParameterValue(
            type=ParameterType.PARAMETER_STRING, string_value="[{shape: cone}]"))]))
    assert spin_until(ros_node, future.done, 20.0)
    result = future.result().results[0]
    assert not result.successful and "cone" in result.reason
    assert proc.stop() == 0


@pytest.mark.parametrize("params, named", [({"pybullet.background": "skimage:nosuchphoto"}, "nosuchphoto"),
                                           ({"pybullet.camera_effects": "grainy"}, "grainy")])
def test_bad_scene_value_exits_nonzero_naming_it(ros_node, launch_node, params, named):
    proc = launch_node("stereo_camera", params=params)
    assert spin_until(ros_node, lambda: proc.proc.poll() is not None, 20.0)
    assert proc.proc.returncode != 0 and named in proc.log(), proc.log()
