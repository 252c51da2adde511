"""`lvs demo`: servo the tip onto the target in the simulated graph and report each run.

The graph is started once (simulated time, lockstep: the result does not depend on how busy
the machine is) and each run is set up through the nodes (graph_session.py). One line per
run: final image error [px], final 3-D error [mm], time to converge [s, simulated]; a JSON
summary and 3-D trajectory plots (the paper's Figs. 12-14).

j3 under control (`lvs demo --j3-goal DEG`): lvs_controller runs with j3_control;
each run converges with the j3 goal at its start j3, then the goal is sent on lvs/j3_goal
(and, with back, the start j3 again once j3 got there): the tip's excursion from the target
during each j3 motion is reported, beside the same run in the in-process model."""
from __future__ import annotations

import dataclasses
import json
import logging
import math
import pathlib
import sys
import time

import numpy as np
from tqdm import tqdm

from ..core.kinematics import LegEyeModel
from ..process import Process, module_command
from . import plotting
from .graph_session import GraphSession, RunResult
from .scenarios import RunSpec

log = logging.getLogger(__name__)

# --bag: what a run's bag holds (docs/bags.md, "Recording a demo run").
BAG_TOPICS = ("/stereo/left/image_raw", "/stereo/right/image_raw", "/stereo/left/camera_info",
              "/stereo/right/camera_info", "/lvs/features", "/lvs/binocular",
              "/lvs/joint_velocity_command", "/lvs/servo_status", "/joint_states",
              "/lvs/sim/tip_position")
RECORDER_NODE = "lvs_bag_recorder"


def bag_paths(path: str, runs: int) -> list[pathlib.Path]:
    """One bag per run: PATH itself for a single run, PATH/run1 .. PATH/runN for several."""
    root = pathlib.Path(path)
    if runs == 1:
        return [root]
    return [root / f"run{i + 1}" for i in range(runs)]


class BagRecording:
    """`lvs record` of `topics` (default BAG_TOPICS; zstd chunks) as a process of its own,
    beside the graph.

    A separate process, so that storing ~14 MB/s of images neither competes with the monitor
    for the GIL nor shares its rclpy context; SIGINT closes the bag properly."""

    def __init__(self, path: pathlib.Path, log_dir: pathlib.Path, compression: str = "zstd",
                 sim_time: bool = True, topics=BAG_TOPICS):
        """sim_time: the messages' log time is the graph's simulated time (lockstep)."""
        self.path = path
        self.topics = tuple(topics)
        self.subscribed_at = None
        path.parent.mkdir(parents=True, exist_ok=True)
        # the recorder imports the same lvs_ros as this process (install space or source tree)
        self.process = Process("lvs_record", module_command(
            "lvs_ros.bag.recorder", "-o", path, "--compression", compression,
            *(["--use-sim-time"] if sim_time else []), *self.topics),
            log_dir / "lvs_record.log", this_package=True)
        self.log_path = self.process.log_path

    def missing(self, node, settle: float = 0.5) -> list[str]:
        """The topics the recorder has not subscribed to yet, as `node` sees the graph; after
        the last one appears, still all of them for `settle` s (for the DDS matching)."""
        missing = [t for t in self.topics
                   if not any(i.node_name == RECORDER_NODE
                              for i in node.get_subscriptions_info_by_topic(t))]
        if missing:
            self.subscribed_at = None
            return missing
        if self.subscribed_at is None:
            self.subscribed_at = time.monotonic()
        return [] if time.monotonic() - self.subscribed_at >= settle else list(self.topics)

    def dead(self) -> bool:
        return not self.process.running()

    def log(self, lines: int = 15) -> str:
        return self.process.tail(lines)

    def stop(self, timeout: float = 30.0, spin=None) -> str:
        """SIGINT, wait for the bag to be closed (calling spin(seconds) meanwhile, so that the
        monitor keeps taking the graph's messages and none of this run's are left queued for
        the next); the recorder's summary line."""
        status = self.process.stop(timeout, idle=spin)
        if self.process.killed:
            raise RuntimeError(f"the recorder did not close {self.path} within {timeout:g} s "
                               f"of each of two SIGINTs (killed; `lvs bag reindex --repair {self.path}` recovers "
                               f"what was flushed)\n{self.log()}")
        wrote = [line for line in self.log(200).splitlines() if line.startswith("lvs record: wrote")]
        if status != 0 or not wrote:
            raise RuntimeError(f"the recorder of {self.path} failed (status {status})\n{self.log()}")
        return wrote[-1]


