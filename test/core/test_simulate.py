"""The in-process closed loop (core.simulate)."""
import math

import numpy as np
import pytest

from lvs_ros.core import baselines, fit, simulate
from lvs_ros.core.baselines import TriangulationError


def sph(model, r, phi_deg, psi_deg):
    return model.spherical_to_cartesian(r, math.radians(phi_deg), math.radians(psi_deg))


@pytest.fixture(scope="module")
def nominal(model):
    """lvs demo's first run: j3 = 0, start (0.18 m, 85, 70 deg), target (0.14 m, 115, 55 deg)."""
    j3 = 0.0
    return model.inverse_kinematics(sph(model, 0.18, 85, 70), j3), j3, sph(model, 0.14, 115, 55)


@pytest.mark.parametrize("method", baselines.METHODS)
def test_every_method_converges_without_errors(model, table, nominal, method):
    start, j3, target = nominal
    r = simulate.simulate(model, baselines.controller(method, model, table), start, j3, target, record=True)
    assert r.converged and r.reason == "converged", r.detail
    assert r.final_error_px < 0.5
    assert r.final_error_mm < 1.0
    assert r.initial_error_mm > 50
    assert 0 < r.time_to_converge_s < 5.0
    assert r.duration_s == pytest.approx(r.time_to_converge_s + 0.3, abs=1e-6)
    tr = r.trajectory
    assert len(tr["t"]) == r.frames + 1 and tr["tip"].shape == (r.frames + 1, 3)
    assert np.all(tr["joints"] >= model.leg_limits[:, 0]) and np.all(tr["joints"] <= model.leg_limits[:, 1])


def test_a_target_outside_the_view_is_a_failure_with_a_reason(model, table, nominal):
    start, j3, _ = nominal
    tip = model.tip_position(start, j3)
    angles = model.fixation_angles(tip)
    far = tip + np.array([0.0, -0.5, 0.0])   # half a metre to the side
    r = simulate.simulate(model, baselines.controller("lvs", model, table), start, j3, far,
                          camera_angles=angles)
    assert not r.converged and r.reason == "not_visible"
    assert "target" in r.detail


def test_a_tip_that_leaves_the_image_is_a_failure(model, nominal):
    start, j3, target = nominal
    r = simulate.simulate(model, lambda obs: np.array([0.0, 1.0, 0.0]), start, j3, target)
    assert not r.converged and r.reason == "left_image" and "image" in r.detail


def test_no_motion_times_out(model, nominal):
    start, j3, target = nominal
    cfg = simulate.SimConfig(time_limit=1.0)
    r = simulate.simulate(model, lambda obs: np.zeros(3), start, j3, target, config=cfg)
    assert not r.converged and r.reason == "timeout" and r.frames == 30
    assert r.final_error_mm == pytest.approx(r.initial_error_mm)


def test_a_command_that_fails_is_reported(model, nominal):
    start, j3, target = nominal

    def broken(obs):
        raise TriangulationError("rays parallel")

    r = simulate.simulate(model, broken, start, j3, target)
    assert r.reason == "command_error" and "rays parallel" in r.detail
    r = simulate.simulate(model, lambda obs: np.array([np.nan, 0, 0]), start, j3, target)
    assert r.reason == "command_error"


def test_the_command_acts_one_frame_late(model, nominal):
    start, j3, target = nominal
    u = np.array([0.0, 0.05, -0.05])
    cfg = simulate.SimConfig(time_limit=0.2)
    r = simulate.simulate(model, lambda obs: u, start, j3, target, config=cfg, record=True)
    J = r.trajectory["joints"]
    assert np.allclose(J[1], start)                       # u from frame 0 has not acted yet
    assert np.allclose(J[2], start + cfg.frame_period * u)
    assert np.allclose(J[3], start + 2 * cfg.frame_period * u)


def test_measurements_carry_the_errors(model, nominal):
    start, j3, target = nominal
    seen = []
    errors = simulate.Errors(camera_bias=(0.01, -0.02, 0.03), joint_offsets=(0.1, 0.2, 0.3, 0.4))
    tip = model.tip_position(start, j3)
    true_angles = model.fixation_angles(0.5 * (tip + target))
    simulate.simulate(model, lambda obs: seen.append(obs) or np.zeros(3), start, j3, target, errors=errors,
                      config=simulate.SimConfig(time_limit=0.1))
    obs = seen[0]
    assert np.allclose(obs.camera_angles, true_angles + [0.01, -0.02, 0.03])
    assert np.allclose(obs.joints, start + [0.1, 0.2, 0.3]) and obs.j3 == pytest.approx(j3 + 0.4)
    # the images are the truth's, from the true camera angles
    from lvs_ros.core.camera import project
    q = model.camera_angles(*true_angles)
    K = obs.intrinsics
    (uL, vL, _), (uR, vR, _) = (project(model.camera_pose(s, q), K, tip) for s in ("left", "right"))
    assert np.allclose(obs.I_tip, [uL - K.cx, uR - K.cx, vL - K.cy, vR - K.cy])


