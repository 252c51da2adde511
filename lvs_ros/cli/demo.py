"""`lvs demo`: servo the tip onto the target in the simulated graph and report each run.

Without --j3/--start/--target it makes the three runs of the paper's Figs. 12-14
(j3 = 0, 30 and 60 deg). The graph runs on simulated time in lockstep, so the outcome does not
depend on how busy the machine is. One line per run: final image error [px], final 3-D error
[mm], time to converge [s of simulated time]; a JSON summary and 3-D trajectory plots. Exit 0
when every run's image error reached 0.5 px in both images and held it.

--j3-goal DEG: the redundant axis under control: lvs_controller commands j3; each
run (the first default run, j3 = 0, unless --j3/--start/--target say otherwise) converges,
then j3 moves to DEG (--j3-back: and back) while the tip holds; the tip's excursion during each
motion is printed, with the same run in the in-process model.

--gaze: active gaze: the active_gaze node drives the cameras, and each run starts
with them looking away, so that the tip or the target is outside the images (the start
fixation of experiments/gaze.out_of_view_fixation, seed 0; the midpoint where none is found):
the eyes bring both into view, then the servo converges."""
from __future__ import annotations

import argparse
import logging
import math
import pathlib
import sys

from ..experiments.cameras import merged
from . import scene_args
from .cameras import add_camera_arguments, overrides_from
from .launch import add_param_argument, parse_overrides
from .main import standalone

log = logging.getLogger(__name__)


def triple(text: str) -> tuple:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3:
        raise argparse.ArgumentTypeError(f"expected three comma-separated numbers, got {text!r}")
    return tuple(values)


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.description, ap.formatter_class = __doc__, argparse.RawDescriptionHelpFormatter
    ap.add_argument("--robot", default="hoap1",
                    help="URDF preset (hoap1, paper) or a .urdf path: the simulated robot and its table (default: hoap1)")
    ap.add_argument("--j3", type=float, help="redundant joint angle [deg]")
    ap.add_argument("--start", type=triple, help="start J0,J1,J2 [deg]")
    ap.add_argument("--target", type=triple, help="target where the tip would be at J0,J1,J2 [deg]")
    ap.add_argument("--target-xyz", type=triple, help="target X,Y,Z in base_link [m]")
    ap.add_argument("--seconds", type=float, default=10.0, help="servo time limit per run [s, simulated]")
    ap.add_argument("--rate", type=float, default=30.0, help="camera rate [Hz]")
    ap.add_argument("--camera-error", type=float, default=0.0,
                    help="camera angle bias e [deg]: (alpha_L + e, alpha_R - e, alpha_D + e)")
    ap.add_argument("--joint-error", type=float, default=0.0, help="offset on j0..j3 [deg]")
    ap.add_argument("--hold", type=float, default=1.0, help="keep running this long after convergence [s]")
    ap.add_argument("--adaptive-gain", action="store_true", help="the controller's adaptive gain")
    ap.add_argument("--table", metavar="TABLE",
                    help="the controller's R(j3) table (default config/<robot>_lvs_table.yaml), e.g. "
                         "one from `lvs fit --from-bag`")
    ap.add_argument("--j3-goal", type=float, metavar="DEG",
                    help="after convergence move j3 to DEG [deg] under control (lvs_controller j3_control)")
    ap.add_argument("--j3-back", action="store_true", help="--j3-goal: then back to the start j3")
    ap.add_argument("--j3-max-velocity", type=float, default=0.5, help="--j3-goal: [rad/s]")
    ap.add_argument("--no-feed-forward", dest="feed_forward", action="store_false",
                    help="--j3-goal: without the (R' V + C') dj3/dt feed-forward (the comparison)")
    ap.add_argument("--gaze", action="store_true",
                    help="active gaze: start with the cameras looking away; the active_gaze node brings the "
                         "tip and the target into both images")
    ap.add_argument("--realtime", action="store_true",
                    help="the wall-clock graph (lvs launch sim --realtime) instead of lockstep: "
                         "the outcome then depends on the machine's load")
    add_param_argument(ap, "hoap1_bridge.pybullet.lockstep_delay_frames:=3")
    ap.add_argument("--startup-timeout", type=float, default=90.0, help="[s, wall]")
    ap.add_argument("--summary", default="out/demo/summary.json",
                    help="JSON summary of every run (default: %(default)s)")
    ap.add_argument("--plot", default="out/demo/trajectories.png",
                    help="3-D tip trajectories, one panel per run (default: %(default)s)")
    ap.add_argument("--log-dir", default="out/demo/logs", help="each node's log (default: %(default)s)")
    ap.add_argument("--bag", metavar="PATH",
                    help="record each run (images, camera infos, features, binocular states, "
                         "commands, status, joint_states, true tip) into a zstd MCAP bag: PATH "
                         "for a single run, PATH/run1..run3 for the default runs")
    ap.add_argument("--no-progress", dest="progress", action="store_false",
                    help="no progress line while a run servos (default: shown on a terminal)")
    scene_args.add_arguments(ap)
    add_camera_arguments(ap)