@dataclasses.dataclass
class DemoConfig:
    robot: str = "hoap1"
    rate_hz: float = 30.0
    seconds: float = 10.0          # simulated servo time limit per run [s]
    hold: float = 1.0              # keep running this long after convergence [s]
    startup_timeout: float = 90.0  # wall [s]
    log_dir: str = "out/demo/logs"
    progress: bool = False
    realtime: bool = False         # the wall-clock graph instead of lockstep
    overrides: dict = dataclasses.field(default_factory=dict)
    j3: "J3Plan | None" = None     # j3 under control: the goal sequence after convergence
    gaze: bool = False             # active gaze: the graph's active_gaze node drives the cameras


@dataclasses.dataclass(frozen=True)
class J3Plan:
    """After the tip converged, move j3 to `goal` [rad] (and back to the start j3 with `back`),
    each time waiting until j3 is within `tolerance` [rad] of the goal and `settle` [s] more."""
    goal: float
    back: bool = False
    max_velocity: float = 0.5       # [rad/s], lvs_controller's j3_max_velocity
    feed_forward: bool = True
    tolerance: float = math.radians(0.5)
    settle: float = 1.0

    def goals(self, start_j3: float) -> list[float]:
        return [self.goal, start_j3] if self.back else [self.goal]

    def extra_time(self, start_j3: float) -> float:
        """[s] of simulated time the j3 motions take, with their settling."""
        out, j3 = 0.0, start_j3
        for g in self.goals(start_j3):
            out += abs(g - j3) / self.max_velocity + self.settle + 0.5
            j3 = g
        return out


def excursion(phase: dict, trajectory, image_errors, target) -> dict:
    """The largest 3-D [mm] and tracked image [px] error between a phase's goal change and
    the end of its settling (phase: t_goal, t_end [s])."""
    t0, t1 = phase["t_goal"], phase.get("t_end", math.inf)
    tr = np.array([p for p in trajectory if t0 <= p[0] <= t1]).reshape(-1, 4)
    im = np.array([p for p in image_errors if t0 <= p[0] <= t1]).reshape(-1, 2)
    mm = 1000.0 * np.linalg.norm(tr[:, 1:] - np.asarray(target), axis=1) if len(tr) else np.array([np.nan])
    px = im[:, 1] if len(im) else np.array([np.nan])
    seen = px[np.isfinite(px)]
    return {**phase, "max_error_mm": float(np.max(mm)), "max_error_px": float(np.max(seen)) if len(seen) else math.nan,
            "lost_frames": int(np.sum(~np.isfinite(px)))}


class J3Sequencer:
    """The goal sequence of a J3Plan over one graph run, driven by the servo status (state and
    measured j3): the first goal once CONVERGED, the next once j3 settled at the last."""

    def __init__(self, plan: J3Plan, start_j3: float, publish):
        self.plan, self.publish = plan, publish
        self.goals = plan.goals(start_j3)
        self.phases: list[dict] = []
        self.reached_at = None

    def __call__(self, t: float, status) -> None:
        if status is None or t <= 0:
            return
        if not self.phases:
            if status.state_name == "CONVERGED":
                self._next(t)
            return
        phase = self.phases[-1]
        if "t_end" in phase:
            return
        if abs(status.j3 - phase["goal_rad"]) < self.plan.tolerance:
            if "t_reached" not in phase:
                phase["t_reached"] = t
            elif t - phase["t_reached"] >= self.plan.settle:
                phase["t_end"] = t
                if len(self.phases) < len(self.goals):
                    self._next(t)

    def _next(self, t: float) -> None:
        goal = self.goals[len(self.phases)]
        self.publish(goal)
        self.phases.append({"goal_rad": goal, "goal_deg": math.degrees(goal), "t_goal": t})


def j3_goal_publisher(session, timeout: float = 30.0):
    """A publisher of lvs/j3_goal on the session's monitor node, once lvs_controller listens."""
    from std_msgs.msg import Float64
    from ..nodes.lvs_controller import GOAL_QOS, J3_GOAL
    pub = session.node.create_publisher(Float64, J3_GOAL, GOAL_QOS)
    session.wait_until(lambda: pub.get_subscription_count() > 0, timeout,
                       f"lvs_controller to subscribe to {J3_GOAL}")
    return lambda goal: pub.publish(Float64(data=float(goal)))


