"""`lvs fit --from-bag` on a committed bag of the graph (test/data/explore_hoap1_2x30, 60 KB:
`lvs explore --out test/data/explore_hoap1_2x30 --points 30 --j3 0 30 --seed 0`, hoap1 in the
lockstep graph with the URDF right): the table it fits recovers the model-based fit, and the
controller's loader takes it."""
import math

import numpy as np
import pytest

from lvs_ros.cli import fit as fit_cli
from lvs_ros.experiments import fitting
from lvs_ros.core import fit
from lvs_ros.core.kinematics import LegEyeModel
from lvs_ros.core.lvs_table import TableError, load_table
from lvs_ros.core.urdf_model import load_robot

BAG = fit_cli.pathlib.Path(__file__).resolve().parents[1] / "data" / "explore_hoap1_2x30"
# The bag's fit against the model-based fit over the same 61 poses (the exact V of the tip the
# URDF puts at each recorded j, instead of the V binocular_space measured): measured max |dR|
# 0.17, max |dC| 2.6 deg (the tracked V is within 0.2 deg of the exact one).
R_TOLERANCE = 0.5             # [rad/rad]
C_TOLERANCE = math.radians(5.0)


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    out = tmp_path_factory.mktemp("bagfit") / "table.yaml"
    assert fit_cli.main(["--from-bag", str(BAG), "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def model():
    return LegEyeModel(load_robot("hoap1"))


def test_table_has_the_bags_hash_and_loads_as_the_controller_loads_it(fitted, model):
    table = load_table(fitted, urdf_sha256=model.robot.sha256)
    assert table.provenance == "bag" and table.bag_sha256 == fitting.bag_sha256(BAG)
    assert load_table(fitted, bag_sha256=fitting.bag_sha256(BAG)).bag_sha256 == table.bag_sha256
    assert np.allclose(np.degrees(table.j3), [0.0, 30.0], atol=1e-6)
    res = table.meta["residuals"]
    assert [r["samples_used"] for r in res] == [31, 30]    # 30 sampled poses per j3, and the start pose
    assert table.meta["source"]["unmatched_binocular"] == 0 and table.meta["source"]["pairs"] == 61
    with pytest.raises(TableError, match="another recording"):
        load_table(fitted, bag_sha256="0" * 64)


def test_recovers_the_model_based_fit_over_the_same_poses(fitted, model):
    table = load_table(fitted)
    binocular, joints = fitting.read_bag_samples(BAG)
    V, q, _ = fitting.pair_samples(binocular, joints)
    exact = fit.binocular_of_points(model, model.tip_positions(q[:, :3], q[:, 3]))
    assert np.degrees(np.abs(V - exact)).max() < 0.5
    ref = fit.fit_from_samples(exact, q[:, :3], q[:, 3])
    assert np.abs(table.R - ref.R).max() < R_TOLERANCE
    assert np.abs(table.C - ref.C).max() < C_TOLERANCE


def test_lvs_converges_locally_with_the_bag_table(fitted, model):
    """docs/model.md: u = -lambda R (V - V_d) converges where R(j3) dV/dj has eigenvalues with
    positive real parts; dV/dj by central differences of the URDF's V at each recorded pose."""
    table = load_table(fitted)
    binocular, joints = fitting.read_bag_samples(BAG)
    _, q, _ = fitting.pair_samples(binocular, joints)
    h = 1e-5
    worst = math.inf
    for pose in q:
        R, _ = table.interpolate(pose[3])
        cols = []
        for i in range(3):
            d = np.zeros(3)
            d[i] = h
            Vp, Vm = (fit.binocular_of_point(model, model.tip_position(pose[:3] + s * d, pose[3])) for s in (1, -1))
            cols.append((Vp - Vm) / (2 * h))
        worst = min(worst, np.linalg.eigvals(R @ np.column_stack(cols)).real.min())
    assert worst > 0.0
