"""binocular_space: image points + CameraInfo + camera joint angles -> V of tip and target (eq. 1-2)."""
from __future__ import annotations

import numpy as np
from lvs_interfaces.msg import BinocularState, StereoFeatures
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, JointState

from ..core.binocular import binocular_from_image, image_vector
from ..core.camera import Intrinsics
from ..core.kinematics import CAMERA_JOINTS
from . import common


class BinocularSpace(Node):
    def __init__(self):
        super().__init__("binocular_space")
        self.exact = common.declare(self, "exact_arctan", False,
                                    "true: eq. 2 with arctan(X/f); false: the paper's small-angle X/f")
        self.bias = np.array(common.declare(
            self, "camera_angle_bias", [0.0, 0.0, 0.0],
            "calibration error injected on (alpha_L, alpha_R, alpha_D) as read [rad]"), dtype=float)
        self.camera_joints = list(common.declare(
            self, "camera_joints", list(CAMERA_JOINTS),
            "joint_states names of the left pan, right pan and common tilt joints"))
        self.intrinsics: dict[str, Intrinsics] = {}
        self.angles: np.ndarray | None = None
        self.pub = self.create_publisher(BinocularState, common.BINOCULAR, common.STREAM_QOS)
        # the camera's own QoS for CameraInfo, so that a change there cannot silently cut it off
        self.create_subscription(CameraInfo, common.LEFT_INFO, lambda m: self.on_info("left", m), common.IMAGE_QOS)
        self.create_subscription(CameraInfo, common.RIGHT_INFO, lambda m: self.on_info("right", m), common.IMAGE_QOS)
        self.create_subscription(JointState, common.JOINT_STATES, self.on_joints, common.STREAM_QOS)
        self.create_subscription(StereoFeatures, common.FEATURES, self.on_features, common.STREAM_QOS)
        self.add_post_set_parameters_callback(self.apply_parameters)

    def apply_parameters(self, params) -> None:
        """camera_angle_bias may change at run time (a new run of an experiment)."""
        for param in params:
            if param.name == "camera_angle_bias":
                self.bias = np.array(param.value, dtype=float)

    def on_info(self, side: str, msg: CameraInfo) -> None:
        try:
            self.intrinsics[side] = Intrinsics.from_k(msg.width, msg.height, msg.k)
        except ValueError as exc:
            self.intrinsics.pop(side, None)
            self.get_logger().error(f"{side} CameraInfo rejected: {exc}", throttle_duration_sec=5.0)

    def on_joints(self, msg: JointState) -> None:
        pos = dict(zip(msg.name, msg.position))
        if all(n in pos for n in self.camera_joints):
            self.angles = np.array([pos[n] for n in self.camera_joints]) + self.bias

    def on_features(self, msg: StereoFeatures) -> None:
        if self.angles is None or len(self.intrinsics) < 2:
            self.get_logger().warn("waiting for camera joint angles and both CameraInfo",
                                   throttle_duration_sec=5.0)
            return
        out = BinocularState(header=msg.header)
        out.camera_angles = self.angles.tolist()
        out.tip, out.tip_valid = self.point(msg.tip, msg.tip_found)
        out.target, out.target_valid = self.point(msg.target, msg.target_found)
        self.pub.publish(out)

    def point(self, uv, found) -> tuple[list[float], bool]:
        L, R = self.intrinsics["left"], self.intrinsics["right"]
        I = image_vector(*uv, L.cx, R.cx, L.cy, R.cy)
        V = binocular_from_image(self.angles, *I, f=(L.fx + R.fx) / 2, f_y=(L.fy + R.fy) / 2,
                                 exact=self.exact)
        valid = bool(all(found)) and bool(np.all(np.isfinite(V)))
        return (V.tolist() if valid else [float("nan")] * 3), valid


def main(args=None):
    return common.run(BinocularSpace, args)
