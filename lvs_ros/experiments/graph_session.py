"""Runs through the real node graph on simulated time: the graph is started once, each run is
set up through the nodes' parameters and the bridge's ~/reset service, and judged by what the
graph published. Used by `lvs demo`, `lvs sweep --graph` and the graph tests.

A run, in the lockstep graph (hoap1_bridge pybullet.clock: lockstep, pybullet.real_time_factor 0):
  1. pause the controller (zero commands; its convergence hold restarts),
  2. set the target (stereo_camera pybullet.target_xyz), the camera-angle bias (binocular_space)
     and the start pose, fixation point and joint offsets (hoap1_bridge pybullet.start_positions,
     pybullet.fixate_point, pybullet.joint_offsets), then ~/reset,
  3. wait for the first tracked frame of the new pose, unpause, and follow the run until the
     tracked image error stayed below converge_px in both images for converge_hold + hold
     seconds of simulated time, or `seconds` passed.
Times are simulated seconds from the frame the servo first answered running (t = 0 is the frame
its first command was computed from, as in core.simulate).
"""
from __future__ import annotations

import atexit
import dataclasses
import math
import pathlib
import signal
import threading
import time

import numpy as np

from ..launcher import Graph
from ..process import flat_params, merge_params
from .scenarios import RunSpec

CONVERGE_PX = 0.5        # [px] in both images, as the in-process model (core.simulate)
CONVERGE_HOLD = 0.3      # [s]
START_FRAMES = 3         # commands after the servo's first unpaused status to wait for its first running answer


@dataclasses.dataclass
class RunResult:
    label: str
    j3_deg: float
    converged: bool                 # the image error reached converge_px and held it
    final_error_px: float           # tracked, max over both images [px]
    final_error_mm: float           # true 3-D tip-target distance [mm]
    time_to_converge_s: float | None  # simulated [s] from the servo's first frame to the start of the hold
    duration_s: float               # simulated [s]
    frames: int                     # tracked stereo frames of the run
    final_state: str                # the controller's last ServoStatus state
    final_detail: str               # its detail (why it halted, why it does not converge)
    halts: dict                     # HALTED_* state: how many times the servo entered it
    initial_error_px: float
    initial_error_mm: float
    start_deg: list
    target_xyz_m: list
    camera_bias_deg: list
    joint_offsets_deg: list
    wall_s: float                   # wall time of the run [s]
    # joint limits as the URDF gives them, over the run (true joint states of the simulation,
    # commands as lvs_controller sent them): the largest |velocity| / limit, and the frames
    # with a joint past a position limit
    max_velocity_ratio: float = 0.0
    max_command_ratio: float = 0.0
    limit_violations: int = 0
    trajectory: list = dataclasses.field(default_factory=list)   # [t, x, y, z] true tip
    image_errors: list = dataclasses.field(default_factory=list)  # [t, tracked error px]
    bag: str | None = None

    def summary(self) -> dict:
        d = dataclasses.asdict(self)
        d.pop("trajectory")
        d.pop("image_errors")
        return d


def image_error_px(features) -> float:
    """Largest of the left and right image distances between tip and target points [px]."""
    if features is None or not (all(features.tip_found) and all(features.target_found)):
        return float("nan")
    d = np.array(features.tip) - np.array(features.target)
    return float(max(math.hypot(d[0], d[2]), math.hypot(d[1], d[3])))


# The exception of a Ctrl-C or SIGTERM not yet seen by the session's loops. Python raises it
# wherever the main thread is when the signal comes; inside a finalizer (rclpy's
# Future.__del__, run by the garbage collector during spin_once) it is printed as "Exception
# ignored in ..." and lost, and the session would spin on for good.
# The handlers also keep it here, and GraphSession._spin_once raises it again.
_PENDING: list = []


def _interrupted(signum, frame):
    _PENDING[:] = [KeyboardInterrupt()]
    raise KeyboardInterrupt


