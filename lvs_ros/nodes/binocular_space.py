"""binocular_space: image points + CameraInfo + camera joint angles -> V of tip and target (eq. 1-2).

Every message is validated completely before use (ros/validation.py); a bad one is counted
and warned about (rate-limited), never an exception that ends the node. Once the node has had
camera angles and both CameraInfo, a feature message it cannot turn into V (bad features,
bad or stale camera angles, a rejected CameraInfo) is answered with a BinocularState whose
points are flagged invalid (NaN), so that the controller halts at once rather than acting on
garbage, with the reason in tip_detail and target_detail ("binocular_space: ...", before the
tracker's own), which the controller's halt carries; a feature message with a bad stamp is
dropped (its stamp cannot head a state).

The camera angles paired with a feature message are those of the newest joint state stamped at
or before the image (core.history): with the eyes moving (active gaze) the newest joint state
can be a frame newer than the image, and V would mix two poses of the eyes.

The image points come from the raw (distorted) images: a camera whose CameraInfo reports a
lens distortion D has its points undistorted through K and D (cv2.undistortPoints with P = K,
core.calibration.stereo_image_vector) before eq. 2; with D = 0 they go in as they came."""
from __future__ import annotations

import math

import numpy as np
from lvs_interfaces.msg import BinocularState, StereoFeatures
from rclpy.node import Node
from sensor_msgs.msg import JointState

from ..core.binocular import binocular_from_image
from ..core.calibration import stereo_image_vector
from ..core.camera import Intrinsics, stereo_focal
from ..core.history import StampedHistory
from ..core.kinematics import CAMERA_JOINTS, LegEyeModel
from ..core.urdf_model import load_robot
from ..ros import common, parameters, schemas, validation

NAN3 = [float("nan")] * 3


