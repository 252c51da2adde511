"""`lvs sweep`: LVS beside classical IBVS and PBVS under calibration errors, in the in-process
closed loop (core.simulate; no ROS graph, no rendering).

For every j3, N seeded random start/target pairs in Table 2's region (uniform in r, phi, psi;
both reachable by IK at that j3; at least --min-distance-mm apart; both in both images when the
cameras fixate their midpoint). Every pair runs under every error condition with every method:

  none              no error
  cam_diff e        camera angles measured as (alpha_L + e, alpha_R - e, alpha_D + e): a vergence
                    error of 2e and a tilt error of e
  cam_common e      (alpha_L + e, alpha_R + e, alpha_D + e): the head turned and tilted by e
  joint_all e       j0..j3 measured with offsets (+e, +e, +e, +e)
  joint_alt e       (+e, -e, +e, -e)

with e in +-(--magnitudes-deg, default 2 5 10). Writes sweep.json (every run's summary, the
aggregates, the set-up), report.md and PNG plots into --out.

--graph runs LVS through the real node graph instead (lvs_ros/experiments/graph_session.py:
the nodes started once, simulated time in lockstep, each run reset through the bridge): the
same pairs, conditions, JSON and report, so the two can be compared pair by pair. With --graph,
-p NODE.PARAM:=VALUE sets a node's parameter as in `lvs demo` (e.g. -p blob_tracker.robust:=true);
it wins over what the sweep's own options set, and sweep.json keeps every override."""
from __future__ import annotations

import argparse
import sys

from . import scene_args
from .cameras import add_camera_arguments, overrides_from
from .launch import add_param_argument, parse_overrides
from .main import standalone


def add_arguments(ap: argparse.ArgumentParser) -> None:
    from ..core import baselines
    from ..core.visibility import MIN_VISIBLE
    from ..experiments.sweep import DEFAULT_J3_DEG, DEFAULT_MAGNITUDES_DEG, QUICK_MAGNITUDES_DEG
    ap.description, ap.formatter_class = __doc__, argparse.RawDescriptionHelpFormatter
    ap.add_argument("--robot", default="hoap1", help="URDF preset or a .urdf path")
    ap.add_argument("--table", help="R(j3) table (default config/<robot>_lvs_table.yaml)")
    ap.add_argument("--pairs", type=int, default=200, help="start/target pairs per j3")
    ap.add_argument("--j3", type=float, nargs="+", default=list(DEFAULT_J3_DEG), help="j3 values [deg]")
    ap.add_argument("--magnitudes-deg", type=float, nargs="+", default=list(DEFAULT_MAGNITUDES_DEG),
                    help="error magnitudes e [deg], each applied with both signs")
    ap.add_argument("--methods", nargs="+", default=list(baselines.METHODS), choices=baselines.METHODS)
    ap.add_argument("--quick", action="store_true",
                    help=f"smoke run: magnitudes {QUICK_MAGNITUDES_DEG} only (with --pairs 5 --j3 0: seconds)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--min-distance-mm", type=float, default=20.0)
    ap.add_argument("--min-visible", type=float, default=MIN_VISIBLE,
                    help="share of the tip marker the leg must leave in sight of each camera with "
                         "the tip at the target (0..1; 0: no test); targets the cameras cannot "
                         "see are redrawn")
    ap.add_argument("--noise-px", type=float, default=0.0, help="Gaussian pixel noise sigma [px]")
    ap.add_argument("--round", action="store_true", help="round measured pixels to whole pixels")
    ap.add_argument("--time-limit", type=float, default=10.0, help="per run [s]")
    ap.add_argument("--lvs-gain", type=float, default=baselines.LVS_GAIN)
    ap.add_argument("--ibvs-gain", type=float, default=baselines.IBVS_GAIN)
    ap.add_argument("--pbvs-gain", type=float, default=baselines.PBVS_GAIN)
    ap.add_argument("--adaptive-gain", action="store_true",
                    help="LVS with the controller's adaptive gain (lvs_controller adaptive_gain, its "
                         "default gain_at_zero/gain_at_infinity/slope_at_zero) in the model and the graph")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes")
    ap.add_argument("--out", help="output directory (default out/sweep; with --graph out/sweep_graph, so "
                    "that a graph sweep and the model's sweep of the same pairs can be compared)")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--progress", action="store_true", help="show the progress bar even without a tty")
    ap.add_argument("--graph", action="store_true",
                    help="LVS through the real node graph (lockstep simulated time) instead of the "
                         "in-process model")
    ap.add_argument("--conditions", nargs="+", metavar="NAME",
                    help="only these conditions (e.g. none cam_diff+10 joint_all-10)")
    ap.add_argument("--log-dir", default=None, help="--graph: node logs (default OUT/logs)")
    ap.add_argument("--pair-slice", metavar="START:STOP",
                    help="run only the pairs with these indices (the pairs are drawn as for all of "
                         "--pairs, so slices of one sweep run in separate processes share them)")
    ap.add_argument("--by-pair", action="store_true",
                    help="run pair 0 at every j3, then pair 1, ...: a sweep stopped early (its "
                         "runs.jsonl) covers every j3 alike")
    add_param_argument(ap, "blob_tracker.robust:=true")
    add_camera_arguments(ap)
    scene_args.add_arguments(ap)


def run(args) -> int:
    from ..experiments.sweep import QUICK_MAGNITUDES_DEG, conditions, parse_pair_slice
    ap = args.parser
    if (args.distortion or args.uncalibrated or args.camera_info_url or args.capture_skew) and not args.graph:
        ap.error("--distortion, --uncalibrated, --camera-info-url and --capture-skew need --graph "
                 "(the in-process model renders no image)")
    args.camera_overrides = overrides_from(args)
    if args.pairs < 1 or args.jobs < 1:
        ap.error("--pairs and --jobs must be at least 1")
    if not 0.0 <= args.min_visible <= 1.0:
        ap.error(f"--min-visible must be within 0..1, got {args.min_visible:g}")
    args.stereo_scene = scene_args.stereo_parameters(args, ap)
    if args.stereo_scene and not args.graph:
        ap.error("--background, --distractors and --camera-effects render a scene: they go with --graph")
    if args.param and not args.graph:
        ap.error("-p sets a node's parameter: it goes with --graph (the in-process model runs no node)")
    args.param_overrides = parse_overrides(args.param)
    if args.out is None:
        args.out = "out/sweep_graph" if args.graph else "out/sweep"
    if args.graph:
        args.methods, args.jobs = ["lvs"], 1
    if args.conditions:
        known = [c.name for c in conditions(QUICK_MAGNITUDES_DEG if args.quick else args.magnitudes_deg)]
        unknown = set(args.conditions) - set(known)
        if unknown:
            ap.error(f"unknown condition(s) {sorted(unknown)}; known: {known}")
    if args.pair_slice:
        try:
            parse_pair_slice(args.pair_slice)
        except ValueError as exc:
            ap.error(str(exc))
    return run_sweep(args, "lvs sweep " + " ".join(args.argv))


def run_sweep(args, command: str) -> int:
    from ..experiments.sweep import run_sweep
    return run_sweep(args, command)


def main(argv=None) -> int:
    return standalone(add_arguments, run, "lvs sweep", argv)


if __name__ == "__main__":
    sys.exit(main())

