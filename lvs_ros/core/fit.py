"""Offline least-squares linear approximation of the inverse kinematics (sections 2.3, 3.1).

j = R V + C (eq. 3) over a region of the leg's workspace; for the 4-DOF leg one fit per value
of the redundant joint j3, giving R(j3), C(j3) (eq. 7-9)."""
from __future__ import annotations

import dataclasses
import itertools
import math
from typing import Callable, Iterable

import numpy as np

from .binocular import binocular_from_camera_angles
from .kinematics import LegEyeModel, WorkspaceError

# Section 2.3: -20 <= j0 <= 20, 20 <= j1 <= 60, 60 <= j2 <= 100 [deg], every 10 deg
PAPER_JOINT_REGION_DEG = ((-20.0, 20.0), (20.0, 60.0), (60.0, 100.0))
PAPER_GRID_STEP_DEG = 10.0
# Eq. 4-5 as printed: R [deg/deg = rad/rad] and C [deg] of j = R V + C (delta positive upward)
PAPER_R_EQ4 = np.array([[-1.432, -0.148, -1.144], [-9.234, -2.207, 0.303], [16.888, 1.678, -0.439]])
PAPER_C_EQ5_DEG = np.array([3.086, 162.869, -99.663])
# Table 2 (r in mm in the paper, printed with a degree sign; see docs/model.md), read for a leg
# of reach TABLE2_REACH: Table 1's L1 + L2 = 1.160 m at the HOAP-1 scale 0.2, the only reading
# under which r = 0.110..0.210 m is reachable. spherical_region scales r to another chain.
PAPER_SPHERICAL_REGION = {"r": (0.110, 0.210), "phi_deg": (70.0, 140.0), "psi_deg": (35.0, 90.0)}
TABLE2_REACH = 0.232  # [m]
TABLE2_R_STEP = 0.010  # [m] node spacing in r at TABLE2_REACH


def reach(model: LegEyeModel) -> float:
    """Distance [m] from the hip centre to the tip with the leg straight (all joints 0):
    L1 + L2, from the URDF."""
    return float(np.linalg.norm(model.tip_position(np.zeros(3), 0.0) - model.hip_center))


def region_scale(model: LegEyeModel) -> float:
    """Factor that places Table 2's r on the model's chain: reach(model) / TABLE2_REACH
    (1 for hoap1, 5 for the paper preset's 1.16 m chain), rounded to 1e-9 so that a chain of
    reach TABLE2_REACH gets Table 2's numbers exactly."""
    return round(reach(model) / TABLE2_REACH, 9)


def spherical_region(model: LegEyeModel, r_scale: float | None = None) -> dict:
    """Table 2's region about the model's hip centre with r [m] times r_scale (default
    region_scale(model)); the angles are Table 2's."""
    k = region_scale(model) if r_scale is None else float(r_scale)
    region = dict(PAPER_SPHERICAL_REGION)
    region["r"] = tuple(k * r for r in PAPER_SPHERICAL_REGION["r"])
    return region


def region_centre(model: LegEyeModel, region=None) -> np.ndarray:
    """The base_link point at the middle of a spherical region about the model's hip (default:
    Table 2's, scaled to the model's chain by spherical_region)."""
    region = spherical_region(model) if region is None else region
    r, phi, psi = (sum(region[k]) / 2.0 for k in ("r", "phi_deg", "psi_deg"))
    return model.spherical_to_cartesian(r, np.radians(phi), np.radians(psi))


@dataclasses.dataclass
class LinearMap:
    """y = R x + C fitted by least squares, with the residuals y - (R x + C) on the data."""
    R: np.ndarray
    C: np.ndarray
    residuals: np.ndarray  # (n, m)

    @property
    def rms(self) -> np.ndarray:
        return np.sqrt(np.mean(self.residuals ** 2, axis=0))

    @property
    def max_abs(self) -> np.ndarray:
        return np.max(np.abs(self.residuals), axis=0)

    def __call__(self, x) -> np.ndarray:
        return np.asarray(x) @ self.R.T + self.C


def least_squares_map(X: np.ndarray, Y: np.ndarray) -> LinearMap:
    """Fit Y ~ X R^T + C (rows are samples)."""
    X = np.asarray(X, dtype=float)
    Y = np.asarray(Y, dtype=float)
    A = np.hstack([X, np.ones((len(X), 1))])
    coef, *_ = np.linalg.lstsq(A, Y, rcond=None)
    R, C = coef[:-1].T, coef[-1]
    return LinearMap(R=R, C=C, residuals=Y - (X @ R.T + C))


