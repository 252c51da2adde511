"""`lvs fit`: the paper's offline least-squares fits (sections 2.3 and 3.1), and with
--from-bag BAG the same table fitted from a recorded bag of the robot (`lvs explore`) instead of
its URDF: no kinematic model."""
from __future__ import annotations

import argparse
import logging
import math
import pathlib
import sys

import numpy as np

from ..core import fit
from ..core.kinematics import LegEyeModel, WorkspaceError
from ..core.lvs_table import LvsTable, TableError, load_table, save_table
from ..core.urdf_model import load_robot
from ..experiments.fitting import (fit_from_bag, fit_table, plot_coefficients, plot_linearity, plot_residuals,
                                   report_json)
from .main import standalone

log = logging.getLogger(__name__)

# The paper's eq. 4-5 (degrees for C; R is dimensionless), printed beside the reproduction.
PAPER_R = fit.PAPER_R_EQ4
PAPER_C_DEG = fit.PAPER_C_EQ5_DEG
# Eq. 4-5 are printed to 3 decimals: a reproduction agrees with an entry to its printed digits
# when they differ by at most half the last digit (R, and C in deg)
PRINTED_HALF_DIGIT = 0.0005


def _fmt_rows(M, fmt="{:9.3f}"):
    return [" ".join(fmt.format(x) for x in row) for row in np.atleast_2d(M)]


def report_3dof(result: fit.Fit3Dof, step_deg: float, out=None, robot: str = "paper") -> None:
    """The 3-DOF fit beside the paper's eq. 4-5. For a robot other than the paper's set-up
    (urdf/paper.urdf) the differences are those of its geometry, and the report says so."""
    out = out or sys.stdout
    R, C = result.visual.R, np.degrees(result.visual.C)
    print(f"3-DOF fit (section 2.3), j3 = 0, joint region {fit.PAPER_JOINT_REGION_DEG} deg, "
          f"grid every {step_deg:g} deg: {len(result.joints)} points", file=out)
    if robot != "paper":
        print(f"  eq. 4-5 are the paper's robot's (urdf/paper.urdf); {robot} has another geometry, so its R and C "
              "differ from them by design: `lvs fit --robot paper` reproduces eq. 4-5", file=out)
    print("  R (this fit)                    | R (paper eq. 4)                 | difference", file=out)
    for a, b, d in zip(_fmt_rows(R), _fmt_rows(PAPER_R), _fmt_rows(R - PAPER_R)):
        print(f"  {a} | {b} | {d}", file=out)
    print("  C [deg] (this fit) | C (paper eq. 5) | difference", file=out)
    for a, b in zip(C, PAPER_C_DEG):
        print(f"  {a:18.3f} | {b:15.3f} | {a - b:10.3f}", file=out)
    dR, dC = np.abs(R - PAPER_R), np.abs(C - PAPER_C_DEG)
    off = [f"R[{i}][{k}] = {R[i, k]:.4f} vs {PAPER_R[i, k]:.3f}" for i, k in zip(*np.nonzero(dR > PRINTED_HALF_DIGIT))]
    off += [f"C[{i}] = {C[i]:.4f} vs {PAPER_C_DEG[i]:.3f} deg" for i in np.nonzero(dC > PRINTED_HALF_DIGIT)[0]]
    print(f"  largest |difference|: R {dR.max():.4f}, C {dC.max():.4f} deg; entries beyond the printed "
          f"digits (> {PRINTED_HALF_DIGIT}): " + ("; ".join(off) if off else "none"), file=out)
    if np.abs(R[0, 1] - PAPER_R[0, 1]) > PRINTED_HALF_DIGIT and np.all(np.delete(dR.ravel(), 1) <= PRINTED_HALF_DIGIT):
        print(f"  R[0][1]: {R[0, 1]:.3f} against the printed {PAPER_R[0, 1]:.3f}, probably a misprint "
              "(the other 11 entries agree to the printed third decimal)", file=out)


def report_4dof(result: fit.Fit4Dof, out=None, scale: float = 1.0) -> None:
    out = out or sys.stdout
    r = result.nodes[:, 0]
    print(f"4-DOF fit (section 3.1): {result.nodes_total} nodal points of Table 2's region, "
          f"r = {r.min():.3f}..{r.max():.3f} m (Table 2's r x {scale:.3g}) about the hip centre", file=out)
    print("  j3[deg] nodes  rms j0   rms j1   rms j2 [deg] | max j0   max j1   max j2 [deg]", file=out)
    for j3, n, rms, mx in zip(result.j3, result.nodes_used, result.rms, result.max_abs):
        print(f"  {math.degrees(j3):6.1f} {n:6d} " + " ".join(f"{v:8.3f}" for v in np.degrees(rms))
              + " | " + " ".join(f"{v:8.3f}" for v in np.degrees(mx)), file=out)


def report_bag_fit(table: LvsTable, result: fit.SampleFit, counts: dict, reference: LvsTable | None = None,
                   out=None) -> None:
    out = out or sys.stdout
    print(f"pairs: {counts['binocular']} binocular states, {counts['joint_states']} joint_states; "
          f"{counts['unmatched_binocular']} binocular states without joint_states of their stamp, "
          f"{counts['unmatched_joint_states']} joint_states without a binocular state, "
          f"{counts['tip_invalid']} with the tip not seen, {counts['not_settled']} not settled, "
          f"{counts['same_pose']} repeats of a pose; {counts['pairs']} pairs fitted", file=out)
    for c, n in result.bins_dropped:
        print(f"  j3 = {math.degrees(c):.2f} deg left out: {n} pairs (fewer than the minimum)", file=out)
    print("  j3[deg] pairs  rms j0   rms j1   rms j2 [deg] | max j0   max j1   max j2 [deg]"
          + (" | vs reference: max|dR|  max|dC| [deg]" if reference else ""), file=out)
    for k, (j3, n, rms, mx) in enumerate(zip(result.j3, result.samples_used, result.rms, result.max_abs)):
        line = (f"  {math.degrees(j3):6.2f} {n:6d} " + " ".join(f"{v:8.3f}" for v in np.degrees(rms))
                + " | " + " ".join(f"{v:8.3f}" for v in np.degrees(mx)))
        if reference is not None:
            try:
                R, C = reference.interpolate(float(j3), margin=math.radians(1.0))
                line += f" | {np.abs(result.R[k] - R).max():8.3f} {np.degrees(np.abs(result.C[k] - C)).max():8.3f}"
            except TableError:
                line += " | outside the reference's j3 range"
        print(line, file=out)


