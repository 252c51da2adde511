import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from lvs_ros.core.camera import Intrinsics, project
from lvs_ros.core.kinematics import LEG_JOINTS, LegEyeModel, WorkspaceError
from lvs_ros.core.urdf_model import UrdfError, load_robot, urdf_path


@pytest.fixture(scope="module", params=["paper", "hoap1"])
def model(request):
    return LegEyeModel(load_robot(request.param))


def urdf_joint_xyz(preset, joint):
    root = ET.parse(urdf_path(preset)).getroot()
    el = [j for j in root.findall("joint") if j.get("name") == joint][0]
    return np.array([float(v) for v in el.find("origin").get("xyz").split()])


def test_hip_centre_is_read_from_the_urdf(model):
    preset = model.robot.name.split("_")[-1]
    assert np.allclose(model.hip_center, urdf_joint_xyz(preset, "j0_hip_yaw"))


def test_straight_leg_reaches_thigh_plus_shank(model):
    preset = model.robot.name.split("_")[-1]
    L1 = urdf_joint_xyz(preset, "j2_knee_pitch")[0]
    L2 = urdf_joint_xyz(preset, "tip_marker_joint")[0]
    tip = model.tip_position([0.0, 0.0, 0.0], 0.0)
    assert np.linalg.norm(tip - model.hip_center) == pytest.approx(L1 + L2)
    bent = model.tip_position([0.0, 0.0, math.pi / 2], 0.0)
    assert np.linalg.norm(bent - model.hip_center) == pytest.approx(math.hypot(L1, L2))


def test_fk_ik_round_trip_over_the_paper_joint_region(model):
    rng = np.random.default_rng(1)
    for _ in range(60):
        j = np.radians([rng.uniform(-20, 20), rng.uniform(20, 60), rng.uniform(60, 100)])
        j3 = math.radians(rng.uniform(0, 70))
        p = model.tip_position(j, j3)
        j_ik = model.inverse_kinematics(p, j3, seed=j + 0.1)
        assert np.allclose(model.tip_position(j_ik, j3), p, atol=1e-9)
        assert model.within_limits(j_ik)


def test_jacobian_matches_finite_differences(model):
    j, j3, h = np.radians([5.0, 30.0, 80.0]), 0.4, 1e-6
    J = model.tip_jacobian(j, j3)
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        fd = (model.tip_position(j + e, j3) - model.tip_position(j - e, j3)) / (2 * h)
        assert np.allclose(J[:, k], fd, atol=1e-7)


def test_ik_outside_the_workspace_is_a_clear_error(model):
    far = model.hip_center + np.array([10.0, 0.0, 0.0])
    with pytest.raises(WorkspaceError, match="out of reach|outside the joint limits"):
        model.inverse_kinematics(far, 0.0)


def test_fixation_angles_put_the_point_on_both_optical_axes(model):
    K = Intrinsics.from_vertical_fov(320, 240, 1.0)
    p = model.tip_position(np.radians([0.0, 40.0, 80.0]), 0.2)
    a = model.fixation_angles(p)
    q = model.camera_angles(*a)
    for side in ("left", "right"):
        u, v, visible = project(model.camera_pose(side, q), K, p)
        assert visible
        assert u == pytest.approx(K.cx, abs=1e-6) and v == pytest.approx(K.cy, abs=1e-6)
    # left camera looks right (positive), right camera looks left, and both look down
    # (alpha_D positive upward: the tip is below the eyes)
    assert a[0] > a[1] and a[2] < 0


def test_camera_angles_map_alpha_D_to_the_tilt_joint(model):
    """alpha_D > 0 turns both optical axes up whichever way the URDF's tilt axis points; the
    joint positions map back to the same angles."""
    for a in ([0.1, -0.05, 0.3], [0.0, 0.0, -0.4]):
        q = model.camera_angles(*a)
        assert np.allclose(model.angles_from_joints(q), a)
        for side, pan in zip(("left", "right"), a[:2]):
            z = model.camera_pose(side, q)[:3, 2]   # optical axis in base_link
            # Helmholtz: the pan turns about the tilted vertical, so the elevation stays alpha_D
            assert z[2] == pytest.approx(math.sin(a[2]) * math.cos(pan), abs=1e-9)
    preset = model.robot.name.split("_")[-1]
    assert model.tilt_sign == {"paper": 1.0, "hoap1": -1.0}[preset]   # axis -y / +y in the URDF


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_paper_preset_is_the_set_up_of_eq_4_5():
    """The paper's set-up, in the paper's head frame H (x right along the baseline, y forward,
    z up, origin midway between the cameras): cameras at x = +-85 mm, the chain's base at
    S = (365, 125, -180) mm, tip = S + Rx(-j0) Rz(j1) [L1 ex + Rz(j2) L2 ex] with L1 = 450,
    L2 = 710 mm at j3 = 0; j3 about the first link's own axis."""
    m = LegEyeModel(load_robot("paper"))
    q0 = m.camera_angles(0.0, 0.0, 0.0)
    cams = {s: m.camera_pose(s, q0)[:3, 3] for s in ("left", "right")}
    mid = (cams["left"] + cams["right"]) / 2
    H = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]])      # base_link (REP 103) -> H axes
    def to_h(p):
        return H @ (np.asarray(p) - mid)
    assert np.allclose(to_h(cams["right"]), [0.085, 0, 0]) and np.allclose(to_h(cams["left"]), [-0.085, 0, 0])
    S, L1, L2, ex = np.array([0.365, 0.125, -0.180]), 0.450, 0.710, np.array([1.0, 0, 0])
    assert np.allclose(to_h(m.hip_center), S)
    rng = np.random.default_rng(2)
    for _ in range(20):
        j = rng.uniform(-1.0, 1.5, 3)
        tip = S + _rx(-j[0]) @ _rz(j[1]) @ (L1 * ex + _rz(j[2]) @ (L2 * ex))
        assert np.allclose(to_h(m.tip_position(j, 0.0)), tip, atol=1e-12)
        j3 = rng.uniform(0.0, 1.2)     # about the first link: the knee stays, the tip turns about it
        knee = S + _rx(-j[0]) @ _rz(j[1]) @ (L1 * ex)
        p3 = to_h(m.tip_position(j, j3))
        assert np.linalg.norm(p3 - knee) == pytest.approx(L2)
        assert np.linalg.norm(p3 - S) == pytest.approx(np.linalg.norm(tip - S))
    # Helmholtz: the tilt turns about the baseline, then each pan about the tilted vertical
    q = m.camera_angles(0.3, -0.2, -0.4)
    for side, pan in (("left", 0.3), ("right", -0.2)):
        Rc = H @ m.camera_pose(side, q)[:3, :3]            # optical axes in H
        want = _rx(-0.4) @ _rz(-pan)                       # alpha_D up about x, pan right about z
        assert np.allclose(Rc[:, 2], want @ [0, 1, 0])     # optical z = the camera's forward


