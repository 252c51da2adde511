"""The in-process model (core.simulate) must stay a model of the graph: 10 fixed start/target
pairs run both ways, through the real nodes in lockstep and in-process, with the same outcome
per pair and close times and final errors."""
import math

import numpy as np
import pytest

from lvs_ros.core import baselines, fit, simulate
from lvs_ros.core.kinematics import LegEyeModel
from lvs_ros.core.lvs_table import load_table
from lvs_ros.core.urdf_model import load_robot, share_dir
from lvs_ros.experiments.graph_session import GraphSession
from lvs_ros.experiments.scenarios import RunSpec

TIME_LIMIT = 3.0        # [s] simulated, as the graph sweep (docs/sweep.md)
# [s]: the graph's criterion is on the tracked image points, the model's on exact projections,
# and the last approach to 0.5 px is slow (time constant up to 1 / (lambda mu_min) = 0.8 s):
# a bias of 0.1-0.2 px there moves the crossing by 0.2-0.3 s; measured up to 0.43 s (docs/control.md)
TTC_TOLERANCE = 0.5
MM_TOLERANCE = 2.0      # [mm]: the tracked tip and ring centre against the exact projection


def pairs(model):
    out = []
    for j3_deg, seed in ((30.0, 1), (45.0, 2)):
        ps, _ = simulate.sample_pairs(model, math.radians(j3_deg), 5, np.random.default_rng(seed),
                                      fit.PAPER_SPHERICAL_REGION)
        out += [(math.radians(j3_deg), p) for p in ps]
    return out


def test_graph_and_model_agree_on_ten_pairs(tmp_path):
    model = LegEyeModel(load_robot("hoap1"))
    table = load_table(share_dir() / "config" / "hoap1_lvs_table.yaml", model.robot.sha256)
    law = baselines.controller("lvs", model, table)
    config = simulate.SimConfig(time_limit=TIME_LIMIT)
    rows = []
    with GraphSession(tmp_path / "logs") as session:
        for j3, p in pairs(model):
            m = simulate.simulate(model, law, p.start_joints, j3, p.target_xyz, config=config)
            spec = RunSpec(j3, tuple(p.start_joints), tuple(p.target_xyz))
            g = session.run(spec, model, seconds=TIME_LIMIT)
            rows.append((m, g))
    report = "\n".join(f"model {m.converged} {m.time_to_converge_s} {m.final_error_mm:.2f} mm | graph "
                       f"{g.converged} {g.time_to_converge_s} {g.final_error_mm:.2f} mm {g.halts}"
                       for m, g in rows)
    assert all(m.converged == g.converged for m, g in rows), report
    for m, g in rows:
        if m.converged:
            assert g.time_to_converge_s == pytest.approx(m.time_to_converge_s, abs=TTC_TOLERANCE), report
            assert abs(g.final_error_mm - m.final_error_mm) <= MM_TOLERANCE, report