def main_from_bag(args) -> int:
    from ..bag.format import BagError
    try:
        reference = load_table(args.compare) if args.compare else None
        table, result, counts = fit_from_bag(args.from_bag, args.robot, math.radians(args.j3_tol_deg),
                                             args.min_samples, args.all_frames)
    except (OSError, TableError, ValueError, BagError) as exc:
        log.error(f"lvs fit: error: {exc}")
        return 1
    print(f"bag {args.from_bag} (sha256 {table.bag_sha256[:12]})")
    report_bag_fit(table, result, counts, reference)
    out = pathlib.Path(args.output)
    save_table(out, table)
    log.info(f"  wrote {out}")
    return 0


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.description = __doc__
    ap.add_argument("--robot", default="hoap1", help="URDF preset (paper, hoap1) or a .urdf path")
    ap.add_argument("--step-deg", type=float, default=fit.PAPER_GRID_STEP_DEG,
                    help="3-DOF joint grid step [deg] (the paper's: 10)")
    ap.add_argument("--json", help="write the 3-DOF fit beside eq. 4-5 to this JSON file")
    ap.add_argument("--r-scale", type=float, default=None,
                    help="factor on Table 2's r (default: the chain's reach / 0.232 m; 1 for hoap1)")
    ap.add_argument("--r-step", type=float, default=None,
                    help="4-DOF radial node step [m] (default: 0.01 m x the r scale)")
    ap.add_argument("--angle-step-deg", type=float, default=10.0, help="4-DOF angular node step [deg]")
    ap.add_argument("--j3-min-deg", type=float, default=0.0)
    ap.add_argument("--j3-max-deg", type=float, default=70.0)
    ap.add_argument("--j3-step-deg", type=float, default=10.0, help="j3 grid step [deg] (finer: 5)")
    ap.add_argument("--output", "--out", help="table path (default config/<robot>_lvs_table.yaml; "
                    "required with --from-bag)")
    ap.add_argument("--from-bag", metavar="BAG", help="fit the table from a bag of lvs/binocular and joint_states "
                    "(`lvs explore`) instead of the URDF")
    ap.add_argument("--j3-tol-deg", type=float, default=math.degrees(fit.J3_BIN_TOL),
                    help="--from-bag: j3 readings this close to a bin's value belong to it [deg]")
    ap.add_argument("--min-samples", type=int, default=8, help="--from-bag: fewest pairs a j3 bin is fitted with")
    ap.add_argument("--all-frames", action="store_true",
                    help="--from-bag: every settled frame of a pose, not one pair per pose")
    ap.add_argument("--compare", metavar="TABLE", help="--from-bag: print the differences to this table")
    ap.add_argument("--plots", help="directory for the PNG plots (default: no plots)")
    ap.add_argument("--no-3dof", action="store_true", help="skip the section 2.3 fit")
    ap.add_argument("--no-table", action="store_true", help="skip the section 3.1 table")
    ap.add_argument("--progress", action="store_true", help="show the progress bar even without a tty")


def run(args) -> int:
    ap = args.parser
    if args.from_bag:
        if not args.output:
            ap.error("--from-bag needs --out TABLE")
        if args.j3_tol_deg <= 0 or args.min_samples < 4:
            ap.error("--j3-tol-deg must be > 0 and --min-samples at least 4")
        return main_from_bag(args)
    if args.compare or args.all_frames:
        ap.error("--compare and --all-frames go with --from-bag")

    model = LegEyeModel(load_robot(args.robot))
    plots = pathlib.Path(args.plots) if args.plots else None
    print(f"robot {args.robot}: {model.robot.path} (sha256 {model.robot.sha256[:12]})")
    if not args.no_3dof:
        result3 = fit.fit_3dof(model, step_deg=args.step_deg)
        report_3dof(result3, args.step_deg, robot=args.robot)
        if args.json:
            report_json(result3, args.step_deg, pathlib.Path(args.json))
            log.info(f"  wrote {args.json}")
        if plots:
            log.info(f"  wrote {plot_linearity(result3, plots, args.robot)}")
            log.info(f"  wrote {plot_residuals(result3, plots, args.robot)}")
    if args.no_table:
        return 0
    try:
        table, result4 = fit_table(model, args.robot, args.r_scale, args.r_step, args.angle_step_deg,
                                   (args.j3_min_deg, args.j3_max_deg, args.j3_step_deg), args.progress)
    except WorkspaceError as exc:
        log.warning(f"4-DOF table not fitted for {args.robot}: Table 2's region is not reachable ({exc})")
        return 0
    report_4dof(result4, scale=table.meta["region"]["r_scale"])
    out = pathlib.Path(args.output or f"config/{args.robot}_lvs_table.yaml")
    save_table(out, table)
    log.info(f"  wrote {out}")
    if plots:
        for path in plot_coefficients(result4, plots, args.robot):
            log.info(f"  wrote {path}")
    return 0


def main(argv=None) -> int:
    return standalone(add_arguments, run, "lvs fit", argv)
