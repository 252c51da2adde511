import math

import numpy as np
import pytest

from lvs_ros.core.binocular import (binocular_from_camera_angles, binocular_from_image,
                                    image_to_binocular_matrix, image_vector)
from lvs_ros.core.camera import Intrinsics, project
from lvs_ros.core.fit import binocular_of_point
from lvs_ros.core.kinematics import LegEyeModel
from lvs_ros.core.urdf_model import load_robot


def test_eq1_by_hand():
    # alpha_L = 0.10, alpha_R = -0.05, alpha_D = 0.30:
    # gamma = 0.10 + 0.05 = 0.15, theta = (0.10 - 0.05)/2 = 0.025, delta = 0.30
    assert np.allclose(binocular_from_camera_angles(0.10, -0.05, 0.30), [0.15, 0.025, 0.30])


def test_eq2_small_angle_by_hand():
    # X_L = 10, X_R = -6, Y_L = 4, Y_R = 6 px (Y down), f = 100 px:
    # (X_L - X_R)/f = 0.16, (X_L + X_R)/2f = 0.02, -(Y_L + Y_R)/2f = -0.05 (below the centre)
    V = binocular_from_image((0.10, -0.05, 0.30), 10, -6, 4, 6, f=100)
    assert np.allclose(V, [0.15 + 0.16, 0.025 + 0.02, 0.30 - 0.05])


def test_eq2_exact_arctan_by_hand():
    V = binocular_from_image((0.0, 0.0, 0.0), 100, -100, 100, 100, f=100, exact=True)
    # atan(1) = pi/4 in each image; Y = +100 px is below the centre: delta = -pi/4
    assert np.allclose(V, [math.pi / 2, 0.0, -math.pi / 4])


@pytest.mark.parametrize("preset", ["paper", "hoap1"])
def test_a_point_below_the_eyes_has_negative_delta_through_eq1(preset):
    """delta and alpha_D positive upward (the paper's eq. 4 needs it): a point below the
    cameras is fixated with alpha_D < 0, one above with alpha_D > 0."""
    model = LegEyeModel(load_robot(preset))
    eyes = np.mean([model.camera_pose(s, model.camera_angles(0, 0, 0))[:3, 3] for s in ("left", "right")], axis=0)
    scale = np.linalg.norm(model.tip_position(np.zeros(3), 0.0) - model.hip_center)  # L1 + L2
    ahead = eyes + np.array([scale, 0.0, 0.0])
    below, above = ahead - [0, 0, 0.3 * scale], ahead + [0, 0, 0.3 * scale]
    assert binocular_of_point(model, below)[2] < -0.1
    assert binocular_of_point(model, above)[2] > 0.1
    assert abs(binocular_of_point(model, ahead)[2]) < 1e-9
    # the tip of the paper's joint region is below the eyes in both presets
    assert binocular_of_point(model, model.tip_position(np.radians([0, 40, 80]), 0.0))[2] < 0


@pytest.mark.parametrize("preset", ["paper", "hoap1"])
def test_a_point_below_the_eyes_has_negative_delta_through_eq2(preset):
    """Eq. 2 from image points: cameras looking straight ahead (all angles 0) image a point
    below their optical axes at v > cy (Y > 0), and eq. 2 gives delta < 0; with the cameras
    fixating a point, a second point below that one gets a smaller delta."""
    model = LegEyeModel(load_robot(preset))
    K = Intrinsics.from_vertical_fov(640, 480, 1.0)
    scale = np.linalg.norm(model.tip_position(np.zeros(3), 0.0) - model.hip_center)
    eyes = np.mean([model.camera_pose(s, model.camera_angles(0, 0, 0))[:3, 3] for s in ("left", "right")], axis=0)

    def eq2(a, p):
        q = model.camera_angles(*a)
        (uL, vL, okL), (uR, vR, okR) = (project(model.camera_pose(s, q), K, p) for s in ("left", "right"))
        assert okL and okR
        return binocular_from_image(a, *image_vector(uL, uR, vL, vR, K.cx, K.cx, K.cy, K.cy), f=K.fx), (vL, vR)

    V, v = eq2(np.zeros(3), eyes + scale * np.array([1.0, 0.0, -0.2]))
    assert min(v) > K.cy and V[2] < -0.1
    p0 = model.tip_position(np.radians([0, 40, 80]), 0.0)
    a = model.fixation_angles(p0)
    V0, _ = eq2(a, p0)
    V1, v1 = eq2(a, p0 - [0, 0, 0.02 * scale])
    assert V0[2] == pytest.approx(a[2], abs=1e-9) and a[2] < 0
    assert min(v1) > K.cy and V1[2] < V0[2] - 0.005


def test_matrix_T_is_eq2_offsets():
    f = 277.0
    I = np.array([12.5, -3.0, 7.0, 9.5])
    offsets = binocular_from_image((0, 0, 0), *I, f=f)
    assert np.allclose(image_to_binocular_matrix(f) @ I, offsets)
    assert offsets[2] == pytest.approx(-(7.0 + 9.5) / (2 * f))   # Y down: the Y term flips
    assert np.allclose(image_vector(100, 90, 50, 60, 80, 80, 40, 40), [20, 10, 10, 20])


@pytest.mark.parametrize("preset", ["paper", "hoap1"])
def test_image_form_agrees_with_fixation_form(preset):
    """A point near the fixation point: eq. 2 from its two images approximates eq. 1 at the
    angles that would fixate it; the arctan form is closer than the small-angle form."""
    model = LegEyeModel(load_robot(preset))
    K = Intrinsics.from_vertical_fov(640, 480, 1.0)
    p0 = model.tip_position(np.radians([0, 40, 80]), 0.0)
    a = model.fixation_angles(p0)
    q = model.camera_angles(*a)
    errs = {}
    for exact in (False, True):
        worst = 0.0
        for dp in ([0.01, 0, 0], [0, 0.01, 0], [0, 0, -0.01]):
            p = p0 + np.array(dp) * (1 if preset == "hoap1" else 5)
            (uL, vL, _), (uR, vR, _) = (project(model.camera_pose(s, q), K, p) for s in ("left", "right"))
            V = binocular_from_image(a, uL - K.cx, uR - K.cx, vL - K.cy, vR - K.cy, f=K.fx, exact=exact)
            worst = max(worst, float(np.max(np.abs(V - binocular_of_point(model, p)))))
        errs[exact] = worst
    # rad, for a point ~2-3 deg off the fixation point. Eq. 2's Y term is first order only up
    # to the pan: a Helmholtz camera panned by alpha sees an elevation offset d_delta at
    # Y/f ~ d_delta cos(alpha), so delta is off by ~(1 - cos alpha) |d_delta| (measured: 0.0025
    # for paper, pans 23/14 deg, d_delta 0.047 rad; 0.0008 for hoap1).
    assert errs[True] < 0.003 and errs[False] < 0.003
