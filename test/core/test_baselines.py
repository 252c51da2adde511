"""The classical servos (PBVS, IBVS) and LVS through the common Observation interface."""
import math

import numpy as np
import pytest

from lvs_ros.core import baselines
from lvs_ros.core.baselines import Observation
from lvs_ros.core.camera import project
from lvs_ros.core.simulate import default_intrinsics


def sph(model, r, phi_deg, psi_deg):
    return model.spherical_to_cartesian(r, math.radians(phi_deg), math.radians(psi_deg))


def image(model, angles, K, p):
    """I = (X^L, X^R, Y^L, Y^R) [px] of p, cameras at angles, from core.camera.project."""
    q = model.camera_angles(*angles)
    (uL, vL, okL), (uR, vR, okR) = (project(model.camera_pose(s, q), K, p) for s in ("left", "right"))
    assert okL and okR
    return np.array([uL - K.cx, uR - K.cx, vL - K.cy, vR - K.cy])


@pytest.fixture(scope="module")
def scene(model):
    """A start configuration, a target 3-D point, the cameras fixating their midpoint."""
    K = default_intrinsics()
    j3 = math.radians(30)
    j = model.inverse_kinematics(sph(model, 0.17, 90, 65), j3)
    tip = model.tip_position(j, j3)
    target = sph(model, 0.15, 110, 55)
    angles = model.fixation_angles(0.5 * (tip + target))
    return K, j, j3, tip, target, angles


def observe(model, scene, j=None, bias=(0.0, 0.0, 0.0), offsets=(0.0, 0.0, 0.0, 0.0)):
    K, j0, j3, _, target, angles = scene
    j = j0 if j is None else j
    tip = model.tip_position(j, j3)
    return Observation(I_tip=image(model, angles, K, tip), I_target=image(model, angles, K, target),
                       camera_angles=np.asarray(angles) + bias, joints=np.asarray(j) + offsets[:3],
                       j3=j3 + offsets[3], intrinsics=K)


def test_triangulation_recovers_a_known_point(model, scene):
    K, _, _, tip, target, angles = scene
    for p in (tip, target, 0.5 * (tip + target) + [0.01, -0.02, 0.015]):
        est = baselines.triangulate(model, angles, image(model, angles, K, p), K)
        assert np.linalg.norm(est - p) < 1e-6


def test_triangulation_rejects_parallel_rays(model):
    K = default_intrinsics()
    # both cameras straight ahead, the same pixel: parallel rays
    with pytest.raises(baselines.TriangulationError):
        baselines.triangulate(model, (0.0, 0.0, 0.3), (0.0, 0.0, 0.0, 0.0), K)


def test_image_jacobian_matches_finite_differences(model, scene):
    K, j, j3, _, _, angles = scene
    I0, J = baselines.model_image_and_jacobian(model, angles, j, j3, K)
    assert np.allclose(I0, image(model, angles, K, model.tip_position(j, j3)), atol=1e-9)
    h = 1e-6
    J_fd = np.column_stack([
        (image(model, angles, K, model.tip_position(j + h * e, j3))
         - image(model, angles, K, model.tip_position(j - h * e, j3))) / (2 * h) for e in np.eye(3)])
    assert np.allclose(J, J_fd, rtol=1e-6, atol=1e-4)
    obs = observe(model, scene)
    assert np.allclose(baselines.image_jacobian(model, obs), J)


@pytest.mark.parametrize("method", ["ibvs", "pbvs"])
def test_one_small_step_reduces_the_error(model, table, scene, method):
    """Exact model, no errors: the command points toward the target."""
    K, j, j3, tip, target, angles = scene
    obs = observe(model, scene)
    u = baselines.controller(method, model, table)(obs)
    assert np.linalg.norm(u) > 0
    j_next = j + 0.01 * u
    tip_next = model.tip_position(j_next, j3)
    assert np.linalg.norm(tip_next - target) < np.linalg.norm(tip - target)
    e_img = np.linalg.norm(obs.I_tip - obs.I_target)
    assert np.linalg.norm(image(model, angles, K, tip_next) - obs.I_target) < e_img


