"""The offline fits beside core/fit.py: the R(j3) table of the URDF and the 3-DOF fit's JSON,
(V, j) pairs from a bag of the robot (`lvs explore`) and the table fitted from them, and the
figures of the paper's fits (Figs. 4-6, 8-10). `lvs fit` parses its arguments, calls these and
prints their reports."""
from __future__ import annotations

import hashlib
import json
import math
import pathlib
import sys

import numpy as np

from ..core import fit
from ..core.kinematics import LEG_JOINTS, REDUNDANT_JOINT, LegEyeModel
from ..core.lvs_table import LvsTable
from . import plotting


# ---------- the paper's fits from the URDF ----------
def report_json(result: fit.Fit3Dof, step_deg: float, path: pathlib.Path) -> None:
    """The 3-DOF fit beside eq. 4-5 in the paper's units (R deg/deg, C deg), with the
    linearity comparison of Figs. 4-5 (joint residuals [deg] of the fits in V and in P)."""
    doc = {
        "R": result.visual.R.tolist(), "C": np.degrees(result.visual.C).tolist(),
        "R_paper": fit.PAPER_R_EQ4.tolist(), "C_paper": fit.PAPER_C_EQ5_DEG.tolist(),
        "units": {"R": "deg/deg", "C": "deg"},
        "grid_step_deg": step_deg, "points": len(result.joints),
        "residuals_deg": {name: {"rms": np.degrees(m.rms).tolist(), "max_abs": np.degrees(m.max_abs).tolist()}
                      for name, m in (("binocular", result.visual), ("cartesian", result.cartesian_map))},
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=2) + "\n")


def fit_table(model: LegEyeModel, robot: str, r_scale: float | None = None, r_step: float | None = None,
              angle_step_deg: float = 10.0, j3_deg: tuple = (0.0, 70.0, 10.0),
              progress: bool = False) -> tuple[LvsTable, fit.Fit4Dof]:
    """Section 3.1: the R(j3) table over Table 2's region (r scaled by r_scale, default the
    chain's reach over the paper's; radial step r_step [m], angular angle_step_deg), one fit per
    j3 of j3_deg = (first, last, step) [deg]; a progress bar on a terminal (or with progress).
    WorkspaceError where the region is not reachable."""
    scale = fit.region_scale(model) if r_scale is None else r_scale
    region = fit.spherical_region(model, scale)
    r_step = fit.TABLE2_R_STEP * scale if r_step is None else r_step
    nodes = fit.spherical_nodes(region["r"], np.radians(region["phi_deg"]), np.radians(region["psi_deg"]),
                                r_step, math.radians(angle_step_deg))
    j3_values = np.radians(np.arange(j3_deg[0], j3_deg[1] + 1e-9, j3_deg[2]))
    try:
        from tqdm import tqdm
        bar = tqdm(total=len(j3_values), desc="4-DOF fit (one per j3)", unit="fit",
                   disable=not sys.stderr.isatty() and not progress)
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
            "angle_step": math.radians(angle_step_deg),
            "nodes": int(result.nodes_total),
        },
        "neck": [0.0, 0.0],
        "residuals": [
            {"j3": float(j3), "nodes_used": int(n), "rms": [float(v) for v in rms],
             "max_abs": [float(v) for v in mx]}
            for j3, n, rms, mx in zip(result.j3, result.nodes_used, result.rms, result.max_abs)],
    }
    table = LvsTable(j3=result.j3, R=result.R, C=result.C, joints=list(LEG_JOINTS),
                     urdf_sha256=model.robot.sha256, robot=robot, meta=meta)
    return table, result


# ---------- R(j3), C(j3) from the robot's recorded (V, j) pairs ----------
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
    twice on a topic keeps its first message. Decoded by rosbags with the message definitions
    the bag itself carries, so a bag recorded before a message gained a field still reads."""
    from rosbags.highlevel import AnyReader
    binocular, joints = {}, {}
    if not pathlib.Path(path).exists():
        raise ValueError(f"{path} does not exist")
    try:
        with AnyReader([pathlib.Path(path)]) as reader:
            wanted = [c for c in reader.connections if c.topic in (BAG_BINOCULAR, BAG_JOINT_STATES)]
            for conn, _, raw in reader.messages(connections=wanted):
                msg = reader.deserialize(raw, conn.msgtype)
                stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
                if conn.topic == BAG_BINOCULAR:
                    binocular.setdefault(stamp, (np.array(msg.tip, float), bool(msg.tip_valid)))
                else:
                    joints.setdefault(stamp, dict(zip(msg.name, map(float, msg.position))))
    except Exception as exc:    # rosbags raises its own error types for a broken bag
        raise ValueError(f"{path}: cannot read the bag's {BAG_BINOCULAR} and {BAG_JOINT_STATES}: "
                         f"{type(exc).__name__}: {exc}") from None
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


# ---------- figures ----------
def plot_coefficients(result: fit.Fit4Dof, directory: pathlib.Path, robot: str) -> list[pathlib.Path]:
    """Figs. 8-10: A_i, B_i, C_i (columns of R) and D_i (C, in deg) against j3, one PNG per i."""
    plt = plotting.pyplot()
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
        paths.append(plotting.save(fig, directory / f"{robot}_coefficients_j{i}.png", dpi=90))
    return paths


def plot_residuals(result: fit.Fit3Dof, directory: pathlib.Path, robot: str) -> pathlib.Path:
    """Figs. 4-5 as numbers: RMS and maximum joint residuals of j = R x + C with x = V and with
    x = P (the tip's Cartesian position), per joint."""
    plt = plotting.pyplot()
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
    return plotting.save(fig, directory / f"{robot}_linearity_residuals.png", dpi=90)


def plot_linearity(result: fit.Fit3Dof, directory: pathlib.Path, robot: str) -> pathlib.Path:
    """Figs. 4-6: the joint grid projected onto Cartesian and binocular space, and the
    binocular fit's prediction of the grid."""
    plt = plotting.pyplot()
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
    return plotting.save(fig, directory / f"{robot}_linearity_3dof.png", dpi=80)
