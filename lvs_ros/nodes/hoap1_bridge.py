"""hoap1_bridge: joint velocity commands -> the robot, with joint limits and a command timeout.

Backends: `pybullet` (the URDF robot in physics, integrated at pybullet.physics_rate_hz) and
`ros2_control` (Float64MultiArray to a forward command controller of a real robot).

The parameters only one backend reads are under its name (pybullet.*, ros2_control.*;
schemas.HOAP1_BRIDGE).

The pybullet backend owns the simulated clock (as Gazebo does). With pybullet.clock: lockstep
it publishes rosgraph_msgs/Clock on /clock, and the physics advances one camera period at a
time, once the command that answers an earlier frame has come back (sim/lockstep.py; a wait
longer than pybullet.lockstep_timeout counts as a missed frame): a run's outcome does not
depend on how busy the machine is. Every other node of the simulated graph runs with
use_sim_time. With pybullet.clock: realtime the physics follows the wall clock. The service
~/reset (lvs_interfaces/Reset) puts the robot back at pybullet.start_positions, with the cameras on
pybullet.fixate_point and pybullet.joint_offsets, as those parameters are at the call: a new
run without restarting the graph.

A command may carry j3's velocity after j0..j2 (lvs_controller's j3_control); the guard cuts it
at the URDF's limits as the others. In PyBullet j3 is velocity-driven while its command is not
zero and held at its position otherwise (as before: a command without j3 leaves it held). The
ros2_control backend still sends j0..j2 only.

Active gaze (nodes/active_gaze.py): velocity commands of the camera joints (left pan,
right pan, common tilt) on lvs/gaze_command get the same guard as the leg's (the URDF's velocity
and position limits, command_timeout). In PyBullet the cameras stay position-held and the held
position follows the guarded velocity; with pybullet.lockstep_await_gaze each lockstep frame
also waits for the gaze command answering frame n - d, so a gaze run repeats frame for frame.
ros2_control sends them to ros2_control.gaze_controller (none by default: then they are refused,
said once, and the eyes hold still).

Who may move the leg. Commands are executed from one writer: the node named by command_source
(gaze_command_source for the cameras). The bridge watches the publishers of the command topics
and of joint_states (graph introspection, ros/writers.py; at every command and every 0.1 s):
a writer that is not the source, a second writer (a second lvs_controller), or a second
publisher of joint_states (a second hoap1_bridge) holds the leg and the cameras (zero
velocity) with the reason named on /diagnostics for as long as it lasts. command_source: any
executes every writer's commands (a teleop tool; unsafe). A command stamped more than
command_future_tolerance ahead of the bridge's clock is refused. The emergency stop lvs/estop
(std_msgs/Bool, transient-local) zeroes every command from the moment it is true until it is
false again AND ~/reset is called. With the ros2_control backend the bridge starts disarmed and
sends the robot nothing until ~/enable (std_srvs/SetBool) is called with data: true.
/diagnostics: the state, commands taken and refused by reason, steps the guard cut at a
limit, and the command source, once a second; lvs/bridge_hold (lvs_interfaces/BridgeHold,
latched): why the leg is held (ESTOP, DISARMED, COMMAND_CONFLICT with a detail; NONE when it
is not), at every change."""
from __future__ import annotations

import math
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PointStamped
from lvs_interfaces.msg import BridgeHold
from lvs_interfaces.srv import Reset
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64MultiArray
from std_srvs.srv import SetBool

from ..core.joint_guard import CommandGuard, JointLimits, check_guard_params, safe_velocity
from ..core.kinematics import CAMERA_JOINTS, LEG_JOINTS, REDUNDANT_JOINT, LegEyeModel, WorkspaceError
from ..core.urdf_model import load_robot, urdf_path
from ..sim.lockstep import Lockstep
from ..ros import common, parameters, schemas, validation, writers