class BinocularSpace(Node):
    def __init__(self):
        super().__init__("binocular_space", **parameters.NODE_OPTIONS)
        self.parameters = parameters.declare(self, schemas.BINOCULAR_SPACE, on_change=self.apply_parameters)
        v = self.parameters.values          # ParameterError (a ValueError): one line, exit 1
        self.exact, self.camera_joints = v.exact_arctan, list(v.camera_joints)
        self.bias = np.array(v.camera_angle_bias, dtype=float)
        if len(set(self.camera_joints)) != 3:
            raise ValueError(f"camera_joints = {self.camera_joints}: 3 distinct joint names")
        self.model = LegEyeModel(load_robot(v.robot))     # a missing URDF stops the node here
        self.max_age, future = v.max_input_age, v.future_tolerance
        self.gates = {  # ValueError here (a bad future_tolerance) is a one-line configuration error
            # a calibration does not go stale, and a republished one may repeat its stamp
            "left": validation.StampGate(math.inf, future, allow_repeat=True),
            "right": validation.StampGate(math.inf, future, allow_repeat=True),
            "joints": validation.StampGate(self.max_age, future),
            "features": validation.StampGate(self.max_age, future),
        }
        self.rejects = validation.RejectionLog(self.get_logger())
        self.intrinsics: dict[str, Intrinsics] = {}
        self.info_fault: dict[str, str] = {}
        self.history = StampedHistory()        # (stamp [s], eq. 1 angles before any bias)
        self.angles: np.ndarray | None = None  # the angles of the frame being converted
        self.angles_stamp = -math.inf          # [s] of the joint state the angles came from
        self.angles_fault = ""
        self.ready_once = False                # had camera angles and both CameraInfo
        self.published = self.invalid_published = 0
        self.pub = self.create_publisher(BinocularState, common.BINOCULAR, common.STREAM_QOS)
        common.subscribe_image_inputs(self, self.rejects, self.on_info, self.on_joints, self.on_features)

    def apply_parameters(self, values, changed) -> None:
        """camera_angle_bias may change at run time (a new run of an experiment)."""
        self.bias = np.array(values.camera_angle_bias, dtype=float)

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_info(self, side: str, stamp, check, intrinsics: Intrinsics | None) -> None:
        """One CameraInfo, read by common.CameraInfoReader: its stamp, its check and the
        intrinsics of a good one."""
        topic = common.LEFT_INFO if side == "left" else common.RIGHT_INFO
        if not check:   # the camera says its calibration is garbage: V of this side is unknown
            self.intrinsics.pop(side, None)
            self.info_fault[side] = f"{side} CameraInfo rejected: {check.reason}"
            self.rejects.accept(topic, check)
            return
        if not self.rejects.accept(topic, self.gates[side].admit(stamp, self.now())):
            return      # out of order or from the future: keep the last good one
        self.intrinsics[side] = intrinsics
        self.info_fault.pop(side, None)

    def on_joints(self, msg: JointState) -> None:
        check = validation.joint_state(msg, self.camera_joints, position=True)
        if not check:   # the angles are unknown until a good joint state comes
            self.angles_fault = f"joint_states rejected: {check.reason}"
            self.rejects.accept(common.JOINT_STATES, check)
            return
        if not self.rejects.accept(common.JOINT_STATES, self.gates["joints"].admit(msg.header.stamp, self.now())):
            return      # old, out of order or from the future: keep the newer angles we have
        q = dict(zip(CAMERA_JOINTS, validation.joint_values(msg, self.camera_joints)))
        # eq. 1's alpha_L, alpha_R, alpha_D (the StampGate above keeps the stamps increasing)
        self.history.add(common.stamp_to_sec(msg.header.stamp), self.model.angles_from_joints(q))
        self.angles_fault = ""

    def select_angles(self, stamp: float) -> None:
        """The camera angles (with the bias) of the newest joint state at or before `stamp` [s]."""
        found = self.history.at(stamp)
        if found is not None:
            self.angles_stamp, angles = found
            self.angles = angles + self.bias

    def not_ready(self, image_stamp: float) -> str:
        """Why V of the image stamped image_stamp [s] cannot be computed ('' when it can). The
        camera angles paired with it must not be older than max_input_age before it (the image's
        own age is the features' StampGate's)."""
        for side in ("left", "right"):
            if side not in self.intrinsics:
                return self.info_fault.get(side, f"no {side} CameraInfo yet")
        if self.angles_fault:
            return self.angles_fault
        if self.angles is None:
            return "no camera joint angles yet"
        age = image_stamp - self.angles_stamp
        if age > self.max_age:
            return f"camera joint angles are {age:.3f} s older than the image (limit {self.max_age:.3f} s)"
        return ""

    def on_features(self, msg: StereoFeatures) -> None:
        now = self.now()
        if not self.rejects.accept(common.FEATURES, self.gates["features"].admit(msg.header.stamp, now)):
            return
        self.select_angles(common.stamp_to_sec(msg.header.stamp))
        check = validation.stereo_features(msg, self.image_sizes())
        if not check:
            self.rejects.accept(common.FEATURES, check)
            fault = f"features rejected: {check.reason}"
        else:
            fault = self.not_ready(common.stamp_to_sec(msg.header.stamp))
        if fault and not self.ready_once:
            self.get_logger().warn(f"waiting for good inputs: {fault}", throttle_duration_sec=5.0)
            return
        if fault and check:     # the features are good, another input is not
            self.rejects.reject(common.BINOCULAR, f"points published invalid: {fault}")
        self.ready_once = True
        out = BinocularState(header=msg.header)
        if fault:
            out.tip, out.target, out.tip_valid, out.target_valid = NAN3, NAN3, False, False
            out.camera_angles = self.angles.tolist() if self.angles is not None else NAN3
            self.invalid_published += 1
        else:
            out.camera_angles = self.angles.tolist()
            out.tip, out.tip_valid = self.point(msg.tip, msg.tip_found)
            out.target, out.target_valid = self.point(msg.target, msg.target_found)
            # the tracker's confidence in both images: the smaller of the two (0 when not valid)
            out.tip_confidence = float(min(msg.tip_confidence)) if out.tip_valid else 0.0
            out.target_confidence = float(min(msg.target_confidence)) if out.target_valid else 0.0
        # why a point is invalid or unsure: this node's reason when it could not compute V, then
        # the tracker's; lvs_controller's halt says it
        out.tip_detail, out.target_detail = (
            "; ".join(filter(None, (f"binocular_space: {fault}" if fault else "", detail)))
            for detail in (msg.tip_detail, msg.target_detail))
        self.pub.publish(out)
        self.published += 1

    def image_sizes(self):
        if len(self.intrinsics) < 2:
            return None
        return tuple((self.intrinsics[s].width, self.intrinsics[s].height) for s in ("left", "right"))

    def point(self, uv, found) -> tuple[list[float], bool]:
        L, R = self.intrinsics["left"], self.intrinsics["right"]
        if not all(found):
            return NAN3, False
        I = stereo_image_vector(uv, L, R)
        f, f_y = stereo_focal(L, R)
        V = binocular_from_image(self.angles, *I, f=f, f_y=f_y, exact=self.exact)
        valid = bool(np.all(np.isfinite(V)))
        return (V.tolist() if valid else NAN3), valid


def main(args=None):
    return common.run(BinocularSpace, args)