def model_j3_run(spec, model: LegEyeModel, table, plan: J3Plan, seconds: float = 10.0) -> dict:
    """The same run in the in-process model (core.simulate, J3Servo): converge, then the plan's
    goals in the same sequence as J3Sequencer (the next goal once j3 settled at the last); the
    true image [px] and 3-D [mm] excursion of each phase, as excursion()."""
    from ..core.control import ServoParams
    from ..core.simulate import FRAME_PERIOD, Errors, J3Servo, SimConfig, simulate
    measured_j3 = spec.j3 + spec.joint_offsets[3]
    servo = J3Servo(table, ServoParams(j3_control=True, j3_max_velocity=plan.max_velocity,
                                       feed_forward=plan.feed_forward), goal=measured_j3)
    clock = {"frame": 0}

    def publish(goal):
        servo.goal = goal

    seq = J3Sequencer(plan, measured_j3, publish)

    class Status:       # what J3Sequencer reads of a ServoStatus
        state_name = "RUNNING"
        j3 = measured_j3

    status = Status()

    def command(obs):
        t = clock["frame"] * FRAME_PERIOD
        clock["frame"] += 1
        status.j3 = float(obs.j3)
        seq(t, status)
        return servo(obs)

    def converged(t):
        status.state_name = "CONVERGED"

    extra = plan.extra_time(measured_j3)
    r = simulate(model, command, spec.start, spec.j3, spec.target_xyz,
                 errors=Errors(camera_bias=spec.camera_bias, joint_offsets=spec.joint_offsets),
                 config=SimConfig(time_limit=seconds + extra), record=True,
                 continue_after=extra, on_converged=converged)
    tr = r.trajectory
    out = {"converged": r.converged, "time_to_converge_s": r.time_to_converge_s, "reason": r.reason,
           "final_error_px": r.final_error_px, "final_error_mm": r.final_error_mm,
           "final_j3_deg": math.degrees(float(tr["j3"][-1])), "phases": []}
    for ph in seq.phases:
        inside = (tr["t"] >= ph["t_goal"]) & (tr["t"] <= ph.get("t_end", math.inf))
        out["phases"].append({**ph, "max_error_px": float(np.max(tr["error_px"][inside])),
                              "max_error_mm": float(np.max(tr["error_mm"][inside]))})
    return out