def binocular_of_point(model: LegEyeModel, p, neck=(0.0, 0.0)) -> np.ndarray:
    """Exact binocular coordinates of a point: eq. 1 at the camera angles that fixate it."""
    return binocular_from_camera_angles(*model.fixation_angles(p, neck=neck))


def binocular_of_points(model: LegEyeModel, P, neck=(0.0, 0.0)) -> np.ndarray:
    """binocular_of_point for n points at once: P (n, 3) [m] -> V (n, 3) [rad], eq. 1 at the
    fixating camera angles; NaN rows where a point cannot be fixated (where binocular_of_point
    raises WorkspaceError)."""
    a, _ = model.fixation_angles_batch(P, neck=neck)
    return np.column_stack([a[:, 0] - a[:, 1], (a[:, 0] + a[:, 1]) / 2.0, a[:, 2]])


def grid(ranges, step: float) -> np.ndarray:
    """Every `step` from each lower bound up to and including the upper bound."""
    axes = [np.arange(lo, hi + 1e-9 * max(1.0, abs(hi)), step) for lo, hi in ranges]
    return np.array(list(itertools.product(*axes)))


@dataclasses.dataclass
class Fit3Dof:
    joints: np.ndarray       # (n, 3) [rad]
    binocular: np.ndarray    # (n, 3) [rad]
    cartesian: np.ndarray    # (n, 3) tip in base_link [m]
    visual: LinearMap        # j = R V + C
    cartesian_map: LinearMap # j = R' P + C'


def fit_3dof(model: LegEyeModel, step_deg: float = PAPER_GRID_STEP_DEG,
             region_deg=PAPER_JOINT_REGION_DEG, neck=(0.0, 0.0), batch: bool = True) -> Fit3Dof:
    """Section 2.3: j3 = 0, a grid over the paper's joint region (every 10 deg as in the
    paper: 125 points), fitted in binocular visual space and, for comparison (Figs. 4-5), in
    Cartesian space. batch=True projects all grid points at once (the same numbers to
    rounding); batch=False one point at a time."""
    joints = np.radians(grid(region_deg, step_deg))
    if batch:
        cart = model.tip_positions(joints, 0.0)
        vis = binocular_of_points(model, cart, neck)
        if np.isnan(vis).any():
            p = cart[np.isnan(vis).any(axis=1)][0]
            raise WorkspaceError(f"cannot fixate {np.round(p, 4).tolist()}")
    else:
        cart = np.array([model.tip_position(j, 0.0) for j in joints])
        vis = np.array([binocular_of_point(model, p, neck) for p in cart])
    return Fit3Dof(joints, vis, cart, least_squares_map(vis, joints), least_squares_map(cart, joints))


def spherical_nodes(r_range, phi_range, psi_range, r_step: float, angle_step: float) -> np.ndarray:
    """Nodal points (r, phi, psi) of Table 2's region: r [m], angles [rad]."""
    axes = [np.arange(lo, hi + 1e-9, st) for (lo, hi), st in
            ((r_range, r_step), (phi_range, angle_step), (psi_range, angle_step))]
    return np.array(list(itertools.product(*axes)))


@dataclasses.dataclass
class Fit4Dof:
    j3: np.ndarray            # (k,) [rad]
    R: np.ndarray             # (k, 3, 3)
    C: np.ndarray             # (k, 3) [rad]
    rms: np.ndarray           # (k, 3) [rad]
    max_abs: np.ndarray       # (k, 3) [rad]
    nodes_used: np.ndarray    # (k,)
    nodes_total: int
    nodes: np.ndarray         # (n, 3) the (r, phi, psi) nodes
    binocular: np.ndarray     # (n, 3) V of every node (nan where not fixatable)


