"""The batched fits (all nodal points at once) against the node-by-node loop, and the
committed R(j3) tables reproduced by the batched path."""
import math

import numpy as np
import pytest

from lvs_ros.core import fit
from lvs_ros.core.kinematics import LegEyeModel
from lvs_ros.core.lvs_table import load_table
from lvs_ros.core.urdf_model import load_robot, share_dir

SAME = 1e-9  # [rad] and [rad/rad]: "the same tables"


@pytest.fixture(scope="module")
def hoap1():
    return LegEyeModel(load_robot("hoap1"))


def test_batched_4dof_fit_is_the_node_by_node_fit(hoap1):
    """A small grid of Table 2's region, three j3 values (60 deg leaves nodes out of reach):
    the same nodes used, the same V of every node, R, C and residuals to 1e-9."""
    nodes = fit.spherical_nodes((0.12, 0.2), np.radians((80, 120)), np.radians((45, 85)), 0.04,
                                math.radians(20))
    j3 = np.radians([0.0, 30.0, 60.0])
    loop = fit.fit_4dof(hoap1, nodes, j3, batch=False)
    batch = fit.fit_4dof(hoap1, nodes, j3)
    assert batch.nodes_used.tolist() == loop.nodes_used.tolist()
    assert loop.nodes_used.min() < len(nodes)   # the grid does exercise unreachable nodes
    assert np.array_equal(np.isnan(batch.binocular), np.isnan(loop.binocular))
    assert np.nanmax(np.abs(batch.binocular - loop.binocular)) < SAME
    for name in ("R", "C", "rms", "max_abs"):
        assert np.abs(getattr(batch, name) - getattr(loop, name)).max() < SAME, name


def test_batched_3dof_fit_is_the_point_by_point_fit():
    model = LegEyeModel(load_robot("paper"))
    loop = fit.fit_3dof(model, step_deg=20.0, batch=False)
    batch = fit.fit_3dof(model, step_deg=20.0)
    assert len(batch.joints) == len(loop.joints) == 27
    for a, b in ((batch.cartesian, loop.cartesian), (batch.binocular, loop.binocular),
                 (batch.visual.R, loop.visual.R), (batch.visual.C, loop.visual.C),
                 (batch.cartesian_map.R, loop.cartesian_map.R)):
        assert np.abs(a - b).max() < SAME


def test_continuation_seeds_each_node_from_the_last_solution(hoap1):
    """inverse_kinematics_by_continuation gives what inverse_kinematics gives when walked
    node by node, each seeded from the previous node's solution."""
    region = fit.PAPER_SPHERICAL_REGION
    nodes = fit.spherical_nodes(region["r"], np.radians(region["phi_deg"]), np.radians(region["psi_deg"]),
                                0.02, math.radians(20))
    P = np.array([hoap1.spherical_to_cartesian(*n) for n in nodes])
    j3 = math.radians(60.0)
    J, ok = fit.inverse_kinematics_by_continuation(hoap1, P, np.array([j3]))
    seed, fails = None, 0
    for p, j, good in zip(P, J[0], ok[0]):
        try:
            seed = hoap1.inverse_kinematics(p, j3, seed=seed)
        except fit.WorkspaceError:
            seed = None
            fails += 1
            assert not good
            continue
        assert good and np.abs(seed - j).max() < SAME
    assert fails > 0


@pytest.mark.parametrize("preset", ["hoap1", "paper"])
def test_committed_table_is_reproduced_by_the_batched_fit(preset):
    """config/<preset>_lvs_table.yaml, refitted on the region and j3 grid its meta records:
    R, C, nodes used and residuals to 1e-9."""
    model = LegEyeModel(load_robot(preset))
    table = load_table(share_dir() / "config" / f"{preset}_lvs_table.yaml", model.robot.sha256)
    reg = table.meta["region"]
    nodes = fit.spherical_nodes(reg["r"], reg["phi"], reg["psi"], reg["r_step"], reg["angle_step"])
    assert len(nodes) == reg["nodes"]
    result = fit.fit_4dof(model, nodes, table.j3, neck=table.meta["neck"])
    assert np.abs(result.R - table.R).max() < SAME
    assert np.abs(result.C - table.C).max() < SAME
    res = table.meta["residuals"]
    assert result.nodes_used.tolist() == [r["nodes_used"] for r in res]
    assert np.abs(result.rms - np.array([r["rms"] for r in res])).max() < SAME
    assert np.abs(result.max_abs - np.array([r["max_abs"] for r in res])).max() < SAME
