"""stereo_camera: the left and right camera images with their CameraInfo, one stamp per pair.

Backends: `pybullet` renders the URDF robot posed by joint_states and a red target (the
simulation); `opencv` reads two cv2.VideoCapture devices or video files (a real rig, or a
recording). The CameraInfo of both backends is the pinhole of the width, height and
vertical_fov parameters with no distortion: right for the simulation, a placeholder for a
real rig, which needs its calibrated K (and undistorted images) for sub-pixel work.
"""
from __future__ import annotations

import array
import math

import cv2
import numpy as np
import rclpy.logging
from geometry_msgs.msg import PointStamped
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image, JointState

from ..core.camera import Intrinsics
from ..core.fit import region_centre
from ..core.kinematics import BASE_LINK, OPTICAL_FRAMES
from ..core.urdf_model import UrdfError, urdf_path
from . import common

# Parameters that may change while the node runs; the others are read once at start.
RUNTIME_PARAMETERS = {"target_xyz", "use_sim_time"}


class StereoCamera(Node):
    def __init__(self):
        super().__init__("stereo_camera")
        self.backend = common.declare(self, "backend", "pybullet", "pybullet | opencv")
        robot = common.declare(self, "robot", "hoap1", "pybullet: URDF preset name or .urdf path")
        rate = common.declare(self, "rate_hz", 30.0, "frame rate [Hz] (trigger: timer)")
        self.trigger = common.declare(
            self, "trigger", "timer",
            "pybullet: timer (render at rate_hz on the node's clock) | joint_states (render "
            "each joint_states message with a newer stamp, stamped with it: the lockstep "
            "simulation, where the bridge publishes one per camera period)")
        width = common.declare(self, "width", 320, "image width [px]")
        height = common.declare(self, "height", 240, "image height [px]")
        vfov = common.declare(self, "vertical_fov", 1.0,
                              "vertical field of view [rad] of the pinhole in CameraInfo (and of "
                              "the rendering); 1.0 keeps Table 2's region in view when the "
                              "cameras fixate its centre")
        target = common.declare(self, "target_xyz", [0.0, 0.0, 0.0],
                                "pybullet: red target centre in base_link [m] (settable at "
                                "runtime; also set by the target topic); all zero: the centre "
                                "of Table 2's region of this robot")
        target_shape = common.declare(self, "target_shape", "ring",
                                      "pybullet: 'ring' (red beads facing the cameras, the tip "
                                      "marker fits in its hole) or 'sphere'")
        target_radius = common.declare(self, "target_radius", 0.0,
                                       "pybullet: ring or sphere radius [m]; 0: twice (ring) or "
                                       "once (sphere) the URDF tip marker's radius")
        self.frame_ids = {
            "left": common.declare(self, "left_frame_id", OPTICAL_FRAMES["left"],
                                   "header.frame_id of the left image and CameraInfo"),
            "right": common.declare(self, "right_frame_id", OPTICAL_FRAMES["right"],
                                    "header.frame_id of the right image and CameraInfo"),
        }
        devices = {
            "left": self.declare_device("left_device", "0",
                                        "opencv: left camera, a device index ('0') or a video file path"),
            "right": self.declare_device("right_device", "1",
                                         "opencv: right camera, a device index ('1') or a video file path"),
        }
        self.loop_video = common.declare(self, "loop_video", True,
                                         "opencv: restart video files at their end (false: stop)")

        self.frames_published = 0
        self.rendered_ns = -1           # trigger joint_states: newest stamp rendered
        self.q: dict[str, float] | None = None
        self.scene = None
        self.captures: dict[str, cv2.VideoCapture] = {}
        self.files = False  # opencv: the sources are video files, not live devices
        self.timer = None
        if not (rate > 0 and width > 0 and height > 0 and 0 < vfov < math.pi):
            self.fail(f"need rate_hz > 0, width and height > 0 and 0 < vertical_fov < pi; got "
                      f"{rate}, {width}, {height}, {vfov}")
        self.intrinsics = Intrinsics.from_vertical_fov(width, height, vfov)
        self.pubs = {
            "left": (self.create_publisher(Image, common.LEFT_IMAGE, common.IMAGE_QOS),
                     self.create_publisher(CameraInfo, common.LEFT_INFO, common.IMAGE_QOS)),
            "right": (self.create_publisher(Image, common.RIGHT_IMAGE, common.IMAGE_QOS),
                      self.create_publisher(CameraInfo, common.RIGHT_INFO, common.IMAGE_QOS)),
        }
        if self.backend == "pybullet":
            from ..sim.scene import StereoScene
            try:
                self.scene = StereoScene(urdf_path(robot), self.intrinsics, target_radius,
                                         target_shape=target_shape)
                if not any(target):  # all zero: the middle of Table 2's region of this robot
                    target = region_centre(self.scene.model).tolist()
                self.scene.set_target(self.checked_xyz(target))
            except (UrdfError, RuntimeError, ValueError) as exc:
                self.fail(f"pybullet backend: {exc}")
            self.create_subscription(JointState, common.JOINT_STATES, self.on_joints, common.STREAM_QOS)
            self.create_subscription(PointStamped, common.TARGET_POSITION, self.on_target,
                                     common.STREAM_QOS)
            if self.trigger == "timer":
                self.create_timer(1.0 / rate, self.on_render_timer)
            elif self.trigger != "joint_states":
                self.fail(f"unknown trigger {self.trigger!r} (timer | joint_states)")
            timing = f"{rate:g} Hz" if self.trigger == "timer" else "a frame per joint_states"
            self.get_logger().info(
                f"pybullet {robot}: {width}x{height} px, vertical fov {math.degrees(vfov):.1f} deg, "
                f"{timing}, target {np.round(self.scene.target_position, 4).tolist()} m "
                f"({target_shape} of radius {self.scene.target_radius:g} m); waiting for {common.JOINT_STATES}")
        elif self.backend == "opencv":
            for side, device in devices.items():
                self.captures[side] = self.open_capture(side, device)
            self.timer = self.create_timer(1.0 / rate, self.on_capture_timer)
            self.get_logger().info(f"opencv: {devices['left']!r} | {devices['right']!r} as "
                                   f"{width}x{height} px at {rate:g} Hz")
        else:
            self.fail(f"unknown backend {self.backend!r} (pybullet | opencv)")
        self.add_on_set_parameters_callback(self.check_parameters)
        self.add_post_set_parameters_callback(self.apply_parameters)

    def declare_device(self, name: str, default: str, description: str) -> str:
        """A string parameter that also takes `-p left_device:=0` (an integer) as '0'."""
        self.declare_parameter(name, default, ParameterDescriptor(description=description,
                                                                  dynamic_typing=True))
        return str(self.get_parameter(name).value)

    def fail(self, message: str):
        """A configuration the node cannot run with: say why and exit non-zero."""
        self.get_logger().fatal(message)
        self.close()
        raise SystemExit(1)

    # ---------- pybullet ----------
    @staticmethod
    def checked_xyz(value) -> list[float]:
        xyz = [float(v) for v in value]
        if len(xyz) != 3 or not all(math.isfinite(v) for v in xyz):
            raise ValueError(f"target_xyz must be 3 finite numbers [m], got {list(value)}")
        return xyz

    def check_parameters(self, params) -> SetParametersResult:
        for param in params:
            if param.name not in RUNTIME_PARAMETERS:
                return SetParametersResult(successful=False,
                                           reason=f"{param.name} is read at start only")
            if param.name == "target_xyz":
                try:
                    self.checked_xyz(param.value)
                except (TypeError, ValueError) as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def apply_parameters(self, params) -> None:
        for param in params:
            if param.name == "target_xyz" and self.scene is not None:
                self.scene.set_target(self.checked_xyz(param.value))

    def on_joints(self, msg: JointState) -> None:
        if len(msg.position) != len(msg.name):
            self.get_logger().error("joint_states without one position per name: ignored",
                                    throttle_duration_sec=5.0)
            return
        if self.q is None:
            self.q = {}
            self.get_logger().info("first joint_states: rendering")
        self.q.update(zip(msg.name, map(float, msg.position)))
        if self.trigger == "joint_states":
            stamp = common.stamp_to_ns(msg.header.stamp)
            if stamp > self.rendered_ns:
                self.rendered_ns = stamp
                self.publish(msg.header.stamp, dict(zip(("left", "right"), self.scene.render(self.q))))

    def on_target(self, msg: PointStamped) -> None:
        if msg.header.frame_id not in ("", BASE_LINK):
            self.get_logger().error(f"target in frame {msg.header.frame_id!r} ignored: only "
                                    f"{BASE_LINK} is supported", throttle_duration_sec=5.0)
            return
        try:
            self.scene.set_target(self.checked_xyz((msg.point.x, msg.point.y, msg.point.z)))
        except ValueError as exc:
            self.get_logger().error(f"target ignored: {exc}", throttle_duration_sec=5.0)

    def on_render_timer(self) -> None:
        if self.q is None:
            return
        stamp = self.get_clock().now().to_msg()
        left, right = self.scene.render(self.q)
        self.publish(stamp, {"left": left, "right": right})

    # ---------- opencv ----------
    def open_capture(self, side: str, device: str) -> cv2.VideoCapture:
        source = int(device) if device.strip().isdigit() else device
        self.files = self.files or isinstance(source, str)
        capture = cv2.VideoCapture(source)
        if not capture.isOpened():
            self.fail(f"opencv backend: cannot open the {side} camera {device!r}")
        if isinstance(source, int):
            capture.set(cv2.CAP_PROP_FRAME_WIDTH, self.intrinsics.width)
            capture.set(cv2.CAP_PROP_FRAME_HEIGHT, self.intrinsics.height)
        return capture

    def read_frames(self) -> dict[str, np.ndarray] | None:
        """One frame of each camera: both grabbed first, then decoded, to keep them close in
        time. None at the end of a video (after restarting it when loop_video is set)."""
        if all(c.grab() for c in self.captures.values()):
            frames = {side: c.retrieve()[1] for side, c in self.captures.items()}
            if all(f is not None for f in frames.values()):
                return frames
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
        stamp = self.get_clock().now().to_msg()
        W, H = self.intrinsics.width, self.intrinsics.height
        images = {}
        for side, bgr in frames.items():
            if bgr.shape[1] != W or bgr.shape[0] != H:
                self.get_logger().warn(f"{side} frames are {bgr.shape[1]}x{bgr.shape[0]} px: "
                                       f"resized to {W}x{H}", once=True)
                bgr = cv2.resize(bgr, (W, H), interpolation=cv2.INTER_AREA)
            images[side] = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        self.publish(stamp, images)

    def close_captures(self) -> None:
        for capture in self.captures.values():
            capture.release()
        self.captures = {}

    # ---------- output ----------
    def publish(self, stamp, images: dict[str, np.ndarray]) -> None:
        """Both images and both CameraInfo with the one stamp of this frame."""
        K = self.intrinsics
        messages = []
        for side, rgb in images.items():
            image = Image(height=K.height, width=K.width, encoding="rgb8", is_bigendian=0,
                          step=3 * K.width)
            image.header.stamp = stamp
            image.header.frame_id = self.frame_ids[side]
            image.data = array.array("B", np.ascontiguousarray(rgb, dtype=np.uint8).tobytes())
            info = CameraInfo(height=K.height, width=K.width, distortion_model="plumb_bob",
                              d=[0.0] * 5, k=K.k, r=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                              p=K.p)
            info.header = image.header
            image_pub, info_pub = self.pubs[side]
            messages += [(image_pub, image), (info_pub, info)]
        try:
            for pub, msg in messages:
                pub.publish(msg)
        except Exception:
            # Ctrl-C shuts the context down while a frame renders: not an error.
            if self.context.ok():
                raise
            return
        self.frames_published += 1

    def close(self) -> None:
        self.close_captures()
        if self.scene is not None:
            self.scene.close()
            self.scene = None

    def destroy_node(self):
        # After Ctrl-C the context is down and the node logger's rosout publisher with it.
        logger = self.get_logger() if self.context.ok() else \
            rclpy.logging.get_logger(self.get_logger().name + ".shutdown")
        logger.info(f"{self.frames_published} stereo frames published")
        self.close()
        return super().destroy_node()


def main(args=None):
    return common.run(StereoCamera, args)
