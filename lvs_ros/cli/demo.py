"""`lvs demo`: servo the tip onto the target in the simulated graph and report each run.

Without --j3/--start/--target it makes the three runs of the paper's Figs. 12-14
(j3 = 0, 30 and 60 deg). The graph runs on simulated time in lockstep, so the outcome does not
depend on how busy the machine is. One line per run: final image error [px], final 3-D error
[mm], time to converge [s of simulated time]; a JSON summary and 3-D trajectory plots. Exit 0
when every run's image error reached 0.5 px in both images and held it."""
from __future__ import annotations

import argparse
import math
import pathlib
import sys

from ..core.kinematics import LegEyeModel, WorkspaceError
from ..core.urdf_model import load_robot
from ..experiments import scenarios
from ..experiments.demo import DemoConfig, bag_paths, plot_trajectories, run_demo, write_summary
from .launch import parse_overrides


def triple(text: str) -> tuple:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3:
        raise argparse.ArgumentTypeError(f"expected three comma-separated numbers, got {text!r}")
    return tuple(values)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="lvs demo", description=__doc__)
    ap.add_argument("--robot", default="hoap1")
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
    ap.add_argument("--realtime", action="store_true",
                    help="the wall-clock graph (lvs launch sim --realtime) instead of lockstep: "
                         "the outcome then depends on the machine's load")
    ap.add_argument("-p", "--param", action="append", metavar="NODE.PARAM:=VALUE",
                    help="a node parameter for every run, e.g. hoap1_bridge.lockstep_delay_frames:=3")
    ap.add_argument("--startup-timeout", type=float, default=90.0, help="[s, wall]")
    ap.add_argument("--summary", default="out/demo/summary.json")
    ap.add_argument("--plot", default="out/demo/trajectories.png")
    ap.add_argument("--log-dir", default="out/demo/logs")
    ap.add_argument("--bag", metavar="PATH",
                    help="record each run (images, camera infos, features, binocular states, "
                         "commands, status, joint_states, true tip) into a zstd MCAP bag: PATH "
                         "for a single run, PATH/run1..run3 for the default runs")
    ap.add_argument("--no-progress", dest="progress", action="store_false")
    args = ap.parse_args(argv)
    model = LegEyeModel(load_robot(args.robot))
    try:
        if any(v is not None for v in (args.j3, args.start, args.target, args.target_xyz)):
            runs = [scenarios.custom_run(model, args.j3, args.start, args.target, args.target_xyz)]
        else:
            runs = scenarios.default_runs(model)
    except WorkspaceError as exc:
        print(f"lvs demo: {exc}", file=sys.stderr)
        return 2
    cam, joint = math.radians(args.camera_error), math.radians(args.joint_error)
    runs = [scenarios.with_errors(r, (cam, -cam, cam), (joint,) * 4) for r in runs]
    bags = bag_paths(args.bag, len(runs)) if args.bag else None
    for b in bags or []:
        if b.exists() and (not b.is_dir() or any(b.iterdir())):
            print(f"lvs demo: {b} already exists; choose a new --bag path", file=sys.stderr)
            return 2
    overrides = parse_overrides(args.param)
    if args.adaptive_gain:
        overrides.setdefault("lvs_controller", {})["adaptive_gain"] = True
    cfg = DemoConfig(robot=args.robot, rate_hz=args.rate, seconds=args.seconds, hold=args.hold,
                     startup_timeout=args.startup_timeout, log_dir=args.log_dir,
                     progress=args.progress and sys.stdout.isatty(),
                     realtime=args.realtime, overrides=overrides)
    try:
        results = run_demo(runs, model, cfg, bags)
    except RuntimeError as exc:
        print(f"lvs demo: failed: {exc}", file=sys.stderr)
        return 1
    write_summary(pathlib.Path(args.summary), results,
                  {"robot": args.robot, "camera_error_deg": args.camera_error,
                   "joint_error_deg": args.joint_error, "rate_hz": args.rate,
                   "adaptive_gain": args.adaptive_gain, "parameters": overrides,
                   "clock": "realtime" if args.realtime else "lockstep"})
    plot_trajectories(results, pathlib.Path(args.plot))
    print(f"wrote {args.summary} and {args.plot}")
    return 0 if all(r.converged for r in results) else 1
