"""Runs: a start pose, a target, j3 and calibration errors, built once for every consumer
(lvs demo, lvs sweep --graph, the graph tests, the in-process model). No ROS import."""
from __future__ import annotations

import dataclasses
import math
import pathlib

import numpy as np

from ..core.kinematics import LegEyeModel

# The paper's Figs. 12-14 (j3 = 0, 30, 60 deg): start and target as spherical coordinates
# (r [m], phi [deg], psi [deg]) of Table 2's region about the hip centre, inside the region,
# reachable at that j3, and with targets where the leg hides little of the tip marker from the
# head cameras (at j3 = 0 the shank points away from the cameras over much of the region).
DEFAULT_RUNS = (
    {"j3_deg": 0.0, "start": (0.15, 80.0, 65.0), "target": (0.19, 100.0, 85.0)},
    {"j3_deg": 30.0, "start": (0.15, 80.0, 70.0), "target": (0.19, 110.0, 50.0)},
    {"j3_deg": 60.0, "start": (0.19, 80.0, 75.0), "target": (0.17, 110.0, 60.0)},
)


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One servo run. Angles in rad, positions in base_link [m]."""
    j3: float
    start: tuple                            # true j0, j1, j2
    target_xyz: tuple
    label: str = ""
    camera_bias: tuple = (0.0, 0.0, 0.0)    # added to the measured (alpha_L, alpha_R, alpha_D)
    joint_offsets: tuple = (0.0, 0.0, 0.0, 0.0)  # added to the reported j0..j3
    fixate_xyz: tuple | None = None         # where the cameras look at the start; None: the midpoint

    def start_tip(self, model: LegEyeModel) -> np.ndarray:
        return model.tip_position(np.asarray(self.start), self.j3)

    def fixation_point(self, model: LegEyeModel) -> np.ndarray:
        """Where the cameras look at the start (and, without active gaze, during the run):
        fixate_xyz, by default midway between the start tip and the target (as the in-process
        model core.simulate does)."""
        if self.fixate_xyz is not None:
            return np.asarray(self.fixate_xyz, dtype=float)
        return 0.5 * (self.start_tip(model) + np.asarray(self.target_xyz))


def spherical_point(model: LegEyeModel, r: float, phi_deg: float, psi_deg: float) -> np.ndarray:
    return model.spherical_to_cartesian(r, math.radians(phi_deg), math.radians(psi_deg))


def default_runs(model: LegEyeModel) -> list[RunSpec]:
    """The three runs of the paper's Figs. 12-14."""
    runs = []
    for d in DEFAULT_RUNS:
        j3 = math.radians(d["j3_deg"])
        start = model.inverse_kinematics(spherical_point(model, *d["start"]), j3)
        runs.append(RunSpec(j3, tuple(map(float, start)),
                            tuple(map(float, spherical_point(model, *d["target"]))),
                            f"j3={d['j3_deg']:g}deg"))
    return runs


def custom_run(model: LegEyeModel, j3_deg: float | None = None, start_deg=None, target_deg=None,
               target_xyz=None) -> RunSpec:
    """One run from what a user gives; what is missing comes from the first default run.
    start_deg: j0..j2 [deg]; target_deg: where the tip would be at those joints [deg];
    target_xyz: the target itself [m]."""
    j3 = math.radians(j3_deg or 0.0)
    d = DEFAULT_RUNS[0]
    start = np.radians(start_deg) if start_deg is not None else \
        model.inverse_kinematics(spherical_point(model, *d["start"]), j3)
    if target_xyz is not None:
        target = np.asarray(target_xyz, float)
    elif target_deg is not None:
        target = model.tip_position(np.radians(target_deg), j3)
    else:
        target = spherical_point(model, *d["target"])
    return RunSpec(j3, tuple(map(float, start)), tuple(map(float, target)), f"j3={math.degrees(j3):g}deg")


def with_errors(spec: RunSpec, camera_bias=(0.0, 0.0, 0.0), joint_offsets=(0.0, 0.0, 0.0, 0.0)) -> RunSpec:
    return dataclasses.replace(spec, camera_bias=tuple(map(float, camera_bias)),
                               joint_offsets=tuple(map(float, joint_offsets)))


def j3_outside_table(j3_deg: float | None, table, robot: str, model: LegEyeModel) -> str:
    """Why `lvs demo --j3` cannot be servoed: outside the R(j3) table's j3 range by more than the
    controller's j3_margin (where lvs_controller halts, HALTED_LIMIT), with the range and what
    to do; "" when it can (or no --j3)."""
    if j3_deg is None:
        return ""
    from ..core.control import ServoParams
    from ..core.lvs_table import TableError, load_table
    from ..core.urdf_model import share_dir
    path = pathlib.Path(table) if table else share_dir() / "config" / f"{robot}_lvs_table.yaml"
    try:
        lo, hi = load_table(path, model.robot.sha256).j3_range
    except (OSError, TableError, ValueError) as exc:
        return f"the R(j3) table: {exc}"
    margin = ServoParams().j3_margin
    if lo - margin <= math.radians(j3_deg) <= hi + margin:
        return ""
    return (f"--j3 {j3_deg:g} deg is outside the R(j3) table's range, {math.degrees(lo):g} to "
            f"{math.degrees(hi):g} deg ({path}; the controller uses the table's end up to "
            f"{math.degrees(margin):.1f} deg beyond it): choose --j3 in that range, or fit a table that covers it "
            "(lvs fit --j3-min-deg MIN --j3-max-deg MAX --out TABLE, then --table TABLE)")
