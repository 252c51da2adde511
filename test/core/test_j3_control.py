"""j3 under control: the table's derivative and the in-process model's j3 motion."""
import math

import numpy as np
import pytest

from lvs_ros.core.control import ServoParams
from lvs_ros.core.kinematics import LegEyeModel
from lvs_ros.core.lvs_table import load_table, TableError
from lvs_ros.core.simulate import J3Servo, SimConfig, simulate
from lvs_ros.core.urdf_model import load_robot, share_dir
from lvs_ros.experiments import scenarios


@pytest.fixture(scope="module")
def model():
    return LegEyeModel(load_robot("hoap1"))


@pytest.fixture(scope="module")
def table():
    return load_table(share_dir() / "config" / "hoap1_lvs_table.yaml")


@pytest.mark.parametrize("j3", [0.05, 0.3, 0.61, 1.0, 1.2])
def test_derivative_matches_finite_differences_of_the_interpolation(table, j3):
    dR, dC = table.derivative(j3)
    h = 1e-6
    (Rp, Cp), (Rm, Cm) = table.interpolate(j3 + h), table.interpolate(j3 - h)
    assert np.allclose(dR, (Rp - Rm) / (2 * h), atol=1e-6)
    assert np.allclose(dC, (Cp - Cm) / (2 * h), atol=1e-6)
    assert np.any(dR != 0)


def test_derivative_at_a_grid_point_looks_where_j3_goes_and_is_zero_outside(table):
    g = float(table.j3[2])
    h = 1e-6
    up = (table.interpolate(g + h)[0] - table.interpolate(g)[0]) / h
    down = (table.interpolate(g)[0] - table.interpolate(g - h)[0]) / h
    assert np.allclose(table.derivative(g, direction=1.0)[0], up, atol=1e-6)
    assert np.allclose(table.derivative(g, direction=-1.0)[0], down, atol=1e-6)
    assert not np.allclose(up, down)
    lo, hi = table.j3_range
    assert np.all(table.derivative(lo - 0.1, margin=0.2)[0] == 0)
    assert np.all(table.derivative(hi, direction=1.0)[1] == 0)
    with pytest.raises(TableError):
        table.derivative(hi + 0.5, margin=0.2)


def j3_excursion(model, table, spec, feed_forward, goal_deg=60.0):
    """Converge at the spec's j3, then move j3 to goal_deg: the largest true image [px] and 3-D
    [mm] error from the goal change on, the final j3 [rad] and the result."""
    servo = J3Servo(table, ServoParams(j3_control=True, feed_forward=feed_forward), goal=spec.j3)
    changed = {}

    def converged(t):
        servo.goal = math.radians(goal_deg)
        changed["t"] = t

    r = simulate(model, servo, spec.start, spec.j3, spec.target_xyz, config=SimConfig(time_limit=12.0),
                 record=True, continue_after=5.0, on_converged=converged)
    tr = r.trajectory
    after = tr["t"] >= changed["t"]
    return tr["error_px"][after].max(), tr["error_mm"][after].max(), tr["j3"][-1], r


def test_feed_forward_makes_the_tip_excursion_smaller_while_j3_moves_0_to_60(model, table):
    spec = scenarios.default_runs(model)[0]      # Fig. 12, j3 = 0
    assert spec.j3 == 0.0
    px_ff, mm_ff, j3_ff, r_ff = j3_excursion(model, table, spec, True)
    px, mm, j3_end, r = j3_excursion(model, table, spec, False)
    for res, j3 in ((r_ff, j3_ff), (r, j3_end)):
        assert res.converged and abs(j3 - math.radians(60)) < 1e-3
        assert res.final_error_px < 0.5      # the tip is back on the target at the end
    assert px_ff < 0.5 * px and mm_ff < 0.5 * mm


def test_j3_control_off_leaves_the_model_unchanged(model, table):
    spec = scenarios.default_runs(model)[1]
    from lvs_ros.core.baselines import controller
    plain = simulate(model, controller("lvs", model, table), spec.start, spec.j3, spec.target_xyz)
    held = simulate(model, J3Servo(table, ServoParams(j3_control=True), goal=spec.j3), spec.start,
                    spec.j3, spec.target_xyz)
    assert plain.converged and held.converged
    assert plain.time_to_converge_s == held.time_to_converge_s
    assert abs(plain.final_error_mm - held.final_error_mm) < 1e-6
