"""active_gaze: image points + CameraInfo + camera joint angles -> camera joint velocities that
fixate the midpoint of the tip and the target (the law is core/gaze.py).

One lvs/gaze_command (sensor_msgs/JointState: the camera joints' velocities) answers every
feature message and carries its stamp, as lvs_controller's command does: hoap1_bridge guards it
with the URDF's limits and, in the lockstep simulation with pybullet.lockstep_await_gaze, waits
for it. The servo needs nothing from this node: binocular_space adds the camera angles to the
image term (eq. 2), so V and V_d stay what they are while the eyes turn. The image points are
undistorted through each CameraInfo's K and D first, as binocular_space does.

A bad or stale input, or nothing seen, answers with zeros: the eyes hold still. With `active`
false every answer is zeros (the cameras hold still, the graph keeps its pace)."""
from __future__ import annotations

import math

import numpy as np
from lvs_interfaces.msg import StereoFeatures
from rclpy.node import Node
from sensor_msgs.msg import JointState

from ..core.calibration import stereo_image_vector
from ..core.camera import Intrinsics, stereo_focal
from ..core.gaze import GazeParams, GazeState, SeenPoint, gaze_goal, gaze_velocity
from ..core.history import StampedHistory
from ..core.kinematics import CAMERA_JOINTS, LegEyeModel
from ..core.urdf_model import load_robot
from ..ros import common, parameters, schemas, validation


class ActiveGaze(Node):
    def __init__(self):
        super().__init__("active_gaze", **parameters.NODE_OPTIONS)
        self.parameters = parameters.declare(self, schemas.ACTIVE_GAZE, on_change=self.apply_parameters)
        v = self.parameters.values          # ParameterError (a ValueError): one line, exit 1
        self.apply_parameters(v, set())
        self.camera_joints = list(v.camera_joints)
        if len(set(self.camera_joints)) != 3:
            raise ValueError(f"camera_joints = {self.camera_joints}: 3 distinct joint names")
        self.model = LegEyeModel(load_robot(v.robot))     # a missing URDF stops the node here
        self.lower, self.upper = self.model.camera_angle_limits()    # eq. 1 angles
        self.max_age = v.max_input_age
        self.gates = {"joints": validation.StampGate(self.max_age, v.future_tolerance),
                      "features": validation.StampGate(self.max_age, v.future_tolerance),
                      "left": validation.StampGate(math.inf, v.future_tolerance, allow_repeat=True),
                      "right": validation.StampGate(math.inf, v.future_tolerance, allow_repeat=True)}
        self.rejects = validation.RejectionLog(self.get_logger())
        self.intrinsics: dict[str, Intrinsics] = {}
        self.history = StampedHistory()        # (stamp [s], eq. 1 camera angles)
        self.angles: np.ndarray | None = None  # those of the frame being answered
        self.angles_stamp = -math.inf
        self.state: GazeState | None = None
        self.answered = 0
        self.pub = self.create_publisher(JointState, common.GAZE_COMMAND, common.STREAM_QOS)
        common.subscribe_image_inputs(self, self.rejects, self.on_info, self.on_joints, self.on_features)
        common.publish_counts(self, lambda: {"gaze_commands": self.answered})
        self.get_logger().info(f"gaze {'on' if v.active else 'off'}: gain {v.gain} 1/s, at most "
                               f"{v.max_velocity} rad/s, cameras {self.camera_joints}")

    def apply_parameters(self, values, changed) -> None:
        self.active = bool(values.active)
        self.params = schemas.ACTIVE_GAZE.build(GazeParams, values)

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_info(self, side: str, stamp, check, intrinsics: Intrinsics | None) -> None:
        """One CameraInfo, read by common.CameraInfoReader (see binocular_space.on_info)."""
        topic = common.LEFT_INFO if side == "left" else common.RIGHT_INFO
        if not check:
            self.intrinsics.pop(side, None)      # this side's calibration is unknown: hold still
            self.rejects.accept(topic, check)
            return
        if self.rejects.accept(topic, self.gates[side].admit(stamp, self.now())):
            self.intrinsics[side] = intrinsics

    def on_joints(self, msg: JointState) -> None:
        check = validation.joint_state(msg, self.camera_joints, position=True)
        if not check:
            self.history.clear()        # the angles are unknown until a good joint state comes
            self.rejects.accept(common.JOINT_STATES, check)
            return
        if self.rejects.accept(common.JOINT_STATES, self.gates["joints"].admit(msg.header.stamp, self.now())):
            q = dict(zip(CAMERA_JOINTS, validation.joint_values(msg, self.camera_joints)))
            self.history.add(common.stamp_to_sec(msg.header.stamp), self.model.angles_from_joints(q))

    def on_features(self, msg: StereoFeatures) -> None:
        now = self.now()
        if not self.rejects.accept(common.FEATURES, self.gates["features"].admit(msg.header.stamp, now)):
            return      # no stamp to answer with
        u = np.zeros(3)
        # the angles the image was taken at: the newest joint state at or before its stamp
        found = self.history.at(common.stamp_to_sec(msg.header.stamp))
        self.angles_stamp, self.angles = found if found is not None else (-math.inf, None)
        # No image bounds here (binocular_space checks them): a ring target's centre, fitted to
        # the part of the ring still in the image, may lie outside it, and is still where to look.
        check = validation.stereo_features(msg)
        # the angles no older than max_input_age before the image (its own age: the StampGate's)
        fresh = self.angles is not None and common.stamp_to_sec(msg.header.stamp) - self.angles_stamp <= self.max_age
        if self.rejects.accept(common.FEATURES, check) and len(self.intrinsics) == 2 and fresh:
            u = self.velocity(msg)
        out = JointState(name=self.camera_joints, velocity=[float(x) for x in u])
        out.header.stamp = msg.header.stamp
        self.pub.publish(out)
        self.answered += 1

    def velocity(self, msg: StereoFeatures) -> np.ndarray:
        """The camera joint velocities [rad/s] for one frame (joint order: camera_joints)."""
        L, R = self.intrinsics["left"], self.intrinsics["right"]
        f, f_y = stereo_focal(L, R)

        def seen(uv, found):
            return SeenPoint(tuple(stereo_image_vector(uv, L, R)), tuple(found))

        goal, state = gaze_goal(seen(msg.tip, msg.tip_found), seen(msg.target, msg.target_found),
                                self.angles, f, f_y)
        if state != self.state:
            self.get_logger().info(f"gaze: {state.name}")
            self.state = state
        if not self.active:
            return np.zeros(3)
        d_alpha = gaze_velocity(self.angles, goal, self.params, self.lower, self.upper)
        return self.model.camera_joint_rates(d_alpha)


def main(args=None):
    return common.run(ActiveGaze, args)
