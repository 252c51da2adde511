"""core/gaze.py: the gaze law in binocular space, against the URDF's own cameras (projection by
forward kinematics), and a closed loop of it that brings a point outside one image into both."""
import math

import numpy as np
import pytest

from lvs_ros.core import gaze
from lvs_ros.core.binocular import binocular_from_camera_angles
from lvs_ros.core.camera import Intrinsics
from lvs_ros.core.kinematics import LegEyeModel
from lvs_ros.core.urdf_model import load_robot

K = Intrinsics.from_vertical_fov(320, 240, 1.0)


@pytest.fixture(scope="module")
def model():
    return LegEyeModel(load_robot("hoap1"))


def seen(model, angles, p):
    """SeenPoint of base_link point p with the cameras at eq. 1 angles (found = inside the image)."""
    q = model.camera_angles(*angles)
    I, found = [0.0] * 4, []
    for s, side in enumerate(("left", "right")):
        pc = np.linalg.solve(model.camera_pose(side, q), np.append(p, 1.0))
        u, v = K.fx * pc[0] / pc[2] + K.cx, K.fy * pc[1] / pc[2] + K.cy
        found.append(bool(pc[2] > 0 and 0 <= u <= K.width - 1 and 0 <= v <= K.height - 1))
        I[s], I[2 + s] = (u - K.cx, v - K.cy) if found[-1] else (math.nan, math.nan)
    return gaze.SeenPoint(tuple(I), tuple(found))


def test_eq1_and_its_inverse():
    a = np.array([0.31, -0.12, -0.7])
    V = gaze.fixation_of(a)
    assert V == pytest.approx(binocular_from_camera_angles(*a))
    assert gaze.angles_fixating(V) == pytest.approx(a, abs=1e-15)


def test_a_point_seen_in_both_images_has_the_V_of_its_fixation(model):
    """eq. 2 with arctangents, from the rendered geometry, against eq. 1 of the angles that
    fixate the point: equal up to eq. 2's approximation of the vertical (a few mrad here)."""
    p = np.array([0.12, -0.07, -0.05])
    angles = model.fixation_angles(p + [0.01, 0.015, -0.01])
    V = gaze.estimate_point(seen(model, angles, p), angles, K.fx, K.fy, vergence_guess=0.0)
    assert V == pytest.approx(binocular_from_camera_angles(*model.fixation_angles(p)), abs=5e-3)


def test_one_image_and_the_right_vergence_aims_the_other_camera(model):
    """A point in the left image only: its estimate with its true vergence turns the right
    camera onto it (the epipolar search of the module's docstring), to within a few px."""
    p = np.array([0.12, -0.07, -0.05])
    true_V = binocular_from_camera_angles(*model.fixation_angles(p))
    angles = model.fixation_angles(p + [0.0, -0.26, 0.0])       # looking 26 cm to its right
    pt = seen(model, angles, p)
    assert pt.found == (True, False)
    V = gaze.estimate_point(pt, angles, K.fx, K.fy, vergence_guess=true_V[0])
    aimed = seen(model, gaze.angles_fixating(V), p)
    assert aimed.both
    assert max(abs(x) for x in aimed.I) < 4.0


def test_goal_is_the_midpoint_and_states(model):
    tip, target = np.array([0.12, -0.07, -0.05]), np.array([0.14, -0.05, -0.02])
    angles = model.fixation_angles(0.5 * (tip + target))
    a, b = seen(model, angles, tip), seen(model, angles, target)
    goal, state = gaze.gaze_goal(a, b, angles, K.fx, K.fy)
    assert state is gaze.GazeState.BOTH_SEEN
    mid = 0.5 * (gaze.estimate_point(a, angles, K.fx, K.fy, 0) + gaze.estimate_point(b, angles, K.fx, K.fy, 0))
    assert goal == pytest.approx(mid)
    lost = gaze.SeenPoint((math.nan,) * 4, (False, False))
    goal, state = gaze.gaze_goal(a, lost, angles, K.fx, K.fy)
    assert state is gaze.GazeState.PARTLY_SEEN and goal == pytest.approx(gaze.estimate_point(a, angles, K.fx, K.fy, 0))
    assert gaze.gaze_goal(lost, lost, angles, K.fx, K.fy) == (None, gaze.GazeState.NOTHING_SEEN)


def test_velocity_saturates_keeps_direction_clips_and_holds_on_bad_input():
    params = gaze.GazeParams(gain=4.0, max_velocity=1.0, deadband=0.01)
    a = np.zeros(3)
    u = gaze.gaze_velocity(a, gaze.fixation_of([0.5, 0.1, -0.2]), params)
    assert np.max(np.abs(u)) == pytest.approx(1.0)
    assert u / np.linalg.norm(u) == pytest.approx(np.array([0.5, 0.1, -0.2]) / np.linalg.norm([0.5, 0.1, -0.2]))
    assert not np.any(gaze.gaze_velocity(a, gaze.fixation_of([0.005, -0.005, 0.009]), params))   # deadband
    small = gaze.gaze_velocity(a, gaze.fixation_of([0.02, 0.0, 0.0]), params)
    assert small == pytest.approx([0.08, 0.0, 0.0])                                             # gain x error
    clipped = gaze.gaze_velocity(a, gaze.fixation_of([0.9, 0.0, 0.0]), params,
                                 lower=[-0.1, -0.1, -0.1], upper=[0.1, 0.1, 0.1])
    assert clipped == pytest.approx([0.4, 0.0, 0.0])                                            # goal clipped to 0.1
    for bad_goal in (None, np.array([math.nan, 0.0, 0.0])):
        assert not np.any(gaze.gaze_velocity(a, bad_goal, params))
    assert not np.any(gaze.gaze_velocity([math.inf, 0, 0], np.zeros(3), params))


@pytest.mark.parametrize("field, value", [("gain", 0.0), ("max_velocity", -1.0), ("deadband", -0.1),
                                          ("gain", math.nan)])
def test_params_refuse_bad_values(field, value):
    with pytest.raises(ValueError, match=field):
        gaze.GazeParams(**{field: value})


@pytest.mark.parametrize("offset", [[-0.1, 0.0, -0.15], [0.0, 0.15, 0.0], [0.1, -0.25, 0.0], [0.2, -0.15, 0.0],
                                    [0.2, 0.25, -0.15]])
def test_closed_loop_brings_both_points_into_both_images(model, offset):
    """The law at 30 Hz on the URDF's cameras (angles integrated, one frame of delay): from a
    start where one point is outside one image, tip and target end in both images, about their
    midpoint."""
    tip, target = np.array([0.12, -0.07, -0.05]), np.array([0.15, -0.03, -0.03])
    angles = model.fixation_angles(0.5 * (tip + target) + offset)
    start = [seen(model, angles, p) for p in (tip, target)]
    assert not all(s.both for s in start) and all(s.any for s in start)
    params, T, u = gaze.GazeParams(), 1 / 30, np.zeros(3)
    for _ in range(90):     # 3 s
        a, b = seen(model, angles, tip), seen(model, angles, target)
        goal, _ = gaze.gaze_goal(a, b, angles, K.fx, K.fy)
        angles, u = angles + T * u, gaze.gaze_velocity(angles, goal, params)
    a, b = seen(model, angles, tip), seen(model, angles, target)
    assert a.both and b.both
    mid = [(x + y) / 2 for x, y in zip(a.I, b.I)]
    assert max(abs(m) for m in mid) < 3.0          # px: the midpoint at the image centres