def fit_4dof(model: LegEyeModel, nodes: np.ndarray, j3_values: Iterable[float],
             neck=(0.0, 0.0), progress: Callable[[int], None] | None = None,
             batch: bool = True) -> Fit4Dof:
    """Section 3.1: the tip at every nodal point, j3 at each value, j0..j2 by inverse
    kinematics, and one least-squares fit of j = R V + C per j3. Nodes that are out of reach
    within the joint limits for a j3 are left out of that fit and counted.

    The inverse kinematics walks the nodes in order, each seeded from the last node's
    solution. batch=True (the default) solves that recurrence for all nodes and all j3 at
    once (inverse_kinematics_by_continuation); batch=False is the node-by-node loop."""
    if batch:
        return _fit_4dof_batch(model, nodes, j3_values, neck, progress)
    points = np.array([model.spherical_to_cartesian(*n) for n in nodes])
    vis = np.full((len(points), 3), np.nan)
    for i, p in enumerate(points):
        try:
            vis[i] = binocular_of_point(model, p, neck)
        except WorkspaceError:
            pass
    j3_values = np.asarray(list(j3_values), dtype=float)
    Rs, Cs, rms, mx, used = [], [], [], [], []
    for j3 in j3_values:
        J, V, seed = [], [], None
        for p, v in zip(points, vis):
            if np.isnan(v).any():
                continue
            try:
                seed = model.inverse_kinematics(p, j3, seed=seed)
            except WorkspaceError:
                seed = None
                continue
            J.append(seed)
            V.append(v)
        if len(J) < 4:
            raise WorkspaceError(f"only {len(J)} nodes reachable at j3 = {np.degrees(j3):.1f} deg")
        fit = least_squares_map(np.array(V), np.array(J))
        Rs.append(fit.R)
        Cs.append(fit.C)
        rms.append(fit.rms)
        mx.append(fit.max_abs)
        used.append(len(J))
        if progress:
            progress(1)
    return Fit4Dof(j3_values, np.array(Rs), np.array(Cs), np.array(rms), np.array(mx),
                   np.array(used), len(points), nodes, vis)