def _terminated(signum, frame):
    _PENDING[:] = [SystemExit(128 + signum)]
    raise SystemExit(128 + signum)


def _take_over(signum, default, handler):
    """Install handler for signum, only from the main thread and over Python's own `default`
    action; returns the handler to restore, or None (left alone)."""
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signum) is not default:
        return None
    return signal.signal(signum, handler)


def _stop_on_sigterm():
    """SIGTERM (kill, a CI timeout) raises SystemExit, so that the session's close() stops the
    graph's nodes instead of leaving them running without their parent."""
    return _take_over(signal.SIGTERM, signal.SIG_DFL, _terminated)


def _remember_sigint():
    """Ctrl-C raises KeyboardInterrupt as Python's default handler does, and is remembered
    (_PENDING) in case a finalizer swallows it."""
    return _take_over(signal.SIGINT, signal.default_int_handler, _interrupted)


def refusal(exe: str, name: str, reason: str) -> str:
    """"<name>: <reason>" of a refused set_parameters; for a name the node's schema does not
    declare (rclpy refuses it before any callback of the node, as "Invalid access to undeclared
    parameter(s)"), with the schema's nearest name: an old un-namespaced name gets its new one."""
    from ..ros.schemas import SCHEMAS
    schema = SCHEMAS.get(exe)
    if schema is None or name in schema:
        return f"{name}: {reason}"
    return f"{name}: {reason} ({schema.unknown(name)})"


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class GraphSession:
    """The simulated graph as separate processes, and a monitor node of this process's own."""

    def __init__(self, log_dir, robot: str = "hoap1", rate_hz: float = 30.0,
                 overrides: dict | None = None, startup_timeout: float = 60.0, realtime: bool = False,
                 graph: str = "sim", gaze: bool = False):
        """realtime: the graph's wall-clock variant (its `realtime` overrides) instead of
        lockstep; the run's times are then wall-clock stamps. graph: a graph name
        (config/<graph>_graph.yaml) or a graph file's path. overrides: {executable: {name:
        value}}, names dotted (pybullet.lockstep_delay_frames) or nested, as Graph takes them.
        gaze: with the graph's active gaze (the active_gaze node drives the cameras; its
        parameters are settable as the other nodes', set_parameters("active_gaze", ...))."""
        import rclpy
        from rclpy.signals import SignalHandlerOptions
        from rclpy.executors import SingleThreadedExecutor
        from geometry_msgs.msg import PointStamped
        from lvs_interfaces.msg import ServoStatus, StereoFeatures
        from rcl_interfaces.srv import SetParameters
        from lvs_interfaces.srv import Reset
        from std_srvs.srv import SetBool
        from ..ros import common
        from sensor_msgs.msg import JointState
        from ..nodes.hoap1_bridge import JOINTS_TRUTH, TIP_TRUTH
        base = {
            "hoap1_bridge": {"robot": robot, "pybullet.frame_rate_hz": rate_hz,
                             "pybullet.real_time_factor": 0.0},
            "stereo_camera": {"robot": robot, "rate_hz": rate_hz},
            "binocular_space": {"robot": robot},
            "blob_tracker": {"robot": robot},
            "lvs_controller": {"robot": robot, "start_paused": True},
        }
        for exe, params in (overrides or {}).items():
            base[exe] = merge_params(base.get(exe), params)
        self.rclpy = rclpy
        self.rate_hz = float(rate_hz)
        self.log_dir = pathlib.Path(log_dir)
        if gaze:
            base["active_gaze"] = merge_params({"robot": robot}, base.get("active_gaze"))
        self.gaze = gaze
        self.graph = Graph(graph, self.log_dir, base, realtime=realtime, gaze=gaze).start()
        self._sigterm = _stop_on_sigterm()
        self._sigint = _remember_sigint()
        self.context = rclpy.context.Context()
        # no rclpy signal handlers: Ctrl-C raises KeyboardInterrupt in the caller, and close()
        # (by `with`, or at exit) stops the nodes, which run in process sessions of their own
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node("lvs_run_monitor", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._closed = False
        atexit.register(self.close)      # also without `with`: an uncaught Ctrl-C or SIGTERM
        n = self.node
        self.status = None
        self.features = None
        self.tip = None
        self.tip_stamp_ns = -1
        self.on_frame = None              # called with each StereoFeatures during a run
        self.on_state = None
        self.on_tip = None
        self.on_joints = None              # called with each true JointState during a run
        self.on_command = None
        n.create_subscription(ServoStatus, common.STATUS, self._status, common.RECORD_QOS)
        n.create_subscription(PointStamped, TIP_TRUTH, self._tip, common.RECORD_QOS)
        n.create_subscription(StereoFeatures, common.FEATURES, self._features, common.RECORD_QOS)
        n.create_subscription(JointState, JOINTS_TRUTH,
                              lambda m: self.on_joints and self.on_joints(m), common.RECORD_QOS)
        n.create_subscription(JointState, common.COMMAND,
                              lambda m: self.on_command and self.on_command(m), common.RECORD_QOS)
        self.pause_client = n.create_client(SetBool, "/lvs_controller/pause")
        self.reset_client = n.create_client(Reset, "/hoap1_bridge/reset")
        self.param_clients = {exe: n.create_client(SetParameters, f"/{exe}/set_parameters")
                              for exe in ("hoap1_bridge", "stereo_camera", "binocular_space")
                              + (("active_gaze",) if gaze else ())}
        try:
            self.wait_until(lambda: self.features is not None and self.status is not None
                            and self.tip is not None, startup_timeout, "the graph to come up")
        except BaseException:
            self.close()
            raise

    # ---------- plumbing ----------
    def _status(self, msg):
        self.status = msg
        if self.on_state is not None:
            self.on_state(msg)

    def _tip(self, msg):
        self.tip = np.array([msg.point.x, msg.point.y, msg.point.z])
        self.tip_stamp_ns = _ns(msg.header.stamp)
        if self.on_tip is not None:
            self.on_tip(msg)

    def _features(self, msg):
        self.features = msg
        if self.on_frame is not None:
            self.on_frame(msg)

    def check_alive(self) -> None:
        dead = self.graph.dead()
        if dead:
            names = ", ".join(f"{p.name} (status {p.proc.returncode})" for p in dead)
            raise RuntimeError(f"node died: {names}\n" + "\n".join(self.graph.tail(p) for p in dead))

    def _spin_once(self, timeout_sec: float) -> None:
        """executor.spin_once; a Ctrl-C or SIGTERM that a finalizer swallowed meanwhile is
        raised here (_PENDING)."""
        try:
            self.executor.spin_once(timeout_sec=timeout_sec)
        except (KeyboardInterrupt, SystemExit):
            _PENDING.clear()
            raise
        if _PENDING:
            raise _PENDING.pop()

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self._spin_once(min(0.01, max(0.0, end - time.monotonic())))

    def wait_until(self, predicate, timeout: float, what: str) -> None:
        """Spin the monitor node until predicate() is true; RuntimeError after `timeout` [s,
        wall] ("timed out after ... waiting for <what>") or as soon as a node of the graph
        died."""
        end = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > end:
                raise RuntimeError(f"timed out after {timeout:g} s waiting for {what}")
            self.check_alive()
            self._spin_once(0.02)

    def call(self, client, request, what: str, timeout: float = 30.0):
        """The response of a service call (client: one of the monitor node's clients), once
        the service is there (wait_until, up to `timeout` [s] for each of the two waits)."""
        self.wait_until(client.service_is_ready, timeout, f"the service of {what}")
        future = client.call_async(request)
        self.wait_until(future.done, timeout, what)
        return future.result()

    def set_parameters(self, exe: str, values: dict) -> None:
        """Set parameters of a node of the graph (names dotted or nested, flat_params);
        RuntimeError naming each refused one and why (a name the node does not declare, an
        old un-namespaced one among them: with the nearest declared name)."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        values = flat_params(values)
        request = SetParameters.Request(parameters=[Parameter(k, value=v).to_parameter_msg()
                                                    for k, v in values.items()])
        result = self.call(self.param_clients[exe], request, f"{exe} set_parameters")
        refused = [refusal(exe, k, r.reason) for k, r in zip(values, result.results) if not r.successful]
        if refused:
            raise RuntimeError(f"{exe} refused " + "; ".join(refused))

    def pause(self, paused: bool) -> None:
        from std_srvs.srv import SetBool
        self.call(self.pause_client, SetBool.Request(data=paused), "lvs_controller pause")

    def reset_to(self, spec: RunSpec, model) -> int:
        """Pause the servo, set spec's target, camera bias, start pose, start fixation and joint
        offsets, and reset the bridge; returns the newest stamp [ns] that is not of the new pose."""
        from lvs_interfaces.srv import Reset
        self.pause(True)
        self.set_parameters("stereo_camera", {"pybullet.target_xyz": [float(v) for v in spec.target_xyz]})
        self.set_parameters("binocular_space", {"camera_angle_bias": [float(v) for v in spec.camera_bias]})
        self.set_parameters("hoap1_bridge", {
            "pybullet.start_positions": [*map(float, spec.start), float(spec.j3)],
            "pybullet.fixate_point": [float(v) for v in spec.fixation_point(model)],
            "pybullet.joint_offsets": [float(v) for v in spec.joint_offsets]})
        reset_after = max(self.tip_stamp_ns, _ns(self.features.header.stamp))
        result = self.call(self.reset_client, Reset.Request(), "hoap1_bridge reset")
        if not result.success:
            raise RuntimeError(result.message)
        # frames of the old pose still in flight can be stamped later than what this monitor has
        # seen: the bridge says the stamp of the new pose's first frame
        first = _ns(result.first_frame_stamp)
        return reset_after if first == 0 else max(reset_after, first - 1)

    # ---------- one run ----------
    def run(self, spec: RunSpec, model, seconds: float = 10.0, hold: float = 0.0,
            converge_px: float = CONVERGE_PX, converge_hold: float = CONVERGE_HOLD,
            stall_timeout: float = 60.0, before_start=None, progress=None) -> RunResult:
        """One run; before_start() is called once the new pose is tracked, before unpausing
        (e.g. to check that a recorder is ready)."""
        wall0 = time.monotonic()
        reset_after = self.reset_to(spec, model)
        # Every frame, command and true tip of the new pose is followed, also while the unpause
        # request is in flight (the graph runs on meanwhile), and the servo's first running
        # answer may be to a frame older than the newest this monitor has seen
        record = _RunRecord(reset_after, int(round(1e9 / self.rate_hz)), model, converge_px, converge_hold)
        record.ends(hold, seconds)
        self.on_frame, self.on_state, self.on_tip = record.frame, record.state, record.tip
        self.on_joints, self.on_command = record.true_joints, record.command
        try:
            self.wait_until(lambda: _ns(self.features.header.stamp) > reset_after
                            and self.tip_stamp_ns > reset_after, stall_timeout, "the first frame after the reset")
            if before_start is not None:
                before_start()
            record.unpausing(_ns(self.features.header.stamp))
            self._follow(record, stall_timeout, progress)
        finally:
            self.on_frame = self.on_state = self.on_tip = self.on_joints = self.on_command = None
        self.pause(True)
        return self._result(spec, record, wall0)

    def _follow(self, record: "_RunRecord", stall_timeout: float, progress) -> None:
        """Unpause the servo and spin until the record is done (it converged and held, or ran
        out of simulated time: record.ends); RuntimeError when the frames stop or a node died."""
        self.pause(False)
        while not record.done:
            self._spin_once(0.05)
            if time.monotonic() - record.last_new > stall_timeout:
                raise RuntimeError(f"no new frame for {stall_timeout:g} s (simulated t = {record.t:.2f} s)")
            self.check_alive()
            if progress is not None:
                progress(record.t, self.status)
        # the run ends at its last counted frame, not where the graph is once the pause comes
        # back (it runs on meanwhile, for as long as the request takes): no frame is counted
        # from here, and the true tip of that frame may still be on its way
        self.on_frame = self.on_state = None
        self.wait_until(record.tip_known, stall_timeout, "the true tip of the run's last frame")

    def _result(self, spec: RunSpec, record: "_RunRecord", wall0: float) -> RunResult:
        """The run's RunResult: the record's counts, the graph's final state."""
        target = np.asarray(spec.target_xyz, float)
        e_px0, tip0 = record.initial()
        e_px, tip = record.final()
        return RunResult(
            label=spec.label, j3_deg=math.degrees(spec.j3), converged=record.converged_at is not None,
            final_error_px=e_px, final_error_mm=float(np.linalg.norm(tip - target) * 1000.0),
            time_to_converge_s=record.converged_at, duration_s=record.t, frames=record.frames,
            final_state=record.last_state or "none", final_detail=record.last_detail, halts=record.halts,
            initial_error_px=e_px0, initial_error_mm=float(np.linalg.norm(tip0 - target) * 1000.0),
            start_deg=np.degrees(spec.start).round(3).tolist(), target_xyz_m=target.round(5).tolist(),
            camera_bias_deg=np.degrees(spec.camera_bias).round(3).tolist(),
            joint_offsets_deg=np.degrees(spec.joint_offsets).round(3).tolist(),
            wall_s=time.monotonic() - wall0, max_velocity_ratio=record.max_velocity_ratio,
            max_command_ratio=record.max_command_ratio, limit_violations=record.limit_violations,
            trajectory=record.trajectory_from_t0(), image_errors=record.image_errors)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        atexit.unregister(self.close)
        try:
            self.executor.shutdown()
            self.node.destroy_node()
            self.rclpy.shutdown(context=self.context)
        finally:
            self.graph.stop()
            if self._sigterm is not None:
                signal.signal(signal.SIGTERM, self._sigterm)
                self._sigterm = None
            if self._sigint is not None:
                signal.signal(signal.SIGINT, self._sigint)
                self._sigint = None
            _PENDING.clear()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class _RunRecord:
    """What GraphSession.run follows of one run, from the first frame after the reset (after
    after_ns) on: the monitor's callbacks (frame, state, tip, true_joints, command) feed it.

    The run's origin t0 is the frame the servo first answered running: the frame current at
    the unpause may still have been answered paused (the controller can take it before the
    unpause request), and then the servo starts one frame later. Frames are kept (pending)
    until t0 is known. The graph runs on, free, while the unpause request is in flight, for as
    many frames as the machine's load makes it, and the monitor takes the topics each at its
    own pace: t0 is read from the commands' stamps only. Without a running answer within
    START_FRAMES frames after the one the servo's first status that is not WAITING can answer
    (a servo that halts at once), t0 is the frame current at the unpause (unpausing).
    The run ends at the first frame where it held or ran out of time (ends, done), whatever
    the monitor takes later; its final figures are that frame's (final)."""

    def __init__(self, after_ns: int, period_ns: int, model, converge_px: float, converge_hold: float):
        self.after_ns, self.period_ns = after_ns, period_ns
        self.unpause_ns: int | None = None         # [ns] the frame current at the unpause
        self.converge_px, self.converge_hold = converge_px, converge_hold
        self.joints = {j.name: j for j in model.robot.joints.values() if j.movable}
        self.error_at: dict = {}                   # stamp [ns] -> tracked error [px]
        self.tip_at: dict = {}                     # stamp [ns] -> true tip [m]
        self.t0: int | None = None                 # [ns], once known
        self.free_from: int | None = None          # [ns] newest frame the first unpaused status can answer
        self.newest_command_ns = -1                # [ns] the newest command's stamp
        self.last_ns: int | None = None            # [ns] the last counted frame
        self.hold, self.seconds = 0.0, math.inf    # ends()
        self.done = False                          # the run held for hold, or ran `seconds`
        self.pending: list = []                    # (stamp [ns], error [px]) before t0 is known
        self.frames = 0
        self.t = 0.0                               # simulated [s] since t0
        self.below_since: float | None = None      # [s], while the error is below converge_px
        self.converged_at: float | None = None     # [s], the start of the first hold
        self.halts: dict = {}                      # HALTED_* state: how many times entered
        self.last_state: str | None = None
        self.last_detail = ""                      # the detail of the last status
        self.trajectory: list = []                 # [stamp ns, x, y, z] true tip
        self.image_errors: list = []               # [t, tracked error px]
        self.last_new = time.monotonic()           # wall time of the newest frame
        self.max_velocity_ratio = 0.0              # true |velocity| / URDF limit
        self.max_command_ratio = 0.0               # commanded |velocity| / URDF limit
        self.limit_violations = 0                  # frames with a joint past a position limit

    def held(self, hold: float) -> bool:
        """Converged, and below converge_px for converge_hold + hold [s] since."""
        b = self.below_since
        return b is not None and self.converged_at is not None and \
            self.t - b >= self.converge_hold + hold - 1e-9

    def unpausing(self, stamp_ns: int) -> None:
        """The servo is unpaused now; the newest frame seen is stamped stamp_ns [ns]."""
        self.unpause_ns = stamp_ns

    def ends(self, hold: float, seconds: float) -> None:
        """The run is done once it converged and held for hold [s], or ran `seconds` [s]."""
        self.hold, self.seconds = hold, seconds

    def begin(self, t0_ns: int) -> None:
        self.t0 = t0_ns
        for stamp_ns, e in self.pending:
            self.count(stamp_ns, e)
        self.pending.clear()

    def count(self, stamp_ns: int, e: float) -> None:
        """One tracked frame of the run, with its image error e [px]."""
        if stamp_ns <= self.t0 or self.done:
            return
        t = (stamp_ns - self.t0) * 1e-9
        self.frames += 1
        self.last_ns = stamp_ns
        self.t = t
        self.image_errors.append([t, e])
        if e < self.converge_px:       # NaN (a blob lost) is not below
            if self.below_since is None:
                self.below_since = t
            if self.converged_at is None and t - self.below_since >= self.converge_hold - 1e-9:
                self.converged_at = self.below_since
        else:
            self.below_since = None
        self.done = self.held(self.hold) or self.t >= self.seconds

    def frame(self, msg) -> None:
        stamp_ns = _ns(msg.header.stamp)
        if stamp_ns <= self.after_ns:
            return
        self.last_new = time.monotonic()
        e = image_error_px(msg)
        self.error_at[stamp_ns] = e
        if self.t0 is not None:
            self.count(stamp_ns, e)
            return
        self.pending.append((stamp_ns, e))
        if self.unpause_ns is not None and stamp_ns - self.unpause_ns >= self.seconds * 1e9:
            self.begin(self.unpause_ns)     # never unpaused (WAITING throughout): ran out of time

    def state(self, msg) -> None:
        if self.free_from is None and self.unpause_ns is not None and msg.state_name != "WAITING":
            # unpaused (paused, the servo is WAITING); a status is stamped with the servo's
            # clock, at most one frame past the frame it answers (lockstep d >= 1)
            self.free_from = _ns(msg.header.stamp) + self.period_ns
        if msg.state_name != self.last_state and msg.state_name.startswith("HALTED"):
            self.halts[msg.state_name] = self.halts.get(msg.state_name, 0) + 1
        self.last_state, self.last_detail = msg.state_name, msg.detail

    def tip(self, msg) -> None:
        stamp_ns = _ns(msg.header.stamp)
        if stamp_ns > self.after_ns:
            self.tip_at[stamp_ns] = np.array([msg.point.x, msg.point.y, msg.point.z])
            self.trajectory.append([stamp_ns, msg.point.x, msg.point.y, msg.point.z])

    def _ratio(self, msg, values) -> float:
        """The largest |value| / the URDF's velocity limit over the message's joints."""
        out = 0.0
        for name, v in zip(msg.name, values):
            j = self.joints.get(name)
            if j is not None and math.isfinite(j.velocity) and j.velocity > 0:
                out = max(out, abs(v) / j.velocity)
        return out

    def true_joints(self, msg) -> None:
        if _ns(msg.header.stamp) <= self.after_ns:
            return
        self.max_velocity_ratio = max(self.max_velocity_ratio, self._ratio(msg, msg.velocity))
        past = [n for n, q in zip(msg.name, msg.position) if n in self.joints
                and not self.joints[n].lower - 1e-6 <= q <= self.joints[n].upper + 1e-6]
        self.limit_violations += bool(past)

    def command(self, msg) -> None:
        self.max_command_ratio = max(self.max_command_ratio, self._ratio(msg, msg.velocity))
        stamp_ns = _ns(msg.header.stamp)
        # a command answers a new frame only with a newer stamp: the servo's watchdog repeats
        # its last frame's stamp, and running again that repeat is not taken (hoap1_bridge)
        new_frame = stamp_ns > self.newest_command_ns
        self.newest_command_ns = max(self.newest_command_ns, stamp_ns)
        if self.t0 is not None or stamp_ns <= self.after_ns or self.unpause_ns is None:
            return
        if any(msg.velocity) and new_frame:
            self.begin(stamp_ns)
        elif self.free_from is not None and stamp_ns >= self.free_from + START_FRAMES * self.period_ns:
            self.begin(self.unpause_ns)     # unpaused, and still no running answer

    def origin(self) -> int:
        """t0 [ns], or the frame current at the unpause where the servo never ran."""
        return self.t0 if self.t0 is not None else self.unpause_ns

    def initial(self) -> tuple[float, np.ndarray]:
        """The tracked image error [px] and the true tip [m] of frame t0."""
        t0 = self.origin()
        return self.error_at.get(t0, self.error_at.get(self.unpause_ns, math.nan)), self.tip_until(t0)

    def tip_until(self, stamp_ns: int) -> np.ndarray:
        """The true tip [m] of the newest stamp at or before stamp_ns (the oldest kept if none)."""
        before = [s for s in self.tip_at if s <= stamp_ns]
        return self.tip_at[max(before) if before else min(self.tip_at)]

    def _last(self) -> int:
        """The stamp [ns] of the run's last counted frame (the frame current at the unpause
        where none was counted)."""
        return self.last_ns if self.last_ns is not None else self.unpause_ns

    def tip_known(self) -> bool:
        """A true tip stamped at or after the last counted frame came (final can be read)."""
        return max(self.tip_at) >= self._last()

    def final(self) -> tuple[float, np.ndarray]:
        """The tracked image error [px] and the true tip [m] of the run's last counted frame."""
        last = self._last()
        return self.error_at.get(last, math.nan), self.tip_until(last)

    def trajectory_from_t0(self) -> list:
        """[t [s] from t0, x, y, z] of the true tip after t0, up to the run's last counted frame."""
        t0, last = self.origin(), self._last()
        return [[(stamp - t0) * 1e-9, x, y, z] for stamp, x, y, z in self.trajectory if t0 < stamp <= last]
