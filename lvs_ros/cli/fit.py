"""`lvs fit`: the paper's offline least-squares fits (sections 2.3 and 3.1), and with
--from-bag BAG the same table fitted from a recorded bag of the robot (`lvs explore`) instead of
its URDF: no kinematic model."""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import pathlib
import sys

import numpy as np

from ..core import fit
from ..core.kinematics import LEG_JOINTS, REDUNDANT_JOINT, LegEyeModel, WorkspaceError
from ..core.lvs_table import LvsTable, TableError, load_table, save_table
from ..core.urdf_model import load_robot

# The paper's eq. 4-5 (degrees for C; R is dimensionless), printed beside the reproduction.
PAPER_R = fit.PAPER_R_EQ4
PAPER_C_DEG = fit.PAPER_C_EQ5_DEG
# Eq. 4-5 are printed to 3 decimals: a reproduction agrees with an entry to its printed digits
# when they differ by at most half the last digit (R, and C in deg)
PRINTED_HALF_DIGIT = 0.0005


def _fmt_rows(M, fmt="{:9.3f}"):
    return [" ".join(fmt.format(x) for x in row) for row in np.atleast_2d(M)]


def report_3dof(result: fit.Fit3Dof, step_deg: float, out=None) -> None:
    out = out or sys.stdout
    R, C = result.visual.R, np.degrees(result.visual.C)
    print(f"3-DOF fit (section 2.3), j3 = 0, joint region {fit.PAPER_JOINT_REGION_DEG} deg, "
          f"grid every {step_deg:g} deg: {len(result.joints)} points", file=out)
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


def report_json(result: fit.Fit3Dof, step_deg: float, path: pathlib.Path) -> None:
    """The 3-DOF fit beside eq. 4-5 in the paper's units (R deg/deg, C deg), with the
    linearity comparison of Figs. 4-5 (joint residuals [deg] of the fits in V and in P)."""
    doc = {
        "R": result.visual.R.tolist(), "C": np.degrees(result.visual.C).tolist(),
        "R_paper": PAPER_R.tolist(), "C_paper": PAPER_C_DEG.tolist(),
        "units": {"R": "deg/deg", "C": "deg"},
        "grid_step_deg": step_deg, "points": len(result.joints),
        "residuals_deg": {name: {"rms": np.degrees(m.rms).tolist(), "max_abs": np.degrees(m.max_abs).tolist()}
                      for name, m in (("binocular", result.visual), ("cartesian", result.cartesian_map))},
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=2) + "\n")


def fit_table(model: LegEyeModel, args) -> tuple[LvsTable, fit.Fit4Dof]:
    scale = fit.region_scale(model) if args.r_scale is None else args.r_scale
    region = fit.spherical_region(model, scale)
    r_step = fit.TABLE2_R_STEP * scale if args.r_step is None else args.r_step
    nodes = fit.spherical_nodes(region["r"], np.radians(region["phi_deg"]), np.radians(region["psi_deg"]),
                                r_step, math.radians(args.angle_step_deg))
    j3_values = np.radians(np.arange(args.j3_min_deg, args.j3_max_deg + 1e-9, args.j3_step_deg))
    try:
        from tqdm import tqdm
        bar = tqdm(total=len(j3_values), desc="4-DOF fit (one per j3)", unit="fit",
                   disable=not sys.stderr.isatty() and not args.progress)
    except ImportError:  # pragma: no cover
        bar = None
    result = fit.fit_4dof(model, nodes, j3_values, progress=bar.update if bar else None)
    if bar:
        bar.close()
    meta = {
        "region": {
            "type": "spherical about the hip centre (docs/model.md)",
            "r_scale": float(scale),
            "r": [float(v) for v in region["r"]], "r_step": float(r_step),
            "phi": [math.radians(v) for v in region["phi_deg"]],
            "psi": [math.radians(v) for v in region["psi_deg"]],
            "angle_step": math.radians(args.angle_step_deg),
            "nodes": int(result.nodes_total),
        },
        "neck": [0.0, 0.0],
        "residuals": [
            {"j3": float(j3), "nodes_used": int(n), "rms": [float(v) for v in rms],
             "max_abs": [float(v) for v in mx]}
            for j3, n, rms, mx in zip(result.j3, result.nodes_used, result.rms, result.max_abs)],
    }
    table = LvsTable(j3=result.j3, R=result.R, C=result.C, joints=list(LEG_JOINTS),
                     urdf_sha256=model.robot.sha256, robot=args.robot, meta=meta)
    return table, result