def inverse_kinematics_by_continuation(model: LegEyeModel, P: np.ndarray, j3_values: np.ndarray,
                                       seed_tol: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
    """j0..j2 [rad] of the points P (n, 3) [m] for each j3 in j3_values (k,) [rad], as the
    node-by-node loop finds them: point i seeded from point i-1's solution (no seed after a
    failure or for the first point). Returns (j (k, n, 3), ok (k, n)).

    The recurrence j_i = IK(p_i, seed = j_{i-1}) is solved by fixed-point passes over the whole
    batch: pass 0 seeds nothing; each later pass re-solves only the rows whose seed moved by
    more than seed_tol [rad] (or became or stopped being "none"). After pass m the first m rows
    are final, so this ends; where the solution from the default seeds is already the one the
    walk finds it ends after pass 1."""
    k, n = len(j3_values), len(P)
    Pk = np.broadcast_to(P, (k, n, 3)).reshape(-1, 3)
    j3k = np.repeat(np.asarray(j3_values, dtype=float), n)
    sol, ok = model.inverse_kinematics_batch(Pk, j3k)
    sol, ok = sol.reshape(k, n, 3), ok.reshape(k, n)
    seeds = np.full((k, n, 3), np.nan)
    for _ in range(n + 1):
        new = np.full((k, n, 3), np.nan)
        new[:, 1:] = np.where(ok[:, :-1, None], sol[:, :-1], np.nan)
        moved = np.isnan(new[..., 0]) != np.isnan(seeds[..., 0])
        both = ~np.isnan(new[..., 0]) & ~np.isnan(seeds[..., 0])
        moved |= both & (np.abs(np.nan_to_num(new - seeds)).max(axis=2) > seed_tol)
        if not moved.any():
            break
        seeds[moved] = new[moved]
        s, o = model.inverse_kinematics_batch(Pk.reshape(k, n, 3)[moved], j3k.reshape(k, n)[moved],
                                              seeds=seeds[moved])
        sol[moved], ok[moved] = s, o
    return sol, ok


def _fit_4dof_batch(model, nodes, j3_values, neck, progress) -> Fit4Dof:
    nodes = np.asarray(nodes, dtype=float)
    points = np.array([model.spherical_to_cartesian(*n) for n in nodes]).reshape(-1, 3)
    vis = binocular_of_points(model, points, neck)
    j3_values = np.asarray(list(j3_values), dtype=float)
    valid = ~np.isnan(vis).any(axis=1)
    J, ok = inverse_kinematics_by_continuation(model, points[valid], j3_values)
    Rs, Cs, rms, mx, used = [], [], [], [], []
    for j3, Jk, okk in zip(j3_values, J, ok):
        if okk.sum() < 4:
            raise WorkspaceError(f"only {okk.sum()} nodes reachable at j3 = {np.degrees(j3):.1f} deg")
        fit = least_squares_map(vis[valid][okk], Jk[okk])
        Rs.append(fit.R)
        Cs.append(fit.C)
        rms.append(fit.rms)
        mx.append(fit.max_abs)
        used.append(int(okk.sum()))
        if progress:
            progress(1)
    return Fit4Dof(j3_values, np.array(Rs), np.array(Cs), np.array(rms), np.array(mx),
                   np.array(used), len(points), nodes, vis)


# ---------- R(j3), C(j3) from measured (V, j) pairs: no kinematic model ----------
J3_BIN_TOL = math.radians(0.5)   # [rad] readings of j3 this close to a bin's value belong to it


@dataclasses.dataclass
class SampleFit:
    """One least-squares fit of j = R V + C per j3 bin, over measured pairs."""
    j3: np.ndarray            # (k,) [rad] the bins' j3: the mean reading of each bin
    R: np.ndarray             # (k, 3, 3) [rad/rad]
    C: np.ndarray             # (k, 3) [rad]
    rms: np.ndarray           # (k, 3) [rad] joint residuals of each bin's fit
    max_abs: np.ndarray       # (k, 3) [rad]
    samples_used: np.ndarray  # (k,)
    samples_total: int        # pairs given
    unbinned: int             # pairs whose j3 is in no bin (left out)
    bins_dropped: list        # [(j3 [rad], samples)] bins with fewer than min_samples (left out)


def j3_bins(j3: np.ndarray, tol: float = J3_BIN_TOL) -> np.ndarray:
    """The distinct j3 values [rad] of readings that were held at a few values: sorted readings
    split where consecutive ones differ by more than tol; each group's mean."""
    s = np.sort(np.asarray(j3, float))
    if len(s) == 0:
        return s
    cut = np.nonzero(np.diff(s) > tol)[0] + 1
    return np.array([g.mean() for g in np.split(s, cut)])


def fit_from_samples(V: np.ndarray, J: np.ndarray, j3: np.ndarray, j3_values=None,
                     tol: float = J3_BIN_TOL, min_samples: int = 8) -> SampleFit:
    """Eq. 7-9 from data: V (n, 3) [rad] the measured binocular coordinates of the tip,
    J (n, 3) [rad] the measured j0..j2, j3 (n,) [rad] the measured j3 of the same instants.
    One fit per j3 bin, as fit_4dof fits one per j3 value: the pairs whose j3 is within tol of
    a bin's value (j3_values [rad], default j3_bins of the readings) are fitted together and the
    bin's j3 is their mean reading. Bins with fewer than min_samples pairs (4 are the least a
    fit of 12 coefficients can take; more for a fit worth its name) are left out and listed.
    Raises ValueError when no bin is left."""
    V, J, j3 = (np.asarray(a, float) for a in (V, J, j3))
    if V.ndim != 2 or V.shape[1] != 3 or J.shape != V.shape or j3.shape != (len(V),):
        raise ValueError(f"V (n, 3), J (n, 3), j3 (n,) expected, got {V.shape}, {J.shape}, {j3.shape}")
    ok = np.all(np.isfinite(V), axis=1) & np.all(np.isfinite(J), axis=1) & np.isfinite(j3)
    V, J, j3 = V[ok], J[ok], j3[ok]
    centres = j3_bins(j3, tol) if j3_values is None else np.sort(np.asarray(list(j3_values), float))
    binned = np.zeros(len(j3), bool)
    out = {k: [] for k in ("j3", "R", "C", "rms", "max_abs", "used")}
    dropped = []
    for c in centres:
        member = np.abs(j3 - c) <= tol
        binned |= member
        if member.sum() < max(4, min_samples):
            dropped.append((float(c), int(member.sum())))
            continue
        m = least_squares_map(V[member], J[member])
        for key, value in (("j3", j3[member].mean()), ("R", m.R), ("C", m.C), ("rms", m.rms),
                           ("max_abs", m.max_abs), ("used", int(member.sum()))):
            out[key].append(value)
    if not out["j3"]:
        raise ValueError(f"no j3 bin has {max(4, min_samples)} pairs or more "
                         f"({len(j3)} usable pairs; bins {[(round(math.degrees(c), 2), n) for c, n in dropped]})")
    return SampleFit(np.array(out["j3"]), np.array(out["R"]), np.array(out["C"]), np.array(out["rms"]),
                     np.array(out["max_abs"]), np.array(out["used"]), int(len(ok)),
                     int(len(j3) - binned.sum()) + int((~ok).sum()), dropped)
