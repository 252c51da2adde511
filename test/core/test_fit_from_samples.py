"""core.fit.fit_from_samples: R(j3), C(j3) from measured (V, j) pairs, one fit per j3 bin."""
import math

import numpy as np
import pytest

from lvs_ros.core import fit
from lvs_ros.core.kinematics import LegEyeModel
from lvs_ros.core.urdf_model import load_robot


@pytest.fixture(scope="module")
def model():
    return LegEyeModel(load_robot("hoap1"))


def nodes(model):
    region = fit.spherical_region(model)
    return fit.spherical_nodes(region["r"], np.radians(region["phi_deg"]), np.radians(region["psi_deg"]),
                               0.02, math.radians(20.0))


def test_exact_pairs_of_the_nodes_give_fit_4dofs_table(model):
    """The same pairs as fit_4dof's (V of the nodes, j by inverse kinematics) shuffled together
    over two j3 values: the same R, C to rounding."""
    n = nodes(model)
    j3_values = np.radians([0.0, 30.0])
    ref = fit.fit_4dof(model, n, j3_values)
    P = np.array([model.spherical_to_cartesian(*x) for x in n])
    valid = ~np.isnan(ref.binocular).any(axis=1)
    J, ok = fit.inverse_kinematics_by_continuation(model, P[valid], j3_values)
    V = np.concatenate([ref.binocular[valid][ok[k]] for k in range(2)])
    Jall = np.concatenate([J[k][ok[k]] for k in range(2)])
    j3 = np.concatenate([np.full(ok[k].sum(), j3_values[k]) for k in range(2)])
    order = np.random.default_rng(0).permutation(len(V))
    got = fit.fit_from_samples(V[order], Jall[order], j3[order])
    assert np.allclose(got.j3, j3_values, atol=1e-12)
    assert np.abs(got.R - ref.R).max() < 1e-9 and np.abs(got.C - ref.C).max() < 1e-9
    assert np.allclose(got.rms, ref.rms, atol=1e-9) and np.allclose(got.max_abs, ref.max_abs, atol=1e-9)
    assert got.samples_used.tolist() == ref.nodes_used.tolist() and got.unbinned == 0


def test_bins_follow_the_readings_and_small_bins_are_left_out():
    rng = np.random.default_rng(1)
    R = np.array([[1.0, 2.0, 0.5], [0.0, -1.0, 3.0], [2.0, 0.0, 1.0]])
    C = np.array([0.1, 0.2, -0.3])
    V = rng.uniform(-0.5, 0.5, (60, 3))
    J = V @ R.T + C
    # 50 readings near 0.2 rad (within 0.1 deg), 6 near 0.5 rad, 4 non-finite or far away
    j3 = np.concatenate([0.2 + rng.uniform(-1.7e-3, 1.7e-3, 50), np.full(6, 0.5), [np.nan, 0.2, 0.2, 0.2]])
    V[57] = np.nan
    got = fit.fit_from_samples(V, J, j3, min_samples=8)
    assert len(got.j3) == 1 and abs(got.j3[0] - 0.2) < 2e-3
    assert np.allclose(got.R[0], R) and np.allclose(got.C[0], C)
    assert got.bins_dropped == [(0.5, 6)]
    assert got.samples_used[0] == 52 and got.unbinned == 2    # the NaN reading and the NaN V
    assert np.allclose(fit.j3_bins([0.0, 0.001, 0.5, 0.501, 0.502]), [0.0005, 0.501])


def test_given_bins_and_errors():
    V = np.random.default_rng(2).uniform(-1, 1, (20, 3))
    J = V * 2.0
    got = fit.fit_from_samples(V, J, np.zeros(20), j3_values=[0.0, 1.0], min_samples=8)
    assert got.j3.tolist() == [0.0] and got.bins_dropped == [(1.0, 0)]
    with pytest.raises(ValueError, match="no j3 bin has 8 pairs"):
        fit.fit_from_samples(V[:5], J[:5], np.zeros(5))
    with pytest.raises(ValueError, match=r"V \(n, 3\)"):
        fit.fit_from_samples(V[:, :2], J, np.zeros(20))
