"""`lvs demo`: servo the tip onto the target in the simulated graph and report each run.

The graph is started once (simulated time, lockstep: the result does not depend on how busy
the machine is) and each run is set up through the nodes (graph_session.py). One line per
run: final image error [px], final 3-D error [mm], time to converge [s, simulated]; a JSON
summary and 3-D trajectory plots (the paper's Figs. 12-14)."""
from __future__ import annotations

import dataclasses
import json
import pathlib
import sys
import time

import numpy as np

from ..core.kinematics import LegEyeModel
from ..process import Process, module_command
from .graph_session import GraphSession, RunResult
from .scenarios import RunSpec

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
    """`lvs record` of BAG_TOPICS (zstd chunks) as a process of its own, beside the graph.

    A separate process, so that storing ~14 MB/s of images neither competes with the monitor
    for the GIL nor shares its rclpy context; SIGINT closes the bag properly."""

    def __init__(self, path: pathlib.Path, log_dir: pathlib.Path, compression: str = "zstd",
                 sim_time: bool = True):
        """sim_time: the messages' log time is the graph's simulated time (lockstep)."""
        self.path = path
        self.subscribed_at = None
        path.parent.mkdir(parents=True, exist_ok=True)
        # the recorder imports the same lvs_ros as this process (install space or source tree)
        self.process = Process("lvs_record", module_command(
            "lvs_ros.bag.recorder", "-o", path, "--compression", compression,
            *(["--use-sim-time"] if sim_time else []), *BAG_TOPICS),
            log_dir / "lvs_record.log", this_package=True)
        self.log_path = self.process.log_path

    def missing(self, node, settle: float = 0.5) -> list[str]:
        """The topics the recorder has not subscribed to yet, as `node` sees the graph; after
        the last one appears, still all of them for `settle` s (for the DDS matching)."""
        missing = [t for t in BAG_TOPICS
                   if not any(i.node_name == RECORDER_NODE
                              for i in node.get_subscriptions_info_by_topic(t))]
        if missing:
            self.subscribed_at = None
            return missing
        if self.subscribed_at is None:
            self.subscribed_at = time.monotonic()
        return [] if time.monotonic() - self.subscribed_at >= settle else list(BAG_TOPICS)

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


def run_demo(runs: list[RunSpec], model: LegEyeModel, cfg: DemoConfig,
             bags: list | None = None, out=sys.stdout) -> list[RunResult]:
    """Every run through one graph; a bag per run where bags[i] is a path."""
    bags = bags or [None] * len(runs)
    results = []
    with GraphSession(cfg.log_dir, cfg.robot, cfg.rate_hz, cfg.overrides,
                      startup_timeout=cfg.startup_timeout, realtime=cfg.realtime) as session:
        for i, (spec, bag) in enumerate(zip(runs, bags)):
            print(f"run {i + 1}/{len(runs)} {spec.label}: start {np.degrees(spec.start).round(1).tolist()} deg, "
                  f"target {np.round(spec.target_xyz, 4).tolist()} m", file=out, flush=True)
            recording = BagRecording(pathlib.Path(bag), pathlib.Path(cfg.log_dir) / f"run{i + 1}",
                                     sim_time=not cfg.realtime) if bag is not None else None

            def recorder_ready():
                if recording is None:
                    return
                session._wait(lambda: not recording.missing(session.node), cfg.startup_timeout,
                              f"the recorder of {bag} to subscribe")

            def progress(t, status):
                err = status.error_norm if status is not None else float("nan")
                print(f"\r  {spec.label}: t = {t:5.2f} s  |V - Vd| = {err:.4f} rad  "
                      f"state {status.state_name if status else '-':20s}", end="", file=out, flush=True)

            try:
                r = session.run(spec, model, cfg.seconds, cfg.hold, before_start=recorder_ready,
                                progress=progress if cfg.progress else None)
                if recording is not None:
                    print(f"  {recording.stop(spin=session.spin)}", file=out, flush=True)
                    r.bag = str(bag)
            finally:
                if cfg.progress:
                    print("\r", end="", file=out)
                if recording is not None and not recording.dead():
                    try:
                        recording.stop()
                    except RuntimeError as exc:
                        print(f"  {exc}", file=sys.stderr)
            results.append(r)
            ttc = f"{r.time_to_converge_s:.2f} s" if r.converged else "not converged"
            halts = ", ".join(f"{k} x{v}" for k, v in r.halts.items()) or "none"
            print(f"  {r.label}: final image error {r.final_error_px:.2f} px, final 3D error "
                  f"{r.final_error_mm:.2f} mm, time to converge {ttc}, {r.frames} frames, "
                  f"final state {r.final_state}, halts {halts}, wall {r.wall_s:.1f} s", file=out, flush=True)
    return results


def write_summary(path: pathlib.Path, results: list[RunResult], meta: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({**meta, "runs": [dataclasses.asdict(r) for r in results]}, indent=1))


def plot_trajectories(results: list[RunResult], path: pathlib.Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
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
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