def run(args) -> int:
    from ..core.kinematics import LegEyeModel, WorkspaceError
    from ..core.urdf_model import load_robot
    from ..experiments import scenarios
    from ..experiments.gaze import start_looking_away
    from ..experiments.demo import DemoConfig, J3Plan, bag_paths, model_j3_run, plot_trajectories, run_demo, write_summary
    ap = args.parser
    model = LegEyeModel(load_robot(args.robot))
    problem = scenarios.j3_outside_table(args.j3, args.table, args.robot, model)
    if problem:
        log.error(f"lvs demo: {problem}")
        return 2
    try:
        if any(v is not None for v in (args.j3, args.start, args.target, args.target_xyz)):
            runs = [scenarios.custom_run(model, args.j3, args.start, args.target, args.target_xyz)]
        elif args.j3_goal is not None:
            runs = scenarios.default_runs(model)[:1]
        else:
            runs = scenarios.default_runs(model)
    except WorkspaceError as exc:
        log.error(f"lvs demo: {exc}: choose --start/--target (or --target-xyz) the leg can reach at that j3")
        return 2
    cam, joint = math.radians(args.camera_error), math.radians(args.joint_error)
    runs = [scenarios.with_errors(r, (cam, -cam, cam), (joint,) * 4) for r in runs]
    if args.gaze:
        runs = [start_looking_away(model, r) for r in runs]
    bags = bag_paths(args.bag, len(runs)) if args.bag else None
    for b in bags or []:
        if b.exists() and (not b.is_dir() or any(b.iterdir())):
            log.error(f"lvs demo: {b} already exists; choose a new --bag path")
            return 2
    overrides = merged(scene_args.add_to_overrides(parse_overrides(args.param), args, ap), overrides_from(args))
    if args.table:
        overrides.setdefault("lvs_controller", {})["table"] = str(pathlib.Path(args.table).resolve())
    if args.adaptive_gain:
        overrides.setdefault("lvs_controller", {})["adaptive_gain"] = True
    plan = None
    if args.j3_goal is not None:
        if not args.j3_max_velocity > 0:
            log.error("lvs demo: --j3-max-velocity must be > 0")
            return 2
        plan = J3Plan(math.radians(args.j3_goal), back=args.j3_back, max_velocity=args.j3_max_velocity,
                      feed_forward=args.feed_forward)
    cfg = DemoConfig(robot=args.robot, rate_hz=args.rate, seconds=args.seconds, hold=args.hold,
                     startup_timeout=args.startup_timeout, log_dir=args.log_dir,
                     progress=args.progress and sys.stderr.isatty() and log.isEnabledFor(logging.INFO),
                     realtime=args.realtime, overrides=overrides, j3=plan, gaze=args.gaze)
    try:
        results = run_demo(runs, model, cfg, bags)
    except RuntimeError as exc:
        log.error(f"lvs demo: failed: {exc}")
        return 1
    models = []
    if plan is not None:
        from ..core.lvs_table import load_table
        from ..core.urdf_model import share_dir
        table = load_table(overrides.get("lvs_controller", {}).get("table")
                           or share_dir() / "config" / f"{args.robot}_lvs_table.yaml")
        for spec in runs:
            m = model_j3_run(spec, model, table, plan, args.seconds)
            models.append(m)
            for ph in m["phases"]:
                print(f"  model, {spec.label}: j3 -> {ph['goal_deg']:.1f} deg: tip excursion "
                      f"{ph['max_error_mm']:.2f} mm, {ph['max_error_px']:.2f} px (true)")
    write_summary(pathlib.Path(args.summary), results,
                  {"j3_plan": None if plan is None else {"goal_deg": args.j3_goal, "back": plan.back,
                                                         "max_velocity": plan.max_velocity,
                                                         "feed_forward": plan.feed_forward},
                   "model_j3_runs": models,
                   "robot": args.robot, "camera_error_deg": args.camera_error,
                   "joint_error_deg": args.joint_error, "rate_hz": args.rate,
                   "adaptive_gain": args.adaptive_gain, "parameters": overrides, "gaze": args.gaze,
                   "clock": "realtime" if args.realtime else "lockstep"})
    plot_trajectories(results, pathlib.Path(args.plot))
    log.info(f"wrote {args.summary} and {args.plot}")
    return 0 if all(r.converged for r in results) else 1


def main(argv=None) -> int:
    return standalone(add_arguments, run, "lvs demo", argv)