def report_4dof(result: fit.Fit4Dof, out=None, scale: float = 1.0) -> None:
    out = out or sys.stdout
    r = result.nodes[:, 0]
    print(f"4-DOF fit (section 3.1): {result.nodes_total} nodal points of Table 2's region, "
          f"r = {r.min():.3f}..{r.max():.3f} m (Table 2's r x {scale:.3g}) about the hip centre", file=out)
    print("  j3[deg] nodes  rms j0   rms j1   rms j2 [deg] | max j0   max j1   max j2 [deg]", file=out)
    for j3, n, rms, mx in zip(result.j3, result.nodes_used, result.rms, result.max_abs):
        print(f"  {math.degrees(j3):6.1f} {n:6d} " + " ".join(f"{v:8.3f}" for v in np.degrees(rms))
              + " | " + " ".join(f"{v:8.3f}" for v in np.degrees(mx)), file=out)


def plot_coefficients(result: fit.Fit4Dof, directory: pathlib.Path, robot: str) -> list[pathlib.Path]:
    """Figs. 8-10: A_i, B_i, C_i (columns of R) and D_i (C, in deg) against j3, one PNG per i."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    directory.mkdir(parents=True, exist_ok=True)
    j3 = np.degrees(result.j3)
    paths = []
    for i in range(3):
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.6))
        for col, name in enumerate("ABC"):
            ax1.plot(j3, result.R[:, i, col], "o-", label=f"{name}{i}")
        ax1.set_xlabel("j3 [deg]")
        ax1.set_ylabel("coefficient [rad/rad]")
        ax1.legend()
        ax1.grid(True)
        ax2.plot(j3, np.degrees(result.C[:, i]), "o-", color="k", label=f"D{i}")
        ax2.set_xlabel("j3 [deg]")
        ax2.set_ylabel("constant term [deg]")
        ax2.legend()
        ax2.grid(True)
        fig.suptitle(f"{robot}: coefficients of j{i} = A{i} gamma + B{i} theta + C{i} delta + D{i}"
                     f" (paper Fig. {8 + i})")
        fig.tight_layout()
        path = directory / f"{robot}_coefficients_j{i}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    return paths


def plot_residuals(result: fit.Fit3Dof, directory: pathlib.Path, robot: str) -> pathlib.Path:
    """Figs. 4-5 as numbers: RMS and maximum joint residuals of j = R x + C with x = V and with
    x = P (the tip's Cartesian position), per joint."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    directory.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.4), sharey=False)
    x = np.arange(3)
    for ax, what in zip(axes, ("rms", "max_abs")):
        for k, (name, m) in enumerate((("binocular V", result.visual), ("Cartesian P", result.cartesian_map))):
            vals = np.degrees(getattr(m, what))
            bars = ax.bar(x + (k - 0.5) * 0.38, vals, 0.38, label=name)
            ax.bar_label(bars, fmt="%.2f", fontsize=7)
        ax.set_xticks(x, ["j0", "j1", "j2"])
        ax.set_ylabel(f"{'RMS' if what == 'rms' else 'max'} joint residual [deg]")
        ax.grid(True, axis="y")
        ax.legend(fontsize=8)
    fig.suptitle(f"{robot}: residuals of the linear fit j = R x + C, {len(result.joints)} grid points "
                 "(paper Figs. 4-5)", fontsize=9)
    fig.tight_layout()
    path = directory / f"{robot}_linearity_residuals.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_linearity(result: fit.Fit3Dof, directory: pathlib.Path, robot: str) -> pathlib.Path:
    """Figs. 4-6: the joint grid projected onto Cartesian and binocular space, and the
    binocular fit's prediction of the grid."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    directory.mkdir(parents=True, exist_ok=True)
    fig = plt.figure(figsize=(12, 4))
    for k, (data, title, labels) in enumerate((
            (result.cartesian * 1000.0, "joint grid in Cartesian space (Fig. 4)", ("x [mm]", "y [mm]", "z [mm]")),
            (np.degrees(result.binocular), "joint grid in binocular space (Fig. 5)",
             ("gamma [deg]", "theta [deg]", "delta [deg]")),
            (np.degrees(result.visual(result.binocular)), "j from the linear map (Fig. 6)",
             ("j0 [deg]", "j1 [deg]", "j2 [deg]")))):
        ax = fig.add_subplot(1, 3, k + 1, projection="3d")
        ax.scatter(*data.T, s=3, c=np.degrees(result.joints[:, 2]), cmap="viridis")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel(labels[0])
        ax.set_ylabel(labels[1])
        ax.set_zlabel(labels[2])
    fig.tight_layout()
    path = directory / f"{robot}_linearity_3dof.png"
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


# ---------- --from-bag: R(j3), C(j3) from the robot's recorded (V, j) pairs ----------
BAG_BINOCULAR = "/lvs/binocular"
BAG_JOINT_STATES = "/joint_states"
POSE_TOL = 1e-3       # [rad] joint_states this close in j0..j3 hold the same (still) pose
SETTLE_AFTER = 2      # frames of a pose that must follow a pair's for it to count (see pair_samples)


def bag_sha256(path) -> str:
    """sha256 of a bag's recorded data: the bytes of its .mcap files in the reader's order
    (metadata.yaml, which `lvs bag reindex` may rewrite, is not part of it)."""
    from ..bag.reader import BagReader
    h = hashlib.sha256()
    for f in BagReader(path).files:
        with open(f.path, "rb") as stream:
            for block in iter(lambda: stream.read(1 << 20), b""):
                h.update(block)
    return h.hexdigest()


def read_bag_samples(path) -> tuple[dict, dict]:
    """The bag's lvs/binocular and joint_states by header stamp [ns]:
    ({stamp: (V tip (3,) [rad], tip_valid)}, {stamp: {joint name: position [rad]}}); a stamp seen
    twice on a topic keeps its first message."""
    from rclpy.serialization import deserialize_message
    from ..bag.player import message_class
    from ..bag.reader import BagReader
    binocular, joints = {}, {}
    classes = {}
    for m in BagReader(path).messages(topics=[BAG_BINOCULAR, BAG_JOINT_STATES]):
        cls = classes.setdefault(m.type, message_class(m.type))
        msg = deserialize_message(m.data, cls)
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if m.topic == BAG_BINOCULAR:
            binocular.setdefault(stamp, (np.array(msg.tip, float), bool(msg.tip_valid)))
        else:
            joints.setdefault(stamp, dict(zip(msg.name, map(float, msg.position))))
    return binocular, joints


def pair_samples(binocular: dict, joints: dict, names=(*LEG_JOINTS, REDUNDANT_JOINT),
                 pose_tol: float = POSE_TOL, settle_after: int = SETTLE_AFTER,
                 all_frames: bool = False) -> tuple[np.ndarray, np.ndarray, dict]:
    """(V, j) pairs of the same header stamp (exact match: in lockstep the whole graph copies
    the frame's stamp, joint_states -> image -> features -> binocular state).

    `lvs explore` holds each pose still for some frames. A pair counts when the joint_states
    of the frame before it and of the settle_after frames after it hold the same pose (within
    pose_tol in every one of j0..j3): the first frame of a pose and its last settle_after are
    left out, since binocular_space may have taken the camera angles of the next pose for
    them (a frame is at most two frames ahead of the binocular state in the lockstep graph).
    Of each still pose the first counted pair is kept (all_frames: every counted pair), so
    that every pose weighs the same. Returns V (n, 3), q (n, 4) = j0, j1, j2, j3 [rad] and
    the counts of what was left out and why."""
    stamps = sorted(joints)
    q = np.array([[joints[s].get(n, np.nan) for n in names] for s in stamps]).reshape(-1, len(names))
    index = {s: i for i, s in enumerate(stamps)}
    counts = {"binocular": len(binocular), "joint_states": len(joints),
              "unmatched_binocular": 0, "unmatched_joint_states": len(set(joints) - set(binocular)),
              "tip_invalid": 0, "joint_missing": 0, "not_settled": 0, "same_pose": 0, "pairs": 0}
    V_out, q_out, last_pose = [], [], None
    for s in sorted(binocular):
        v, valid = binocular[s]
        i = index.get(s)
        if i is None:
            counts["unmatched_binocular"] += 1
            continue
        if not valid:
            counts["tip_invalid"] += 1
            continue
        if not np.all(np.isfinite(q[i])):
            counts["joint_missing"] += 1
            continue
        window = q[max(i - 1, 0):i + settle_after + 1]
        if i == 0 or len(window) < settle_after + 2 or np.abs(window - q[i]).max() > pose_tol:
            counts["not_settled"] += 1
            continue
        if not all_frames and last_pose is not None and np.abs(q[i] - last_pose).max() <= pose_tol:
            counts["same_pose"] += 1
            continue
        last_pose = q[i]
        V_out.append(v)
        q_out.append(q[i])
    counts["pairs"] = len(V_out)
    return np.array(V_out).reshape(-1, 3), np.array(q_out).reshape(-1, len(names)), counts


def fit_from_bag(path, robot: str = "", j3_tol: float = fit.J3_BIN_TOL, min_samples: int = 8,
                 all_frames: bool = False) -> tuple[LvsTable, fit.SampleFit, dict]:
    """The table of a bag: pair_samples, then core.fit.fit_from_samples per j3 bin."""
    binocular, joints = read_bag_samples(path)
    V, q, counts = pair_samples(binocular, joints, all_frames=all_frames)
    result = fit.fit_from_samples(V, q[:, :3], q[:, 3], tol=j3_tol, min_samples=min_samples)
    sha = bag_sha256(path)
    meta = {
        "fit": "one least-squares fit of j = R V + C per j3 bin (lvs fit --from-bag)",
        "source": {"bag": str(path), "topics": [BAG_BINOCULAR, BAG_JOINT_STATES],
                   "pairing": "exact header stamp; one pair per still pose", "j3_bin_tol": float(j3_tol),
                   **{k: int(v) for k, v in counts.items()},
                   "bins_dropped": [{"j3": c, "samples": n} for c, n in result.bins_dropped]},
        "residuals": [
            {"j3": float(j3), "samples_used": int(n), "rms": [float(v) for v in rms],
             "max_abs": [float(v) for v in mx]}
            for j3, n, rms, mx in zip(result.j3, result.samples_used, result.rms, result.max_abs)],
    }
    table = LvsTable(j3=result.j3, R=result.R, C=result.C, joints=list(LEG_JOINTS), robot=robot,
                     meta=meta, bag_sha256=sha)
    return table, result, counts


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
        print(f"lvs fit: error: {exc}", file=sys.stderr)
        return 1
    print(f"bag {args.from_bag} (sha256 {table.bag_sha256[:12]})")
    report_bag_fit(table, result, counts, reference)
    out = pathlib.Path(args.output)
    save_table(out, table)
    print(f"  wrote {out}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="lvs fit", description=__doc__)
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
    args = ap.parse_args(argv)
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
        report_3dof(result3, args.step_deg)
        if args.json:
            report_json(result3, args.step_deg, pathlib.Path(args.json))
            print(f"  wrote {args.json}")
        if plots:
            print(f"  wrote {plot_linearity(result3, plots, args.robot)}")
            print(f"  wrote {plot_residuals(result3, plots, args.robot)}")
    if args.no_table:
        return 0
    try:
        table, result4 = fit_table(model, args)
    except WorkspaceError as exc:
        print(f"4-DOF table not fitted for {args.robot}: Table 2's region is not reachable ({exc})")
        return 0
    report_4dof(result4, scale=table.meta["region"]["r_scale"])
    out = pathlib.Path(args.output or f"config/{args.robot}_lvs_table.yaml")
    save_table(out, table)
    print(f"  wrote {out}")
    if plots:
        for path in plot_coefficients(result4, plots, args.robot):
            print(f"  wrote {path}")
    return 0