def test_pbvs_is_the_cartesian_law_with_the_exact_model(model, scene):
    """Unsaturated, J u = -gain (p_tip - p_target): the Cartesian velocity is along the error."""
    K, j, j3, tip, target, _ = scene
    obs = observe(model, scene)
    u = baselines.pbvs_command(model, obs, gain=1.0, max_velocity=(100, 100, 100))
    assert np.allclose(model.tip_jacobian(j, j3) @ u, -(tip - target), atol=1e-9)


def test_ibvs_is_the_image_law_with_the_exact_model(model, scene):
    obs = observe(model, scene)
    u = baselines.ibvs_command(model, obs, gain=1.0, max_velocity=(100, 100, 100))
    J = baselines.image_jacobian(model, obs)
    e = obs.I_tip - obs.I_target
    # J u is the projection of -e onto J's range, which holds most of e (consistent stereo pair)
    proj = J @ np.linalg.pinv(J) @ e
    assert np.allclose(J @ u, -proj, atol=1e-9)
    assert np.linalg.norm(proj) > 0.95 * np.linalg.norm(e)


def test_commands_are_saturated(model, table, scene):
    obs = observe(model, scene)
    for method in baselines.METHODS:
        u = baselines.controller(method, model, table, gain=1000.0, max_velocity=(0.5, 0.5, 0.5))(obs)
        assert np.max(np.abs(u)) == pytest.approx(0.5)


def test_lvs_command_cancels_a_camera_bias_and_pbvs_does_not(model, table, scene):
    base = observe(model, scene)
    biased = observe(model, scene, bias=np.radians([0.5, -0.5, 0.5]))
    lvs0, lvs1 = (baselines.lvs_command(table, o) for o in (base, biased))
    assert np.allclose(lvs0, lvs1, rtol=0, atol=1e-12)
    pbvs0, pbvs1 = (baselines.pbvs_command(model, o, gain=1.0, max_velocity=(100, 100, 100))
                    for o in (base, biased))
    assert np.linalg.norm(pbvs1 - pbvs0) > 0.01 * np.linalg.norm(pbvs0)
    ibvs0, ibvs1 = (baselines.ibvs_command(model, o, gain=1.0, max_velocity=(100, 100, 100))
                    for o in (base, biased))
    assert not np.allclose(ibvs0, ibvs1, rtol=1e-6, atol=0)


def test_lvs_command_is_eq_10(model, table, scene):
    from lvs_ros.core.binocular import image_to_binocular_matrix
    from lvs_ros.core.control import lvs_control_law_image
    obs = observe(model, scene)
    R, _ = table.interpolate(obs.j3)
    K = obs.intrinsics
    u = baselines.lvs_command(table, obs, gain=2.0, max_velocity=(100, 100, 100))
    assert np.allclose(u, lvs_control_law_image(R, image_to_binocular_matrix(K.fx), obs.I_tip, obs.I_target, 2.0))


def test_lvs_takes_the_controllers_j3_margin_outside_the_table(model, table, scene):
    """The controller's rule (ServoParams.j3_margin): the table's end value within the margin,
    a TableError beyond it (lvs_controller halts there)."""
    obs = observe(model, scene)
    low = Observation(obs.I_tip, obs.I_target, obs.camera_angles, obs.joints,
                      table.j3_range[0] - 0.9 * baselines.J3_MARGIN, obs.intrinsics)
    too_low = Observation(obs.I_tip, obs.I_target, obs.camera_angles, obs.joints,
                          table.j3_range[0] - 1.1 * baselines.J3_MARGIN, obs.intrinsics)
    at_edge = Observation(obs.I_tip, obs.I_target, obs.camera_angles, obs.joints, table.j3_range[0],
                          obs.intrinsics)
    assert np.allclose(baselines.lvs_command(table, low), baselines.lvs_command(table, at_edge))
    from lvs_ros.core.lvs_table import TableError
    with pytest.raises(TableError):
        baselines.lvs_command(table, too_low)


def test_unknown_method_is_refused(model):
    with pytest.raises(ValueError):
        baselines.controller("dvs", model)
    with pytest.raises(ValueError):
        baselines.controller("lvs", model, None)
