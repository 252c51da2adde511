"""core.tip_prior: the tip marker's image point in each eye from the joint angles and the URDF."""
import math

import numpy as np
import pytest

from lvs_ros.core import tip_prior
from lvs_ros.core.calibration import undistort_points
from lvs_ros.core.camera import Intrinsics, project
from lvs_ros.core.kinematics import CAMERA_JOINTS, LEG_JOINTS, NECK_JOINTS, REDUNDANT_JOINT, LegEyeModel
from lvs_ros.core.urdf_model import load_robot


@pytest.fixture(scope="module")
def model():
    return LegEyeModel(load_robot("hoap1"))


def pose(model, j=(-0.3, 0.6, 1.5), j3=0.4, away=(0.02, 0.0, 0.01)):
    """Joint angles with the eyes fixating a point `away` [m] from the tip."""
    tip = model.tip_position(j, j3)
    return {**model.leg_angles(j, j3), **model.camera_angles(*model.fixation_angles(tip + np.array(away)))}


def test_the_joints_it_reads_are_the_leg_the_eyes_and_the_neck(model):
    assert set(tip_prior.prior_joints(model)) == {*LEG_JOINTS, REDUNDANT_JOINT, *CAMERA_JOINTS, *NECK_JOINTS}


def test_the_points_are_the_tip_projected_into_each_eye(model):
    K = Intrinsics.from_vertical_fov(320, 240, 1.0)
    q = pose(model)
    points, why = tip_prior.tip_image_points(model, q, K, K)
    assert why == ""
    tip = model.tip_position([q[n] for n in LEG_JOINTS], q[REDUNDANT_JOINT])
    for side, uv in zip(("left", "right"), points):
        assert uv == pytest.approx(project(model.camera_pose(side, q), K, tip)[:2], abs=1e-9)


def test_a_distorted_camera_gets_the_raw_image_point(model):
    K = Intrinsics.from_vertical_fov(320, 240, 1.0)
    Kd = Intrinsics(K.width, K.height, K.fx, K.fy, K.cx, K.cy, (-0.25, 0.08, 0.001, -0.001, 0.0))
    q = pose(model, away=(0.05, 0.03, 0.04))   # the tip far from the image centres
    ideal, _ = tip_prior.tip_image_points(model, q, K, K)
    raw, _ = tip_prior.tip_image_points(model, q, Kd, Kd)
    for p, r in zip(ideal, raw):
        assert math.dist(p, r) > 0.3                       # the distortion moves it ...
        assert undistort_points(r, Kd)[0] == pytest.approx(p, abs=1e-6)   # ... and undistorting brings it back


def test_no_prior_without_every_angle_or_with_a_nan_one(model):
    K = Intrinsics.from_vertical_fov(320, 240, 1.0)
    q = pose(model)
    points, why = tip_prior.tip_image_points(model, {n: v for n, v in q.items() if n != "neck_tilt"}, K, K)
    assert points is None and why == "no angle of neck_tilt"
    points, why = tip_prior.tip_image_points(model, {**q, "j2_knee_pitch": float("nan")}, K, K)
    assert points is None and why == "the angle of j2_knee_pitch is not finite"


def test_no_prior_when_the_tip_is_behind_an_eye(model):
    K = Intrinsics.from_vertical_fov(320, 240, 1.0)
    q = pose(model)
    q["left_camera_pan"] += np.pi          # the left eye looks away
    points, why = tip_prior.tip_image_points(model, q, K, K)
    assert points is None and why == "the tip is not in front of the left camera"


def test_the_markers_image_radius_is_the_urdf_spheres_at_its_distance(model):
    K = Intrinsics.from_vertical_fov(320, 240, 1.0)
    q = pose(model)
    assert tip_prior.marker_radius(model) == 0.018
    radii = tip_prior.tip_image_radii(model, q, K, K, 0.018)
    tip = model.tip_position([q[n] for n in LEG_JOINTS], q[REDUNDANT_JOINT])
    for side, r in zip(("left", "right"), radii):
        # the silhouette of the sphere: its rim's rays at asin(R / d) from its centre's
        T = model.camera_pose(side, q)
        d = float(np.linalg.norm(tip - T[:3, 3]))
        assert r == pytest.approx(K.fx * math.tan(math.asin(0.018 / d)), rel=1e-9)
        assert 5.0 < r < 30.0


def test_a_still_point_is_reprojected_where_the_moved_cameras_see_it(model):
    K = Intrinsics.from_vertical_fov(320, 240, 1.0)
    q = pose(model)
    point = model.tip_position([q[n] for n in LEG_JOINTS], q[REDUNDANT_JOINT]) + np.array([0.01, -0.02, 0.005])
    seen = [project(model.camera_pose(s, q), K, point)[:2] for s in ("left", "right")]
    assert np.ravel(tip_prior.reproject(model, K, K, seen, q, q)) == pytest.approx(np.ravel(seen), abs=1e-6)
    moved = {**q, **model.camera_angles(*model.fixation_angles(point + np.array([0.06, 0.04, -0.02])))}
    now = tip_prior.reproject(model, K, K, seen, q, moved)
    truth = [project(model.camera_pose(s, moved), K, point)[:2] for s in ("left", "right")]
    assert np.ravel(now) == pytest.approx(np.ravel(truth), abs=1e-6)
    assert max(abs(a - b) for p, t in zip(seen, truth) for a, b in zip(p, t)) > 5.0   # the image did move


def test_a_frame_looks_up_each_eyes_joint_state_once_and_shares_one_of_both(model):
    """frame_eyes: per image the joint state at its own stamp (at most max_age older), one
    EyesAt for both images of one joint state (its poses computed once), the reason otherwise."""
    from lvs_ros.core.history import StampedHistory
    history = StampedHistory()
    assert tip_prior.frame_eyes(model, history, (1.0, 1.0), 0.1) == ((None, "no joint_states yet"),) * 2
    q, q2 = pose(model), pose(model, away=(0.0, 0.03, 0.0))
    history.add(1.0, q)
    (left, why_l), (right, why_r) = tip_prior.frame_eyes(model, history, (1.0, 1.05), 0.1)
    assert left is right and left.q is q and why_l == why_r == ""
    assert left.poses is right.poses and left.poses[1] == pytest.approx(model.camera_pose("right", q))
    history.add(1.02, q2)
    (left, _), (right, _) = tip_prior.frame_eyes(model, history, (1.0, 1.03), 0.1)
    assert (left.q, right.q) == (q, q2)
    (left, _), (right, why) = tip_prior.frame_eyes(model, history, (1.0, 1.5), 0.1)
    assert left.q is q and right is None
    assert why == "the joint state before the image is 0.480 s older than it (tip_prior_max_age 0.1 s)"
    history.add(2.0, "joint_states rejected: position of j1_hip_pitch is not finite")
    assert tip_prior.frame_eyes(model, history, (2.0, 0.5), 0.1) == (
        (None, "joint_states rejected: position of j1_hip_pitch is not finite"),
        (None, "every joint state kept is newer than the image (by 0.500 s or more)"))
