"""stereo_camera: the left and right camera images with their CameraInfo (the calibration files' or a pinhole).

Backends: `pybullet` renders the URDF robot posed by joint_states and a red target (the
simulation); `opencv` reads two cv2.VideoCapture devices or video files (a real rig, or a
recording). The CameraInfo of each eye is its calibration file (left_camera_info_url,
right_camera_info_url: camera_calibration_parsers YAML, e.g. from `lvs calibrate`), else the
pinhole of the width, height and vertical_fov parameters, with the simulated lens's
pybullet.distortion as D unless pybullet.report_distortion is false. A file that is missing,
malformed or not of the stream's size stops the node at start-up with the file and the field.
The images are published as taken (distorted): binocular_space undistorts the image points.

Stamps: pybullet stamps both images with the joint_states they render (the right eye
pybullet.capture_skew later, the robot posed as it will be then); opencv stamps each eye's
image with the node's clock when that camera's frame was grabbed (cv2.VideoCapture.grab
returned), so two real cameras give two stamps and blob_tracker pairs them by max_pair_skew.
The parameters only one backend reads are under its name (pybullet.*, opencv.*;
schemas.STEREO_CAMERA).

The pybullet scene may be dressed (pybullet.background, .floor, .distractors, .light.*) and its
images passed through a camera model (pybullet.camera_effects): docs/scenes.md. Decoy motion,
light drift and the effects' noise follow the frame's stamp, so a lockstep run repeats.
"""
from __future__ import annotations

import math

import cv2
import numpy as np
from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image, JointState

from ..core.calibration import parse_distortion
from ..core.camera import Intrinsics
from ..core.fit import region_centre
from ..core.kinematics import BASE_LINK
from ..core.urdf_model import UrdfError, urdf_path
from ..ros import camera_info, common, cdr, parameters, schemas, validation
from ..sim.capture_skew import CaptureSkew



