"""lvs_controller: u = -lambda R(j3) (V - V_d) at every new binocular state, and a servo status."""
from __future__ import annotations

import math

import numpy as np
from lvs_interfaces.msg import BinocularState, ServoStatus
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool

from ..core.control import LinearVisualServo, ServoInputs, ServoOutput, ServoParams, ServoState
from ..core.kinematics import LEG_JOINTS, REDUNDANT_JOINT
from ..core.lvs_table import load_table
from ..core.urdf_model import load_robot, share_dir
from . import common


class LvsController(Node):
    def __init__(self):
        super().__init__("lvs_controller")
        robot = common.declare(self, "robot", "hoap1", "URDF preset the table was fitted on")
        table_path = common.declare(self, "table", "",
                                    "R(j3) table YAML; empty: <share>/config/<robot>_lvs_table.yaml")
        p = ServoParams()
        params = ServoParams(
            gain=common.declare(self, "gain", p.gain, "lambda [1/s]; see docs/control.md for its choice"),
            max_velocity=tuple(common.declare(self, "max_velocity", list(p.max_velocity),
                                              "saturation of j0..j2 velocity [rad/s]")),
            converge_threshold=common.declare(self, "converge_threshold", p.converge_threshold,
                                              "CONVERGED when |V - V_d| [rad] stays under this"),
            converge_hold=common.declare(self, "converge_hold", p.converge_hold,
                                         "for this long [s] of input time"),
            stale_frames=common.declare(self, "stale_frames", p.stale_frames,
                                        "inputs older than this many camera periods halt the servo"),
            j3_margin=common.declare(self, "j3_margin", p.j3_margin,
                                     "a measured j3 this far [rad] outside the table uses its end; "
                                     "further out halts (HALTED_LIMIT)"),
            adaptive=common.declare(self, "adaptive_gain", p.adaptive,
                                    "true: lambda(|V - V_d|) of ViSP's vpAdaptiveGain instead of gain"),
            gain_at_zero=common.declare(self, "gain_at_zero", p.gain_at_zero,
                                        "adaptive: lambda at zero error [1/s]"),
            gain_at_infinity=common.declare(self, "gain_at_infinity", p.gain_at_infinity,
                                            "adaptive: lambda for a large error [1/s]"),
            slope_at_zero=common.declare(self, "slope_at_zero", p.slope_at_zero,
                                         "adaptive: |dlambda/d|V - V_d|| at zero [1/(s rad)]"))
        self.paused = common.declare(self, "start_paused", False,
                                     "start with zero commands until ~/pause is called with false")
        rate = common.declare(self, "watchdog_rate_hz", 30.0,
                              "rate [Hz] at which a halt is published when inputs stop coming")
        self.joint_names = list(common.declare(self, "joints", list(LEG_JOINTS),
                                               "names of j0, j1, j2 in commands and joint_states"))
        self.j3_name = common.declare(self, "redundant_joint", REDUNDANT_JOINT, "name of j3 in joint_states")
        path = table_path or str(share_dir() / "config" / f"{robot}_lvs_table.yaml")
        table = load_table(path, urdf_sha256=load_robot(robot).sha256)  # a bad table stops the node here
        self.servo = LinearVisualServo(table, params)
        self.inputs = ServoInputs()
        self.last_step = -math.inf
        self.source_stamp = None     # stamp of the newest binocular state: what a command answers
        self.last_state: ServoState | None = None
        self.cmd_pub = self.create_publisher(JointState, common.COMMAND, common.STREAM_QOS)
        self.status_pub = self.create_publisher(ServoStatus, common.STATUS, common.STREAM_QOS)
        self.create_subscription(BinocularState, common.BINOCULAR, self.on_binocular, common.STREAM_QOS)
        self.create_subscription(JointState, common.JOINT_STATES, self.on_joints, common.STREAM_QOS)
        self.create_service(SetBool, "~/pause", self.on_pause)
        self.period = 1.0 / rate
        self.create_timer(self.period, self.on_watchdog)
        lo, hi = table.j3_range
        self.get_logger().info(f"table {path}: j3 in [{math.degrees(lo):.0f}, {math.degrees(hi):.0f}] deg, "
                               f"gain {params.gain} 1/s")

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_joints(self, msg: JointState) -> None:
        if self.j3_name in msg.name:
            self.inputs.j3 = msg.position[msg.name.index(self.j3_name)]
            self.inputs.j3_stamp = common.stamp_to_sec(msg.header.stamp)

    def on_binocular(self, msg: BinocularState) -> None:
        i = self.inputs
        i.V, i.V_d = np.array(msg.tip), np.array(msg.target)
        i.tip_valid, i.target_valid = msg.tip_valid, msg.target_valid
        i.visual_stamp = common.stamp_to_sec(msg.header.stamp)
        self.source_stamp = msg.header.stamp
        self.step()

    def on_pause(self, request, response):
        self.paused = bool(request.data)
        if self.paused:
            self.servo.reset()    # a new run starts its convergence hold afresh
        response.success, response.message = True, "paused" if self.paused else "running"
        self.get_logger().info(f"servo {response.message} by request")
        return response

    def gain(self, error_norm: float) -> float:
        p = self.servo.params
        return p.gain_for(error_norm) if math.isfinite(error_norm) else p.gain

    def on_watchdog(self) -> None:
        if self.now() - self.last_step > 1.5 * self.period:
            self.step()

    def step(self) -> None:
        """One control step on the newest inputs. The command carries the stamp of the
        binocular state it answers (latency tracing, and the lockstep simulation's pairing of
        commands with frames); a watchdog step answers no new frame and keeps that stamp."""
        now = self.now()
        self.last_step = now
        out = self.servo.step(now, self.inputs)
        if self.paused:
            out = ServoOutput(np.zeros(3), ServoState.WAITING, out.error, out.error_norm, out.j3,
                              "paused (call ~/pause with data: false)")
        cmd = JointState(name=self.joint_names, velocity=out.command.tolist())
        if self.source_stamp is not None:
            cmd.header.stamp = self.source_stamp
        self.cmd_pub.publish(cmd)
        status = ServoStatus(state=int(out.state), state_name=out.state.name, error=out.error.tolist(),
                             error_norm=out.error_norm, j3=out.j3, gain=self.gain(out.error_norm),
                             command=out.command.tolist(), detail=out.detail)
        status.header.stamp = self.get_clock().now().to_msg()
        self.status_pub.publish(status)
        if out.state != self.last_state:
            text = out.state.name + (f": {out.detail}" if out.detail else "")
            if out.state.halted:
                self.get_logger().warning(text)
            else:
                self.get_logger().info(text)
            self.last_state = out.state


def main(args=None):
    return common.run(LvsController, args)
