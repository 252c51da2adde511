"""lvs_controller: u = -lambda R(j3) (V - V_d) at every new binocular state, and a servo status.

With j3_control, j3 is commanded too (docs/control.md): toward j3_goal (the topic
lvs/j3_goal, std_msgs/Float64 [rad], sets it), with the feed-forward (R' V + C') dj3/dt on
j0..j2; its velocity goes in the same command message, after j0..j2.

A table whose R is implausible for the robot (core.lvs_table.implausible) stops the node at
start. The servo halts (zero commands, a reason in servo_status) while the emergency stop
lvs/estop is pressed or hoap1_bridge holds the leg for it (HALTED_ESTOP), while hoap1_bridge
holds the leg for another reason (lvs/bridge_hold: HALTED_COMMAND_CONFLICT; WAITING while a
ros2_control bridge is disarmed), while another node writes the commands or the status, or a
second node publishes joint_states (a second hoap1_bridge: HALTED_COMMAND_CONFLICT, graph
introspection, ros/writers.py), and when the run makes no progress (HALTED_NO_PROGRESS,
core.control.ProgressMonitor). It reports CONVERGED only on features the tracker is sure of
(BinocularState's tip_confidence and target_confidence at least min_converge_confidence): under
it the servo keeps servoing, RUNNING with the reason in the status's detail.

Each step takes j3 (R(j3)) from the newest joint state stamped at or before the binocular
state it answers (core.history), as binocular_space pairs the camera angles with the image:
the newest joint state may already be a frame newer."""
from __future__ import annotations

import math

import numpy as np
from lvs_interfaces.msg import BinocularState, BridgeHold, ServoStatus
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64
from std_srvs.srv import SetBool

from ..core.control import LinearVisualServo, ServoInputs, ServoParams, ServoState
from ..core.history import StampedHistory
from ..core.kinematics import LegEyeModel
from ..core.lvs_table import TableError, implausible, load_table
from ..core.urdf_model import load_robot, share_dir
from ..ros import common, parameters, schemas, validation, writers

# [s] a stamp may be ahead of this node's clock: /clock and the data travel on separate topics,
# so in the lockstep simulation an input can arrive a frame before the clock that covers it.
FUTURE_TOLERANCE = 0.1
J3_GOAL = "lvs/j3_goal"     # std_msgs/Float64 [rad]
# a setpoint: reliable (one message must not be lost), the newest only
GOAL_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE)