def test_region_spherical_coordinates(model):
    p = model.spherical_to_cartesian(0.1, math.radians(90), math.radians(90))
    assert np.allclose(p - model.hip_center, [0.1, 0.0, 0.0])     # straight ahead
    p = model.spherical_to_cartesian(0.1, 0.0, math.radians(90))
    assert np.allclose(p - model.hip_center, [0.0, -0.1, 0.0])    # lateral (-y)
    p = model.spherical_to_cartesian(0.1, 1.0, 0.0)
    assert np.allclose(p - model.hip_center, [0.0, 0.0, -0.1])    # straight down


def test_missing_urdf_and_missing_joint_are_clear_errors(tmp_path):
    with pytest.raises(UrdfError, match="no URDF for robot preset 'nope'"):
        load_robot("nope")
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="x"><link name="base_link"/></robot>')
    from lvs_ros.core.urdf_model import RobotModel
    with pytest.raises(UrdfError, match="does not descend"):
        LegEyeModel(RobotModel.from_file(bad))
    assert set(LEG_JOINTS)  # names are the interface to the URDF


def test_batched_inverse_kinematics_is_the_one_point_solver(model):
    """Reachable points give the same j to 1e-9 rad, with and without a seed; a point out of
    reach is flagged where inverse_kinematics raises."""
    rng = np.random.default_rng(11)
    lo, hi = model.leg_limits[:, 0], model.leg_limits[:, 1]
    js = rng.uniform(lo + 0.1, hi - 0.1, size=(12, 3))
    P = model.tip_positions(js, 0.3)
    far = model.hip_center + [0.0, 0.0, -3.0 * np.linalg.norm(P[0] - model.hip_center)]
    P = np.vstack([P, far])
    seeds = np.vstack([js + 0.05, np.full((1, 3), np.nan)])
    for s in (None, seeds):
        J, ok = model.inverse_kinematics_batch(P, 0.3, seeds=s)
        assert ok.tolist() == [True] * 12 + [False] and np.isnan(J[-1]).all()
        for p, j, row in zip(P[:-1], J[:-1], range(12)):
            one = model.inverse_kinematics(p, 0.3, seed=None if s is None else s[row])
            assert np.abs(one - j).max() < 1e-9
    with pytest.raises(WorkspaceError):
        model.inverse_kinematics(far, 0.3)


def test_batched_fixation_is_the_one_point_fixation(model):
    """Points in front of the head: the same camera angles to 1e-9 rad; a point behind the
    cameras is flagged where fixation_angles raises."""
    q = model.camera_angles(0.0, 0.0, 0.0)
    pose = model.camera_pose("left", q)
    ahead, behind = pose[:3, :3] @ [0.0, 0.0, 1.0], pose[:3, :3] @ [0.0, 0.0, -1.0]
    reach = np.linalg.norm(model.tip_position(np.zeros(3), 0.0) - model.hip_center)
    rng = np.random.default_rng(4)
    P = [pose[:3, 3] + reach * (ahead + rng.uniform(-0.3, 0.3, 3)) for _ in range(8)]
    P.append(pose[:3, 3] + reach * behind)
    A, ok = model.fixation_angles_batch(np.array(P))
    assert ok.tolist() == [True] * 8 + [False] and np.isnan(A[-1]).all()
    for p, a in zip(P[:-1], A[:-1]):
        assert np.abs(model.fixation_angles(p) - a).max() < 1e-9
    with pytest.raises(WorkspaceError):
        model.fixation_angles(P[-1])