class StereoCamera(Node):
    def __init__(self):
        super().__init__("stereo_camera", **parameters.NODE_OPTIONS)
        self.parameters = parameters.declare(self, schemas.STEREO_CAMERA, on_change=self.apply_parameters)
        v = self.parameters.values          # ParameterError (a ValueError): one line, exit 1
        self.backend, self.trigger, self.loop_video = v.backend, v.pybullet.trigger, v.opencv.loop_video
        self.frame_ids = {"left": v.left_frame_id, "right": v.right_frame_id}
        devices = {"left": v.opencv.left_device, "right": v.opencv.right_device}
        self.rejects = validation.RejectionLog(self.get_logger())
        self.gate = validation.StampGate(math.inf, 0.1)     # joint_states: in order, not from the future

        self.frames_published = 0
        self.rendered_ns = -1           # trigger joint_states: newest stamp rendered
        self.q: dict[str, float] | None = None
        self.scene = self.cameras = None
        self.captures: dict[str, cv2.VideoCapture] = {}
        self.files = False  # opencv: the sources are video files, not live devices
        self.timer = None
        self.intrinsics = Intrinsics.from_vertical_fov(v.width, v.height, v.vertical_fov)
        lenses = parse_distortion(v.pybullet.distortion) if self.backend == "pybullet" else {}
        reported = lenses if v.pybullet.report_distortion else {}
        self.skew = CaptureSkew(v.pybullet.capture_skew)
        urls = {"left": v.left_camera_info_url, "right": v.right_camera_info_url}
        # CalibrationError (a ValueError) for a bad file: one line naming it, exit 1
        self.calibrations = {side: camera_info.eye_calibration(
            side, urls[side], self.intrinsics, reported.get(side, (0.0,) * 5)) for side in urls}
        self.pubs = {
            "left": (self.create_publisher(Image, common.LEFT_IMAGE, common.IMAGE_QOS),
                     self.create_publisher(CameraInfo, common.LEFT_INFO, common.CAMERA_INFO_QOS)),
            "right": (self.create_publisher(Image, common.RIGHT_IMAGE, common.IMAGE_QOS),
                      self.create_publisher(CameraInfo, common.RIGHT_INFO, common.CAMERA_INFO_QOS)),
        }
        common.publish_counts(self, lambda: {"frames_published": self.frames_published})
        self.effects = None
        if self.backend == "pybullet":
            from ..sim.camera_effects import CameraEffects
            from ..sim.scene import StereoScene
            pb = v.pybullet
            try:
                from ..sim.lens import LensedScene, render_intrinsics
                self.scene = StereoScene(urdf_path(v.robot), render_intrinsics(self.intrinsics, lenses.values()),
                                         pb.target_radius, target_shape=pb.target_shape, dressing=scene_dressing(pb))
                self.scene.set_target(self.target_or_centre(pb.target_xyz))
                self.cameras = LensedScene(self.scene, self.intrinsics, lenses)
                self.effects = CameraEffects(pb.camera_effects, pb.camera_effects_seed)
            except (UrdfError, RuntimeError, ValueError) as exc:
                self.close()
                raise ValueError(f"pybullet backend: {exc}") from None
            self.create_subscription(JointState, common.JOINT_STATES, validation.guarded(
                self.on_joints, self.rejects, common.JOINT_STATES), common.STREAM_QOS)
            self.create_subscription(PointStamped, common.TARGET_POSITION, validation.guarded(
                self.on_target, self.rejects, common.TARGET_POSITION), common.STREAM_QOS)
            if self.trigger == "timer":
                self.create_timer(1.0 / v.rate_hz, self.on_render_timer)
            timing = f"{v.rate_hz:g} Hz" if self.trigger == "timer" else "a frame per joint_states"
            self.get_logger().info(
                f"pybullet {v.robot}: {v.width}x{v.height} px, vertical fov "
                f"{math.degrees(v.vertical_fov):.1f} deg, {timing}, target "
                f"{np.round(self.scene.target_position, 4).tolist()} m ({pb.target_shape} of radius "
                f"{self.scene.target_radius:g} m); background {pb.background or 'white'!r}, "
                f"distractors {pb.distractors!r}, camera effects {pb.camera_effects!r}; lens distortion "
                f"{lenses} ({'reported' if reported else 'not reported'}), capture skew "
                f"{pb.capture_skew:g} s; waiting for {common.JOINT_STATES}")
        else:   # opencv
            for side, device in devices.items():
                self.captures[side] = self.open_capture(side, device)
            self.timer = self.create_timer(1.0 / v.rate_hz, self.on_capture_timer)
            self.get_logger().info(f"opencv: {devices['left']!r} | {devices['right']!r} as "
                                   f"{v.width}x{v.height} px at {v.rate_hz:g} Hz")

    # ---------- pybullet ----------
    def target_or_centre(self, xyz) -> list[float]:
        """pybullet.target_xyz, or for all zero the middle of Table 2's region of this robot."""
        return [float(x) for x in xyz] if any(xyz) else region_centre(self.scene.model).tolist()

    def apply_parameters(self, values, changed) -> None:
        if self.scene is None:
            return
        if "pybullet.target_xyz" in changed:
            self.scene.set_target(self.target_or_centre(values.pybullet.target_xyz))
        if "pybullet.distractors" in changed:
            self.scene.set_distractors(values.pybullet.distractors)

    def render(self, stamp) -> tuple[dict, dict[str, np.ndarray]]:
        """(stamps, images): both images of the scene at the current joints and the sim time of
        `stamp`, through the lenses and the camera effects, and each image's stamp. With a
        capture skew the right eye sees the scene skew later (sim.capture_skew: the joints moved
        on at their reported velocities) and its image and CameraInfo carry that later stamp."""
        t = common.stamp_to_ns(stamp) * 1e-9
        stamps = {"left": stamp, "right": stamp}
        if not self.skew:
            left, right = self.cameras.render(self.q, t=t)
        else:
            left, right = self.cameras.render(self.q, self.skew.right_pose(self.q), t=t, t_right=t + self.skew.seconds)
            stamps["right"] = common.stamp_from_ns(self.skew.right_stamp_ns(common.stamp_to_ns(stamp)))
        times = {side: common.stamp_to_ns(s) * 1e-9 for side, s in stamps.items()}
        images = {"left": left, "right": right}
        return stamps, {side: self.effects.apply(rgb, side, times[side]) for side, rgb in images.items()}

    def on_joints(self, msg: JointState) -> None:
        check = validation.joint_state(msg, position=True)
        check = check and self.gate.admit(msg.header.stamp, self.get_clock().now().nanoseconds * 1e-9)
        if not self.rejects.accept(common.JOINT_STATES, check):
            return
        if self.q is None:
            self.q = {}
            self.get_logger().info("first joint_states: rendering")
        self.q.update(zip(msg.name, map(float, msg.position)))
        if self.skew:
            self.skew.observe(msg.name, msg.velocity)
        if self.trigger == "joint_states":
            stamp = common.stamp_to_ns(msg.header.stamp)
            if stamp > self.rendered_ns:
                self.rendered_ns = stamp
                self.publish(*self.render(msg.header.stamp))

    def on_target(self, msg: PointStamped) -> None:
        # an empty frame_id is taken as base_link (the only frame the scene knows)
        check = validation.point_stamped(msg, frame_id=BASE_LINK if msg.header.frame_id else None)
        if self.rejects.accept(common.TARGET_POSITION, check):
            self.scene.set_target([msg.point.x, msg.point.y, msg.point.z])

    def on_render_timer(self) -> None:
        if self.q is None:
            return
        self.publish(*self.render(self.get_clock().now().to_msg()))

    # ---------- opencv ----------
    def open_capture(self, side: str, device: str) -> cv2.VideoCapture:
        source = int(device) if device.strip().isdigit() else device
        self.files = self.files or isinstance(source, str)
        capture = cv2.VideoCapture(source)
        if not capture.isOpened():
            self.close()
            raise ValueError(f"opencv backend: cannot open the {side} camera {device!r}")
        if isinstance(source, int):
            capture.set(cv2.CAP_PROP_FRAME_WIDTH, self.intrinsics.width)
            capture.set(cv2.CAP_PROP_FRAME_HEIGHT, self.intrinsics.height)
        return capture

    def read_frames(self) -> tuple[dict, dict[str, np.ndarray]] | None:
        """(stamps, frames): one frame of each camera, both grabbed first, then decoded, to keep
        them close in time; each stamped with the node's clock when its grab() returned (the
        frame's capture as near as OpenCV tells it). None at the end of a video (after
        restarting it when opencv.loop_video is set)."""
        stamps = {}
        for side, capture in self.captures.items():
            if not capture.grab():
                return None
            stamps[side] = self.get_clock().now().to_msg()
        frames = {side: c.retrieve()[1] for side, c in self.captures.items()}
        if all(f is not None for f in frames.values()):
            return stamps, frames
        return None

    def on_capture_timer(self) -> None:
        frames = self.read_frames()
        if frames is None and self.files and self.loop_video:
            for capture in self.captures.values():
                capture.set(cv2.CAP_PROP_POS_FRAMES, 0)
            frames = self.read_frames()
        if frames is None and not self.files:
            self.get_logger().error("no frame from a camera", throttle_duration_sec=5.0)
            return
        if frames is None:
            self.get_logger().info(f"end of the video after {self.frames_published} frames: "
                                   "stopped publishing")
            self.timer.cancel()
            self.close_captures()
            return
        stamps, frames = frames
        W, H = self.intrinsics.width, self.intrinsics.height
        images = {}
        for side, bgr in frames.items():
            if bgr.shape[1] != W or bgr.shape[0] != H:
                self.get_logger().warn(f"{side} frames are {bgr.shape[1]}x{bgr.shape[0]} px: "
                                       f"resized to {W}x{H}", once=True)
                bgr = cv2.resize(bgr, (W, H), interpolation=cv2.INTER_AREA)
            images[side] = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        self.publish(stamps, images)

    def close_captures(self) -> None:
        for capture in self.captures.values():
            capture.release()
        self.captures = {}

    # ---------- output ----------
    def publish(self, stamps, images: dict[str, np.ndarray]) -> None:
        """Both images and both CameraInfo; each eye's image and CameraInfo with its stamp
        (`stamps`: one stamp for both, or a stamp per side)."""
        messages = []
        for side, rgb in images.items():
            stamp = stamps[side] if isinstance(stamps, dict) else stamps
            # the Image as its CDR bytes (cdr): one copy of the pixels, not three
            image = cdr.encode(stamp.sec, stamp.nanosec, self.frame_ids[side], rgb, "rgb8")
            info = camera_info.camera_info(self.calibrations[side], stamp, self.frame_ids[side])
            image_pub, info_pub = self.pubs[side]
            messages += [(image_pub, image), (info_pub, info)]
        if common.publish_all(self, messages):
            self.frames_published += 1

    def close(self) -> None:
        self.close_captures()
        if self.scene is not None:
            self.scene.close()
            self.scene = None

    def destroy_node(self):
        common.closing_logger(self).info(f"{self.frames_published} stereo frames published")
        self.close()
        return super().destroy_node()


def scene_dressing(pb):
    """The SceneDressing of the pybullet.* parameter values."""
    from ..sim.dressing import Lighting, SceneDressing
    light = pb.light
    return SceneDressing(background=pb.background, background_distance=pb.background_distance,
                         floor=pb.floor, distractors=pb.distractors,
                         lighting=Lighting(direction=tuple(light.direction), color=tuple(light.color),
                                           ambient=light.ambient, diffuse=light.diffuse,
                                           specular=light.specular, drift=tuple(light.drift)))


def main(args=None):
    return common.run(StereoCamera, args)