TIP_TRUTH = "lvs/sim/tip_position"       # geometry_msgs/PointStamped, simulation ground truth
JOINTS_TRUTH = "lvs/sim/joint_states"     # sensor_msgs/JointState, true angles (no offsets)


class Hoap1Bridge(Node):
    def __init__(self):
        super().__init__("hoap1_bridge", **parameters.NODE_OPTIONS)
        self.parameters = parameters.declare(self, schemas.HOAP1_BRIDGE)   # ParameterError: exit 1
        v = self.parameters.values
        pb = v.pybullet
        self.backend, robot, self.timeout = v.backend, v.robot, v.command_timeout
        self.physics_rate, self.clock_mode = pb.physics_rate_hz, pb.clock
        self.lockstep_timeout, self.real_time_factor = pb.lockstep_timeout, pb.real_time_factor
        self.offsets = np.array(pb.joint_offsets, dtype=float)
        self.robot_names = list(v.ros2_control.joint_name_map)
        self.robot_gaze_names = list(v.ros2_control.gaze_joint_name_map)
        self.margin, self.deceleration = v.joint_limit_margin, v.limit_deceleration
        self.period = 1.0 / v.publish_rate_hz

        self.model = LegEyeModel(load_robot(robot))
        self.leg_names = list(LEG_JOINTS)
        self.all_leg = self.leg_names + [REDUNDANT_JOINT]
        # the guarded joints: j0..j2 and j3 (a command without j3 gives it 0)
        self.limits = JointLimits.from_robot(self.model.robot, self.all_leg)   # ValueError: exit 1
        self.leg_limits = JointLimits.from_robot(self.model.robot, self.leg_names)
        # the guard's step: a physics step (pybullet), a command period (ros2_control)
        step = 1.0 / self.physics_rate if self.backend == "pybullet" else self.period
        check_guard_params(self.limits, step, self.margin, self.deceleration)
        self.guard = CommandGuard(len(self.all_leg), self.timeout)
        # the cameras (active gaze): guarded as the leg, on their own command topic
        self.gaze_names = list(CAMERA_JOINTS)
        self.gaze_limits = JointLimits.from_robot(self.model.robot, self.gaze_names)
        check_guard_params(self.gaze_limits, step, self.margin, self.deceleration)
        self.gaze_guard = CommandGuard(len(self.gaze_names), self.timeout)
        self.newest_gaze_ns = -1
        self.gaze_refused_said = False
        self.newest_command_ns = -1     # stamp of the newest image a command answered
        self.pending: list = []         # lockstep jitter: (stamp, u) not yet in effect
        self.rejects = validation.RejectionLog(self.get_logger())
        self.future_tolerance = v.command_future_tolerance
        self.counts = {"commands_taken": 0, "refused_malformed": 0, "refused_future_stamp": 0,
                       "refused_conflict": 0, "refused_estop": 0, "refused_disarmed": 0,
                       "gaze_commands_taken": 0, "limit_cut_steps": 0, "conflicts": 0}
        self.estop = False              # lvs/estop is true
        self.estop_latched = False      # pressed since the last ~/reset
        self.armed = self.backend == "pybullet"     # ros2_control: disarmed until ~/enable
        source = {k: None if x == writers.ANY else writers.qualified(x)
                  for k, x in (("leg", v.command_source), ("gaze", v.gaze_command_source))}
        self.command_source = v.command_source
        self.writers = writers.WriterWatch(self, [
            writers.Rule(common.COMMAND, source["leg"], single=source["leg"] is not None),
            writers.Rule(common.GAZE_COMMAND, source["gaze"], single=source["gaze"] is not None),
            writers.Rule(common.JOINT_STATES, self.get_fully_qualified_name())])
        self.conflict = ""
        self.positions: dict[str, float] = {}
        self.lockstep: Lockstep | None = None
        self.state_pub = self.create_publisher(JointState, common.JOINT_STATES, common.STREAM_QOS)
        self.create_subscription(JointState, common.COMMAND, validation.guarded(
            self.on_command, self.rejects, common.COMMAND), common.STREAM_QOS)
        self.create_subscription(JointState, common.GAZE_COMMAND, validation.guarded(
            self.on_gaze, self.rejects, common.GAZE_COMMAND), common.STREAM_QOS)
        self.create_subscription(Bool, common.ESTOP, validation.guarded(
            self.on_estop, self.rejects, common.ESTOP), common.ESTOP_QOS)
        self.hold_pub = self.create_publisher(BridgeHold, common.BRIDGE_HOLD, common.LATCHED_QOS)
        self.announced: tuple | None = None
        self.create_timer(0.1, self.check_writers)
        common.publish_counts(self, lambda: self.counts, status=self.diagnostic_status)
        if self.backend == "pybullet":
            from ..sim.physics import RobotPhysics
            self.physics = RobotPhysics(str(urdf_path(robot)), 1.0 / self.physics_rate, self.leg_names,
                                        gravity=pb.gravity, massless_links=self.model.robot.massless_links)
            self.truth_pub = self.create_publisher(PointStamped, TIP_TRUTH, common.STREAM_QOS)
            self.true_state_pub = self.create_publisher(JointState, JOINTS_TRUTH, common.STREAM_QOS)
            self.create_service(Reset, "~/reset", self.on_reset)
            if self.clock_mode == "lockstep":
                frame_rate = pb.frame_rate_hz
                self.lockstep = Lockstep(period_ns=int(round(1e9 / frame_rate)),
                                         delay_frames=pb.lockstep_delay_frames,
                                         jitter_frames=pb.lockstep_jitter_frames,
                                         jitter_seed=pb.lockstep_jitter_seed,
                                         sources=("gaze",) if pb.lockstep_await_gaze else ())
                self.substeps = max(1, int(round(self.physics_rate / frame_rate)))
                self.clock_pub = self.create_publisher(Clock, "/clock", common.STREAM_QOS)
                self.answered_once = False
                self.wall_of_step = time.monotonic()
                tick = self.lockstep_timeout / 4.0
                if self.real_time_factor > 0:
                    tick = min(tick, 0.5 / (frame_rate * self.real_time_factor))
                self.create_timer(tick, self.on_lockstep_timer)
            else:   # realtime
                self.sim_time = self.now()
                self.create_timer(self.period, self.on_sim_timer)
            point = self.reset_robot()
            self.get_logger().info(f"pybullet {robot}, {self.clock_mode}: start "
                                   f"{np.round(np.degrees(self.start), 1).tolist()} deg, "
                                   f"cameras fixate {np.round(point, 3).tolist()} m")
            if self.lockstep is not None:
                self.publish_frame()
        else:   # ros2_control
            rc = v.ros2_control
            self.cmd_pub = self.create_publisher(Float64MultiArray, f"{rc.controller}/commands", common.STREAM_QOS)
            self.gaze_pub = self.create_publisher(Float64MultiArray, f"{rc.gaze_controller}/commands",
                                                  common.STREAM_QOS) if rc.gaze_controller else None
            self.create_subscription(JointState, rc.robot_joint_states, validation.guarded(
                self.on_robot_states, self.rejects, rc.robot_joint_states), common.STREAM_QOS)
            self.create_service(Reset, "~/reset", self.on_clear)
            self.create_service(SetBool, "~/enable", self.on_enable)
            self.create_timer(self.period, self.on_ros2_control_timer)
            self.get_logger().info("ros2_control: disarmed, nothing is sent to the robot until "
                                   "~/enable is called with data: true")

    def now(self) -> float:
        """The bridge's time [s]: simulated in lockstep, the node's clock otherwise."""
        if self.lockstep is not None:
            return self.lockstep.stamp_ns() * 1e-9
        return self.get_clock().now().nanoseconds * 1e-9

    def stamp(self):
        if self.lockstep is None:
            return self.get_clock().now().to_msg()
        return common.stamp_from_ns(self.lockstep.stamp_ns())

    # ---------- who may move the leg ----------
    def hold(self) -> tuple[int, str]:
        """Why no command is executed now: a BridgeHold reason and its detail (NONE, "" when
        they are)."""
        if self.estop_latched:
            return BridgeHold.ESTOP, "emergency stop" + ("" if self.estop else " released: call ~/reset")
        if self.conflict:
            return BridgeHold.COMMAND_CONFLICT, self.conflict
        if not self.armed:
            return BridgeHold.DISARMED, "disarmed: call ~/enable with data: true"
        return BridgeHold.NONE, ""

    def hold_reason(self) -> str:
        """hold()'s detail: why no command is executed now ("" when they are)."""
        return self.hold()[1]

    def announce_hold(self) -> None:
        """lvs/bridge_hold (latched) when the hold changed: lvs_controller halts with it,
        so that a leg the bridge holds is not the servo's lack of progress."""
        hold = self.hold()
        if hold != self.announced:
            self.announced = hold
            msg = BridgeHold(reason=hold[0], detail=hold[1])
            msg.header.stamp = self.stamp()
            common.publish_all(self, [(self.hold_pub, msg)])

    def check_writers(self) -> str:
        """The writers of the command topics and joint_states (ros/writers.py); a conflict
        holds the leg (safe_velocity) while it lasts, said when it starts and ends."""
        reason = self.writers.check()
        if reason != self.conflict:
            if reason:
                self.counts["conflicts"] += 1
                self.get_logger().error(f"holding the leg: {reason}")
            else:
                self.get_logger().info(f"writer conflict over ({self.conflict}): commands are executed again")
            self.conflict = reason
        self.announce_hold()
        return reason

    def on_estop(self, msg: Bool) -> None:
        pressed = bool(msg.data)
        if pressed and not self.estop_latched:
            self.get_logger().error("emergency stop: every command zeroed until it is released and "
                                    "~/reset is called")
        elif not pressed and self.estop:
            self.get_logger().warning("emergency stop released: call ~/reset to take commands again")
        self.estop = pressed
        self.estop_latched = self.estop_latched or pressed
        self.announce_hold()

    def clear_latches(self) -> str:
        """~/reset: the e-stop latch (if it is released) and every latched stamp from beyond
        the bridge's clock; returns why not ("" when cleared)."""
        if self.estop:
            return "the emergency stop is still pressed (publish false on lvs/estop first)"
        self.estop_latched = False
        now_ns = int(round(self.now() * 1e9))
        self.newest_command_ns = min(self.newest_command_ns, now_ns)
        self.newest_gaze_ns = min(self.newest_gaze_ns, now_ns)
        self.announce_hold()
        return ""

    def on_clear(self, request, response):
        """ros2_control's ~/reset: clear_latches() only (the robot is not moved)."""
        reason = self.clear_latches()
        response.success = not reason
        response.message = f"reset refused: {reason}" if reason else "reset: latches cleared"
        self.get_logger().info(response.message)
        return response

    def on_enable(self, request, response):
        self.armed = bool(request.data)
        self.guard = CommandGuard(len(self.all_leg), self.timeout)     # no command from before
        self.gaze_guard = CommandGuard(len(self.gaze_names), self.timeout)
        self.announce_hold()
        response.success, response.message = True, "armed" if self.armed else "disarmed"
        self.get_logger().warning(f"{response.message} by request")
        return response

    def diagnostic_status(self):
        code, reason = self.hold()
        level = DiagnosticStatus.OK if code == BridgeHold.NONE else \
            DiagnosticStatus.WARN if code == BridgeHold.DISARMED else DiagnosticStatus.ERROR
        return level, f"holding the leg: {reason}" if reason else "executing commands", {
            "state": "holding" if reason else "running", "hold_reason": reason,
            "command_source": self.command_source,
            "gaze_command_source": self.parameters.values.gaze_command_source}

    def refuse(self, msg, topic: str, kind: str) -> str:
        """The kind of refusal of a command ("" if none): its stamp from the future, or no
        command executed now (hold_reason); counted, and said (rate-limited) with the reason."""
        check = validation.stamp_age(msg.header.stamp, self.now(), math.inf, self.future_tolerance)
        if not check:
            self.counts["refused_future_stamp"] += 1
            self.rejects.accept(topic, check)
            return "future_stamp"
        if self.check_writers():
            self.counts["refused_conflict"] += 1
            return "conflict"
        reason = self.hold_reason()
        if reason:
            key = "refused_estop" if self.estop_latched else "refused_disarmed"
            self.counts[key] += 1
            return key
        self.counts[kind] += 1
        return ""

    def on_command(self, msg: JointState) -> None:
        names = self.all_leg if REDUNDANT_JOINT in msg.name else self.leg_names
        check = validation.joint_command(msg, names)
        ok = self.rejects.accept(common.COMMAND, check)
        if not ok:
            self.counts["refused_malformed"] += 1
        refused = self.refuse(msg, common.COMMAND, "commands_taken") if ok else ""
        if refused == "future_stamp":
            return      # its stamp is neither taken nor an answer of the lockstep
        u = validation.joint_values(msg, names, "velocity") if ok and not refused \
            else np.zeros(len(names))  # malformed or refused: stop
        if len(u) < len(self.all_leg):
            u = np.append(u, 0.0)    # no j3 velocity: j3 is held
        # Only a command that answers a newer image (or carries no stamp, as a teleop tool's)
        # re-arms command_timeout: the controller's watchdog repeats the last one with its old
        # stamp while inputs are missing, and must not keep a leg moving on a dead camera.
        # In lockstep the timeout runs from the simulated time of the image the command answers
        # (the last good input), not from its arrival one frame later: the leg stops within
        # command_timeout of the last good image. With a modelled loop delay of d > 1 frames
        # the command is due (d - 1) frames later, and the timeout runs from then. On the wall
        # clock, from the arrival (the stamp may come from another host's clock).
        stamp = common.stamp_to_ns(msg.header.stamp)
        # In lockstep a command acts from frame k + d (+ jitter) on, k the frame it answers. A
        # step that waits for no answer (the frames n < d after a reset) is taken at a timer
        # tick or the next answer's arrival, so the answer to frame n itself may already be
        # here: it waits (step_frame) instead of acting a frame early, on the machine's load.
        if self.lockstep is not None and stamp > self.newest_command_ns and (
                self.lockstep.jitter_frames > 0 or self.lockstep.effect_frame(stamp) > self.lockstep.frame):
            self.newest_command_ns = stamp
            self.pending.append((stamp, u))     # in effect from its (jittered) frame (step_frame)
        elif stamp == 0 or stamp > self.newest_command_ns or not np.any(u):
            self.newest_command_ns = max(self.newest_command_ns, stamp)
            self.guard.set(self.received_at(stamp), u)
        # Even a refused command answers its frame (the leg was stopped for it).
        if self.lockstep is not None and self.lockstep.answer(common.stamp_to_ns(msg.header.stamp)):
            self.answered_once = True
            if self.lockstep.ready() and self.paced():
                self.step_frame(missed=False)

    def received_at(self, stamp: int) -> float:
        """When a command answering the image stamped `stamp` [ns] counts as received, for its
        command_timeout [s]: in lockstep the frame it is due (on_command), else its arrival."""
        received = self.now()
        if self.lockstep is not None and stamp > 0:
            due = stamp + max(0, self.lockstep.delay_frames - 1) * self.lockstep.period_ns
            received = min(received, due * 1e-9)
        return received

    def on_gaze(self, msg: JointState) -> None:
        """A camera velocity command (active gaze): guarded as a leg command, with the same
        timing rules; in lockstep it answers its frame for pybullet.lockstep_await_gaze."""
        check = validation.joint_command(msg, self.gaze_names)
        ok = self.rejects.accept(common.GAZE_COMMAND, check)
        refused = self.refuse(msg, common.GAZE_COMMAND, "gaze_commands_taken") if ok else ""
        if refused == "future_stamp":
            return
        u = validation.joint_values(msg, self.gaze_names, "velocity") if ok and not refused \
            else np.zeros(len(self.gaze_names))
        if self.backend == "ros2_control" and self.gaze_pub is None and np.any(u) and not self.gaze_refused_said:
            self.gaze_refused_said = True
            self.get_logger().warning("gaze commands came, but ros2_control.gaze_controller is empty: "
                                      "the cameras are not commanded")
        stamp = common.stamp_to_ns(msg.header.stamp)
        if stamp == 0 or stamp > self.newest_gaze_ns or not np.any(u):
            self.newest_gaze_ns = max(self.newest_gaze_ns, stamp)
            self.gaze_guard.set(self.received_at(stamp), u)
        if self.lockstep is not None and "gaze" in self.lockstep.sources and \
                self.lockstep.answer_from("gaze", stamp) and self.lockstep.ready() and self.paced():
            self.step_frame(missed=False)

    def gaze_velocity(self, now: float, dt: float, q) -> np.ndarray:
        """The camera joints' guarded velocities for the next dt [s] from positions q [rad]
        (zero while the bridge holds: hold_reason)."""
        if self.hold_reason():
            return np.zeros(len(self.gaze_names))
        return safe_velocity(np.asarray(q, dtype=float), self.gaze_guard.velocity(now), self.gaze_limits,
                             dt, self.margin, self.deceleration)

    def safe_velocity(self, now: float, dt: float, leg_only: bool = False) -> np.ndarray:
        """The command for the next dt [s]: the newest one until command_timeout, within the
        URDF's velocity limits and braking before joint_limit_margin (zero where a joint
        position is unknown); j0..j2 and j3, or j0..j2 only (leg_only: ros2_control). Zero
        while the bridge holds (hold_reason)."""
        names, limits = (self.leg_names, self.leg_limits) if leg_only else (self.all_leg, self.limits)
        if self.hold_reason():
            return np.zeros(len(names))
        wanted = self.guard.velocity(now)[:len(names)]
        q = np.array([self.positions.get(n, np.nan) for n in names])
        u = safe_velocity(q, wanted, limits, dt, self.margin, self.deceleration)
        if not np.array_equal(u, wanted):
            self.counts["limit_cut_steps"] += 1
        return u

    def step_physics(self, u, now: float, dt: float) -> None:
        """One physics step of dt [s] with u (j0..j2, j3) [rad/s]: j3 velocity-driven while its
        velocity is not zero, held at its position from when it stopped otherwise. The cameras'
        held positions move by the guarded gaze command first."""
        held = [self.physics.held_position(n) for n in self.gaze_names]
        for name, q, v in zip(self.gaze_names, held, self.gaze_velocity(now, dt, held)):
            if v:
                self.physics.hold_at(name, q + v * dt)
        moving = u[3] != 0.0
        self.physics.drive(REDUNDANT_JOINT, velocity_driven=moving)
        self.physics.step(u if moving else u[:3])

    # ---------- pybullet ----------
    def reset_robot(self) -> np.ndarray:
        """Put the robot at pybullet.start_positions and the cameras on pybullet.fixate_point
        (the parameters as they are now); returns the fixation point [m]."""
        pb = self.parameters.values.pybullet      # validated by the schema at start-up and on change
        self.start = [float(x) for x in pb.start_positions]
        fixate = [float(x) for x in pb.fixate_point]
        self.neck = [float(x) for x in pb.neck_positions]
        self.offsets = np.array(pb.joint_offsets, dtype=float)
        q0 = dict(zip(self.all_leg, self.start))
        point = np.array(fixate) if any(fixate) else self.model.tip_position(self.start[:3], self.start[3])
        aL, aR, aD = self.model.fixation_angles(point, neck=self.neck)
        q0.update(self.model.camera_angles(aL, aR, aD, neck=self.neck))
        self.physics.drive(REDUNDANT_JOINT, velocity_driven=False)     # j3 held again
        self.physics.reset(q0)
        self.guard = CommandGuard(len(self.all_leg), self.timeout)   # no command of the previous run
        # newest_gaze_ns stays, as newest_command_ns: a camera command from before the reset
        # (still in flight) must not move the eyes of the new run
        self.gaze_guard = CommandGuard(len(self.gaze_names), self.timeout)
        self.pending = []
        self.positions = self.physics.positions()
        return point

    def on_reset(self, request, response):
        reason = self.clear_latches()
        if reason:
            response.success, response.message = False, f"reset refused: {reason}"
            self.get_logger().error(response.message)
            return response
        try:
            point = self.reset_robot()
        except (ValueError, WorkspaceError) as exc:
            response.success, response.message = False, f"reset refused: {exc}"
            self.get_logger().error(response.message)
            return response
        if self.lockstep is not None:
            self.lockstep.restart()
            self.wall_of_step = time.monotonic()
            self.publish_frame()
        response.success = True
        # the stamp of the new run's first frame, exactly (lvs_ros.experiments.graph_session reads
        # it: frames of the old pose may still be in flight with later stamps than it has seen)
        if self.lockstep is not None:
            response.first_frame_stamp = self.stamp()
        response.message = (f"reset to {np.round(np.degrees(self.start), 2).tolist()} deg, cameras "
                            f"fixate {np.round(point, 4).tolist()} m, at t = {self.now():.3f} s")
        self.get_logger().info(response.message)
        return response

    def paced(self) -> bool:
        """pybullet.real_time_factor allows the next step now."""
        if self.real_time_factor <= 0:
            return True
        T = self.lockstep.period_ns * 1e-9
        return time.monotonic() - self.wall_of_step >= T / self.real_time_factor

    def on_lockstep_timer(self) -> None:
        waited = time.monotonic() - self.wall_of_step
        if self.lockstep.ready():
            if self.paced():
                self.step_frame(missed=False)
        elif waited >= self.lockstep_timeout:
            # No answer in time: the frame is missed (before the graph first answers, the
            # leg is still and time just runs on, one period per timeout / 4).
            self.step_frame(missed=self.answered_once)
        elif not self.answered_once and waited >= self.lockstep_timeout / 4.0:
            self.step_frame(missed=False)

    def take_effective_command(self) -> None:
        """Lockstep: the newest pending command whose (jittered) frame has come goes to the
        guard, its timeout running from one frame before it came into effect (as for a
        command that came in time: from the frame before it is due)."""
        ready = [(s, u) for s, u in self.pending if self.lockstep.effect_frame(s) <= self.lockstep.frame]
        if not ready:
            return
        stamp, u = max(ready, key=lambda c: c[0])
        self.pending = [c for c in self.pending if c[0] > stamp]
        due = self.lockstep.stamp_ns(self.lockstep.effect_frame(stamp) - 1)
        self.guard.set(min(self.now(), due * 1e-9), u)

    def step_frame(self, missed: bool) -> None:
        """Advance the physics by one camera period and publish the new frame's state."""
        if self.pending:
            self.take_effective_command()
        dt = self.lockstep.period_ns * 1e-9 / self.substeps
        t0 = self.now()
        for i in range(self.substeps):
            self.positions = self.physics.positions()
            self.step_physics(self.safe_velocity(t0 + i * dt, dt), t0 + i * dt, dt)
        self.lockstep.advance(missed)
        if missed and self.lockstep.missed in (1, 10, 100) or missed and self.lockstep.missed % 1000 == 0:
            self.get_logger().warning(f"{self.lockstep.missed} frame(s) stepped without their command "
                                      f"(none within {self.lockstep_timeout:g} s)")
        self.wall_of_step = time.monotonic()
        self.publish_frame()

    def publish_frame(self) -> None:
        """/clock, then joint_states (as the encoders report them), the true joint states
        the cameras render and the true tip, all with the frame's stamp."""
        self.clock_pub.publish(Clock(clock=self.stamp()))
        self.publish_pybullet_states()

    def on_sim_timer(self) -> None:
        now = self.now()
        steps = min(int(round((now - self.sim_time) * self.physics_rate)), int(self.physics_rate))
        dt = 1.0 / self.physics_rate
        for _ in range(max(steps, 0)):
            self.positions = self.physics.positions()
            self.step_physics(self.safe_velocity(now, dt), now, dt)
        self.sim_time += steps * dt if steps > 0 else 0.0
        if now - self.sim_time > 1.0:   # fell far behind (machine paused): do not catch up
            self.sim_time = now
        self.publish_pybullet_states()

    def publish_pybullet_states(self) -> None:
        self.positions = self.physics.positions()
        velocities = self.physics.velocities()
        stamp = self.stamp()
        self.publish_states(self.positions, velocities, stamp=stamp)
        # The ground truth only for someone who listens (experiments, tests, a bag): at 100 Hz
        # its two messages and the tip's kinematics were a fifth of this node's work.
        if self.true_state_pub.get_subscription_count():
            self.publish_states(self.positions, velocities, self.true_state_pub, with_offsets=False,
                                stamp=stamp)
        if not self.truth_pub.get_subscription_count():
            return
        tip = self.model.tip_position([self.positions[n] for n in self.leg_names],
                                      self.positions[REDUNDANT_JOINT])
        truth = PointStamped()
        truth.header.stamp = stamp
        truth.header.frame_id = "base_link"
        truth.point.x, truth.point.y, truth.point.z = map(float, tip)
        self.truth_pub.publish(truth)

    # ---------- ros2_control ----------
    def on_robot_states(self, msg: JointState) -> None:
        check = validation.joint_state(msg, self.robot_names, position=True)
        if not self.rejects.accept("robot joint_states", check):
            self.positions = {}      # unknown positions: the guard holds the leg still
            return
        ours = dict(zip(self.robot_names, self.all_leg))
        ours.update(zip(self.robot_gaze_names, self.gaze_names))
        self.positions = {ours.get(n, n): q for n, q in zip(msg.name, msg.position)}
        self.publish_states(self.positions, {})

    def on_ros2_control_timer(self) -> None:
        if not self.armed:
            return      # disarmed: nothing is sent
        if not all(n in self.positions for n in self.leg_names):
            self.get_logger().warn("no robot joint_states yet: not commanding", throttle_duration_sec=5.0)
            return
        u = self.safe_velocity(self.now(), self.period, leg_only=True)
        self.cmd_pub.publish(Float64MultiArray(data=[float(v) for v in u]))
        if self.gaze_pub is not None:   # zeros where a camera position is unknown (safe_velocity)
            q = [self.positions.get(n, np.nan) for n in self.gaze_names]
            u = self.gaze_velocity(self.now(), self.period, q)
            self.gaze_pub.publish(Float64MultiArray(data=[float(v) for v in u]))

    def publish_states(self, positions: dict, velocities: dict, publisher=None,
                       with_offsets: bool = True, stamp=None) -> None:
        """joint_states as the encoders report them: the true angles plus pybullet.joint_offsets."""
        names = list(positions)
        pos = [positions[n] for n in names]
        if with_offsets:
            for k, n in enumerate(self.all_leg):
                if n in positions:
                    pos[names.index(n)] += float(self.offsets[k])
        msg = JointState(name=names, position=pos, velocity=[velocities.get(n, 0.0) for n in names])
        msg.header.stamp = stamp if stamp is not None else self.get_clock().now().to_msg()
        (publisher or self.state_pub).publish(msg)

    def destroy_node(self):
        if getattr(self, "physics", None) is not None:
            self.physics.close()
        return super().destroy_node()


def main(args=None):
    return common.run(Hoap1Bridge, args)