class ProgressBar:
    """A run's progress on the terminal (tqdm): simulated time of `seconds`, |V - Vd| and the
    servo state; shown from the first frame on (after the run's own start lines), cleared at
    close. disabled: nothing is written."""

    def __init__(self, label: str, seconds: float, out, enabled: bool):
        self.label, self.seconds, self.out, self.enabled = label, seconds, out, enabled
        self.bar = None

    def show(self, t: float, status) -> None:
        if not self.enabled:
            return
        if self.bar is None:
            self.bar = tqdm(total=round(self.seconds, 2), desc=f"  {self.label}", file=self.out, leave=False,
                            bar_format="{desc}: t = {n:5.2f} of {total} s {bar:20} {postfix}")
        err = status.error_norm if status is not None else float("nan")
        self.bar.set_postfix_str(f"|V - Vd| = {err:.4f} rad, state {status.state_name if status else '-'}",
                                 refresh=False)
        self.bar.update(min(t, self.seconds) - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run_demo(runs: list[RunSpec], model: LegEyeModel, cfg: DemoConfig,
             bags: list | None = None, out=sys.stdout) -> list[RunResult]:
    """Every run through one graph; a bag per run where bags[i] is a path."""
    bags = bags or [None] * len(runs)
    results = []
    overrides = {k: dict(v) for k, v in cfg.overrides.items()}
    if cfg.j3 is not None:
        overrides.setdefault("lvs_controller", {}).update(
            j3_control=True, j3_max_velocity=cfg.j3.max_velocity, feed_forward=cfg.j3.feed_forward)
    with GraphSession(cfg.log_dir, cfg.robot, cfg.rate_hz, overrides,
                      startup_timeout=cfg.startup_timeout, realtime=cfg.realtime, gaze=cfg.gaze) as session:
        publish_goal = j3_goal_publisher(session, cfg.startup_timeout) if cfg.j3 is not None else None
        for i, (spec, bag) in enumerate(zip(runs, bags)):
            log.info(f"run {i + 1}/{len(runs)} {spec.label}: start {np.degrees(spec.start).round(1).tolist()} deg, "
                     f"target {np.round(spec.target_xyz, 4).tolist()} m"
                     + (f", cameras start on {np.round(spec.fixate_xyz, 4).tolist()} m" if spec.fixate_xyz else ""))
            recording = BagRecording(pathlib.Path(bag), pathlib.Path(cfg.log_dir) / f"run{i + 1}",
                                     sim_time=not cfg.realtime) if bag is not None else None

            def recorder_ready():
                if cfg.gaze:
                    f = session.features
                    unseen = [f"{name} in the {side} image" for name, found in
                              (("tip", f.tip_found), ("target", f.target_found))
                              for side, ok in zip(("left", "right"), found) if not ok]
                    log.info(f"  at the start: {'not found: ' + ', '.join(unseen) if unseen else 'both found in both images'}")
                if recording is None:
                    return
                session.wait_until(lambda: not recording.missing(session.node), cfg.startup_timeout,
                                   f"the recorder of {bag} to subscribe")

            seconds, hold, sequencer = cfg.seconds, cfg.hold, None
            if cfg.j3 is not None:
                measured_j3 = spec.j3 + spec.joint_offsets[3]
                publish_goal(measured_j3)        # converge first, j3 where it starts
                session.spin(0.2)
                sequencer = J3Sequencer(cfg.j3, measured_j3, publish_goal)
                extra = cfg.j3.extra_time(measured_j3)
                seconds, hold = seconds + extra, hold + extra

            bar = ProgressBar(spec.label, seconds, sys.stderr, cfg.progress)

            def step(t, status):
                if sequencer is not None:
                    sequencer(t, status)
                bar.show(t, status)

            try:
                r = session.run(spec, model, seconds, hold, before_start=recorder_ready, progress=step)
                if recording is not None:
                    log.info(f"  {recording.stop(spin=session.spin)}")
                    r.bag = str(bag)
            finally:
                bar.close()
                if recording is not None and not recording.dead():
                    try:
                        recording.stop()
                    except RuntimeError as exc:
                        log.warning(f"  {exc}")
            if sequencer is not None:
                r.j3_phases = [excursion(ph, r.trajectory, r.image_errors, r.target_xyz_m)
                               for ph in sequencer.phases]
                for ph in r.j3_phases:
                    reached = (f"reached at t = {ph['t_reached']:.2f} s" if "t_reached" in ph
                               else "not reached")
                    print(f"  j3 -> {ph['goal_deg']:.1f} deg at t = {ph['t_goal']:.2f} s, {reached}: "
                          f"tip excursion {ph['max_error_mm']:.2f} mm, {ph['max_error_px']:.2f} px "
                          f"(tracked), {ph['lost_frames']} frames without both blobs", file=out, flush=True)
                if len(r.j3_phases) < len(sequencer.goals):
                    log.warning(f"  j3: only {len(r.j3_phases)} of {len(sequencer.goals)} goals sent "
                                "(the tip did not converge first?)")
            results.append(r)
            ttc = f"{r.time_to_converge_s:.2f} s" if r.converged else "not converged"
            halts = ", ".join(f"{k} x{v}" for k, v in r.halts.items()) or "none"
            print(f"  {r.label}: final image error {r.final_error_px:.2f} px, final 3D error "
                  f"{r.final_error_mm:.2f} mm, time to converge {ttc}, {r.frames} frames, "
                  f"final state {r.final_state}, halts {halts}, wall {r.wall_s:.1f} s", file=out, flush=True)
    return results


def write_summary(path: pathlib.Path, results: list[RunResult], meta: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    runs = [{**dataclasses.asdict(r), **({"j3_phases": r.j3_phases} if hasattr(r, "j3_phases") else {})}
            for r in results]
    path.write_text(json.dumps({**meta, "runs": runs}, indent=1))


def plot_trajectories(results: list[RunResult], path: pathlib.Path) -> None:
    plt = plotting.pyplot()
    fig = plt.figure(figsize=(5 * len(results), 4.5))
    for k, r in enumerate(results):
        ax = fig.add_subplot(1, len(results), k + 1, projection="3d")
        tr = np.array(r.trajectory) if r.trajectory else np.zeros((0, 4))
        if len(tr):
            ax.plot(tr[:, 1] * 1000, tr[:, 2] * 1000, tr[:, 3] * 1000, "-", color="tab:orange", label="tip")
            ax.scatter(*(tr[0, 1:] * 1000), color="tab:orange", marker="o", label="start")
        ax.scatter(*(np.array(r.target_xyz_m) * 1000), color="red", marker="x", s=60, label="target")
        ax.set(xlabel="x [mm]", ylabel="y [mm]", zlabel="z [mm]")
        ax.set_title(f"{r.label}: {r.final_error_mm:.1f} mm, "
                     + (f"{r.time_to_converge_s:.2f} s" if r.converged else "not converged"), fontsize=9)
        ax.legend(fontsize=7)
    fig.suptitle("Tip trajectories (paper Figs. 12-14)")
    fig.tight_layout()
    plotting.save(fig, path, dpi=80)


def j3_sweep_pairs(model: LegEyeModel, n: int, seed: int, goal: float):
    """n random start/target pairs (Table 2's region) at j3 = 0 whose target is reachable at
    j3 = goal [rad] too, as RunSpecs at j3 = 0."""
    from ..core import fit, simulate as sim
    from ..core.kinematics import WorkspaceError
    from .scenarios import RunSpec
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        (p,), _ = sim.sample_pairs(model, 0.0, 1, rng, fit.PAPER_SPHERICAL_REGION)
        try:
            model.inverse_kinematics(p.target_xyz, goal)
        except WorkspaceError:
            continue
        out.append(RunSpec(0.0, tuple(map(float, p.start_joints)), tuple(map(float, p.target_xyz)),
                           f"pair{len(out) + 1}"))
    return out


def j3_sweep(n: int = 20, seed: int = 12, goal_deg: float = 60.0, feed_forward: bool = True,
             graph_runs: int = 0, log_dir: str = "out/j3_sweep/logs", out=sys.stdout) -> dict:
    """Convergence with j3 moving: each pair starts at j3 = 0 with the j3 goal at
    goal_deg from the start, so j3 moves while the tip converges. A run succeeds when the tip
    converged (0.5 px held 0.3 s), j3 got within 0.5 deg of the goal and the tip is within
    0.5 px at the end (1 s after both). In-process model for all n; the graph for the first
    graph_runs pairs."""
    from ..core.control import ServoParams
    from ..core.lvs_table import load_table
    from ..core.simulate import J3Servo, SimConfig, simulate
    from ..core.urdf_model import load_robot, share_dir
    model = LegEyeModel(load_robot("hoap1"))
    table = load_table(share_dir() / "config" / "hoap1_lvs_table.yaml", model.robot.sha256)
    goal = math.radians(goal_deg)
    specs = j3_sweep_pairs(model, n, seed, goal)
    params = ServoParams(j3_control=True, feed_forward=feed_forward)
    settle = abs(goal) / params.j3_max_velocity + 1.0
    rows = {"model": [], "graph": []}
    for spec in specs:
        r = simulate(model, J3Servo(table, params, goal=goal), spec.start, 0.0, spec.target_xyz,
                     config=SimConfig(time_limit=10.0 + settle), record=True, continue_after=settle)
        j3_end = float(r.trajectory["j3"][-1])
        ok = r.converged and abs(j3_end - goal) < math.radians(0.5) and r.final_error_px < 0.5
        rows["model"].append({"label": spec.label, "ok": bool(ok), "reason": r.reason,
                              "time_to_converge_s": r.time_to_converge_s, "final_error_px": r.final_error_px,
                              "final_error_mm": r.final_error_mm, "j3_end_deg": math.degrees(j3_end)})
        print(f"model {spec.label}: {'ok' if ok else 'FAILED'} {r.reason} ttc {r.time_to_converge_s} "
              f"final {r.final_error_px:.3f} px {r.final_error_mm:.2f} mm j3 {math.degrees(j3_end):.2f} deg",
              file=out, flush=True)
    if graph_runs:
        overrides = {"lvs_controller": {"j3_control": True, "feed_forward": feed_forward, "j3_goal": goal}}
        with GraphSession(log_dir, overrides=overrides) as session:
            j3_goal_publisher(session)(goal)
            for spec in specs[:graph_runs]:
                g = session.run(spec, model, seconds=10.0 + settle, hold=settle)
                j3_end = float(session.status.j3)
                ok = g.converged and abs(j3_end - goal) < math.radians(0.5) and g.final_error_px < 0.5
                rows["graph"].append({"label": spec.label, "ok": bool(ok), "time_to_converge_s": g.time_to_converge_s,
                                      "final_error_px": g.final_error_px, "final_error_mm": g.final_error_mm,
                                      "j3_end_deg": math.degrees(j3_end), "halts": g.halts})
                print(f"graph {spec.label}: {'ok' if ok else 'FAILED'} ttc {g.time_to_converge_s} final "
                      f"{g.final_error_px:.3f} px {g.final_error_mm:.2f} mm j3 {math.degrees(j3_end):.2f} deg "
                      f"halts {g.halts}", file=out, flush=True)
    for k, v in rows.items():
        if v:
            print(f"{k}: {sum(r['ok'] for r in v)} / {len(v)} ok", file=out, flush=True)
    return rows