def test_lvs_is_blind_to_a_camera_bias_in_closed_loop(model, table, nominal):
    start, j3, target = nominal
    c = baselines.controller("lvs", model, table)
    a = simulate.simulate(model, c, start, j3, target, record=True)
    b = simulate.simulate(model, c, start, j3, target, record=True,
                          errors=simulate.Errors(camera_bias=np.radians([5, -5, 5])))
    assert a.converged and b.converged
    assert np.allclose(a.trajectory["joints"], b.trajectory["joints"], atol=1e-12)


def test_pixel_noise_is_seeded(model, table, nominal):
    start, j3, target = nominal
    c = baselines.controller("ibvs", model, table)
    err = simulate.Errors(pixel_noise=0.1, round_pixels=False)
    a, b = (simulate.simulate(model, c, start, j3, target, errors=err, seed=3, record=True) for _ in range(2))
    other = simulate.simulate(model, c, start, j3, target, errors=err, seed=4, record=True)
    assert np.array_equal(a.trajectory["joints"], b.trajectory["joints"])
    assert not np.array_equal(a.trajectory["joints"], other.trajectory["joints"])
    assert a.converged


def test_pairs_satisfy_the_sampling_constraints(model):
    rng = np.random.default_rng(1)
    j3 = math.radians(45)
    pairs, rejected = simulate.sample_pairs(model, j3, 8, rng, fit.PAPER_SPHERICAL_REGION, 0.02)
    assert len(pairs) == 8 and rejected >= 0
    reg = fit.PAPER_SPHERICAL_REGION
    for p in pairs:
        assert np.linalg.norm(p.start_xyz - p.target_xyz) >= 0.02
        assert np.allclose(model.tip_position(p.start_joints, j3), p.start_xyz, atol=1e-6)
        assert np.allclose(model.tip_position(p.target_joints, j3), p.target_xyz, atol=1e-6)
        for r, phi, psi in (p.start_rpp, p.target_rpp):
            assert reg["r"][0] <= r <= reg["r"][1]
            assert reg["phi_deg"][0] <= math.degrees(phi) <= reg["phi_deg"][1]
            assert reg["psi_deg"][0] <= math.degrees(psi) <= reg["psi_deg"][1]


def test_joint_limits_hold_and_are_named_on_timeout(model, nominal):
    start, j3, target = nominal
    r = simulate.simulate(model, lambda obs: np.array([0.0, 0.0, 1.0]), start, j3, target, record=True)
    assert r.reason == "timeout" and "j2 at a joint limit" in r.detail
    # short of the limit by hoap1_bridge's joint_limit_margin, as the graph's leg stops
    margin = simulate.SimConfig().joint_limit_margin
    assert margin > 0
    assert np.max(r.trajectory["joints"][:, 2]) <= model.leg_limits[2, 1] - margin + 1e-9
    assert np.max(r.trajectory["joints"][:, 2]) >= model.leg_limits[2, 1] - margin - 1e-3


def test_with_active_gaze_a_start_outside_the_images_converges_and_the_eyes_stay_in_limits(model, table, nominal):
    """Active gaze in the model: the cameras start looking away, the target outside
    both images; without gaze the run cannot start, with it the eyes find the target, the servo
    halts until both points are in both images and then converges. Cameras within their URDF
    limits throughout."""
    from lvs_ros.core.gaze import GazeParams
    from lvs_ros.experiments.gaze import out_of_view_fixation
    start, j3, target = nominal
    found = out_of_view_fixation(model, simulate.default_intrinsics(), model.tip_position(start, j3), target,
                                 np.random.default_rng(0), tries=1000)
    assert found is not None
    angles = model.fixation_angles(found[0])
    law = baselines.controller("lvs", model, table)
    still = simulate.simulate(model, law, start, j3, target, camera_angles=angles)
    assert still.reason == "not_visible"
    commands = []

    def recording_law(obs):
        commands.append(obs.camera_angles.copy())
        return law(obs)
    r = simulate.simulate(model, recording_law, start, j3, target, camera_angles=angles, gaze=GazeParams(),
                          record=True)
    assert r.converged, r.detail
    assert r.final_error_px < 0.5 and r.final_error_mm < 1.0
    assert len(commands) < r.frames              # frames without both points: no servo step
    lower, upper = model.camera_angle_limits()
    seen = np.array(commands)
    assert np.all(seen >= lower - 1e-9) and np.all(seen <= upper + 1e-9)
    assert np.abs(seen[-1] - angles).max() > 0.05  # the eyes did turn
