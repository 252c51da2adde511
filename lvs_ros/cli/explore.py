"""`lvs explore --out BAG`: move the simulated leg through the R(j3) table's region (a reset of
the bridge to each sampled pose, the controller paused) and record lvs/binocular and
joint_states, for `lvs fit --from-bag BAG --out TABLE` (lvs_ros/experiments/explore.py)."""
from __future__ import annotations

import argparse
import json
import logging
import pathlib

from .main import standalone

log = logging.getLogger(__name__)


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.description = __doc__
    ap.add_argument("--out", required=True, metavar="BAG", help="bag directory to create (must not exist)")
    ap.add_argument("--points", type=int, default=60, help="poses per j3 value")
    ap.add_argument("--robot", default="hoap1",
                    help="URDF preset or .urdf path the experiment believes: the joint targets of the region")
    ap.add_argument("--sim-robot", default=None,
                    help="URDF the simulation runs, the 'true' robot (default: --robot)")
    ap.add_argument("--table", help="table whose region and j3 grid to explore "
                    "(default config/<robot>_lvs_table.yaml)")
    ap.add_argument("--j3", type=float, nargs="+", metavar="DEG", help="j3 values [deg] (default: the table's grid)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--frames-per-pose", type=int, default=4, help="lockstep frames each pose is held (>= 4)")
    ap.add_argument("--min-visible", type=float, default=0.9,
                    help="share of the tip marker in sight of each camera at a pose (0..1, 0: no test)")
    ap.add_argument("--log-dir", help="node logs (default: BAG.logs)")
    ap.add_argument("--json", help="write the summary to this JSON file")


def check(args) -> None:
    """The argument errors argparse's types do not catch (before any node starts)."""
    ap = args.parser
    if args.points < 1:
        ap.error(f"--points must be at least 1, got {args.points}")
    if args.frames_per_pose < 4:
        ap.error(f"--frames-per-pose must be at least 4, got {args.frames_per_pose}")
    if not 0.0 <= args.min_visible <= 1.0:
        ap.error(f"--min-visible must be within 0..1, got {args.min_visible:g}")
    if pathlib.Path(args.out).exists():
        ap.error(f"--out {args.out} exists: give a new bag directory")


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="lvs explore")
    add_arguments(ap)
    args = ap.parse_args(argv)
    args.parser = ap
    check(args)
    return args


def run(args) -> int:
    check(args)
    from ..core.kinematics import WorkspaceError
    from ..core.lvs_table import TableError
    from ..core.urdf_model import UrdfError
    from ..experiments.explore import ExploreConfig, run_explore
    out = pathlib.Path(args.out)
    cfg = ExploreConfig(robot=args.robot, sim_robot=args.sim_robot, table=args.table, points=args.points,
                        seed=args.seed, j3_deg=args.j3, frames_per_pose=args.frames_per_pose,
                        min_visible=args.min_visible, log_dir=args.log_dir or f"{out}.logs")
    try:
        summary = run_explore(cfg, out)
    except (TableError, UrdfError, WorkspaceError, ValueError) as exc:
        log.error(f"lvs explore: error: {exc}")
        return 1
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(summary, indent=1) + "\n")
    log.info(f"  next: lvs fit --from-bag {out} --out TABLE")
    return 0


def main(argv=None) -> int:
    return standalone(add_arguments, run, "lvs explore", argv)