class LvsController(Node):
    def __init__(self):
        super().__init__("lvs_controller", **parameters.NODE_OPTIONS)
        self.parameters = parameters.declare(self, schemas.LVS_CONTROLLER)   # ParameterError: exit 1
        v = self.parameters.values
        params = schemas.LVS_CONTROLLER.build(ServoParams, v)
        self.joint_names, self.j3_name = list(v.joints), v.redundant_joint
        path = v.table or str(share_dir() / "config" / f"{v.robot}_lvs_table.yaml")
        robot = load_robot(v.robot)
        table = load_table(path, urdf_sha256=robot.sha256)  # a bad table stops the node here
        reason = implausible(table, LegEyeModel(robot))
        if reason:
            raise TableError(f"{path}: {reason}")
        j3_limit = robot.joint(self.j3_name).velocity
        if params.j3_max_velocity > j3_limit:
            raise ValueError(f"j3_max_velocity = {params.j3_max_velocity} rad/s exceeds the URDF's velocity "
                             f"limit of {self.j3_name}, {j3_limit} rad/s")
        self.servo = LinearVisualServo(table, params)
        self.servo.paused = v.start_paused
        self.inputs = ServoInputs()
        self.j3_history = StampedHistory()    # (stamp [s], j3 [rad]): the j3 an image was taken at
        self.last_step = -math.inf
        self.source_stamp = None     # stamp of the newest binocular state: what a command answers
        self.last_state: ServoState | None = None
        # Garbage and stamps from the future or out of order are dropped here; whether an
        # input is too old to servo on is the servo's own rule (stale_frames).
        self.rejects = validation.RejectionLog(self.get_logger())
        self.gates = {"joints": validation.StampGate(math.inf, FUTURE_TOLERANCE),
                      "binocular": validation.StampGate(math.inf, FUTURE_TOLERANCE)}
        self.cmd_pub = self.create_publisher(JointState, common.COMMAND, common.STREAM_QOS)
        self.status_pub = self.create_publisher(ServoStatus, common.STATUS, common.STREAM_QOS)
        self.create_subscription(BinocularState, common.BINOCULAR, validation.guarded(
            self.on_binocular, self.rejects, common.BINOCULAR), common.STREAM_QOS)
        self.create_subscription(JointState, common.JOINT_STATES, validation.guarded(
            self.on_joints, self.rejects, common.JOINT_STATES), common.STREAM_QOS)
        self.create_service(SetBool, "~/pause", self.on_pause)
        self.create_subscription(Float64, J3_GOAL, validation.guarded(
            self.on_j3_goal, self.rejects, J3_GOAL), GOAL_QOS)
        self.create_subscription(Bool, common.ESTOP, validation.guarded(
            self.on_estop, self.rejects, common.ESTOP), common.ESTOP_QOS)
        self.create_subscription(BridgeHold, common.BRIDGE_HOLD, validation.guarded(
            self.on_bridge_hold, self.rejects, common.BRIDGE_HOLD), common.LATCHED_QOS)
        me = self.get_fully_qualified_name()
        self.writers = writers.WriterWatch(self, [writers.Rule(common.COMMAND, me),
                                                  writers.Rule(common.STATUS, me),
                                                  writers.Rule(common.JOINT_STATES, None)])
        self.period = 1.0 / v.watchdog_rate_hz
        self.create_timer(self.period, self.on_watchdog)
        lo, hi = table.j3_range
        self.get_logger().info(f"table {path}: j3 in [{math.degrees(lo):.0f}, {math.degrees(hi):.0f}] deg, "
                               f"gain {params.gain} 1/s" + (" (adaptive)" if params.adaptive else "")
                               + (f"; j3 under control, goal {math.degrees(self.servo.j3_goal):.1f} deg, "
                                  f"at most {params.j3_max_velocity} rad/s, feed-forward "
                                  f"{'on' if params.feed_forward else 'off'}" if params.j3_control else ""))

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_joints(self, msg: JointState) -> None:
        check = validation.joint_state(msg, [self.j3_name], position=True)
        check = check and self.gates["joints"].admit(msg.header.stamp, self.now())
        if not self.rejects.accept(common.JOINT_STATES, check):
            return
        self.inputs.j3 = float(validation.joint_values(msg, [self.j3_name])[0])
        self.inputs.j3_stamp = common.stamp_to_sec(msg.header.stamp)
        # the gate lets an older stamp in when the clock went back: the history starts again
        self.j3_history.add(self.inputs.j3_stamp, self.inputs.j3, restart=True)

    def on_binocular(self, msg: BinocularState) -> None:
        if not self.rejects.accept(common.BINOCULAR, self.gates["binocular"].admit(msg.header.stamp, self.now())):
            return    # old, repeated or from the future: the servo's stale rule halts if nothing good follows
        i = self.inputs
        self.source_stamp = msg.header.stamp
        check = validation.binocular_state(msg)
        i.rejected = "" if self.rejects.accept(common.BINOCULAR, check) else check.reason
        if i.rejected:       # a safe halt answers this frame
            self.step()
            return
        i.V, i.V_d = np.array(msg.tip), np.array(msg.target)
        i.tip_valid, i.target_valid = msg.tip_valid, msg.target_valid
        i.tip_detail, i.target_detail = msg.tip_detail, msg.target_detail
        i.tip_confidence, i.target_confidence = msg.tip_confidence, msg.target_confidence
        i.visual_stamp = common.stamp_to_sec(msg.header.stamp)
        # j3 of the newest joint state at or before the image, as binocular_space pairs the
        # camera angles: the newest can already be a frame newer (in lockstep, depending on the
        # machine's load), and R(j3) would differ by the held joint's tremor
        found = self.j3_history.at(i.visual_stamp)
        if found is not None:
            i.j3_stamp, i.j3 = found
        self.step()

    def on_j3_goal(self, msg: Float64) -> None:
        ok = math.isfinite(msg.data)
        if not self.rejects.accept(J3_GOAL, validation.Check(ok, "" if ok else f"j3 goal {msg.data!r} is not finite")):
            return
        goal = self.servo.set_j3_goal(msg.data)
        self.get_logger().info(f"j3 goal {math.degrees(goal):.2f} deg"
                               + ("" if goal == msg.data else f" (asked {math.degrees(msg.data):.2f}, "
                                  "clipped to the table's range)")
                               + ("" if self.servo.params.j3_control else " (j3_control is off: not used)"))

    def on_estop(self, msg: Bool) -> None:
        self.inputs.estop = bool(msg.data)

    def on_bridge_hold(self, msg: BridgeHold) -> None:
        self.inputs.bridge_hold, self.inputs.bridge_hold_detail = int(msg.reason), msg.detail

    def on_pause(self, request, response):
        self.servo.paused = bool(request.data)
        if self.servo.paused:
            self.servo.reset()    # a new run starts its convergence hold afresh
        response.success, response.message = True, "paused" if self.servo.paused else "running"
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
        self.inputs.conflict = self.writers.check()
        out = self.servo.step(now, self.inputs)
        if self.servo.params.j3_control:
            cmd = JointState(name=self.joint_names + [self.j3_name],
                             velocity=out.command.tolist() + [float(out.j3_command)])
        else:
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
