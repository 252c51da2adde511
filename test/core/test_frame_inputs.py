"""core.frame_inputs: the tip prior, the reach check and the epipolar rows of one frame, as
blob_tracker and `lvs bench tracking` both hand them to the stereo tracker."""
import numpy as np
import pytest

from lvs_ros.core import frame_inputs, reach, tip_prior
from lvs_ros.core.camera import Intrinsics, project
from lvs_ros.core.kinematics import LEG_JOINTS, REDUNDANT_JOINT, LegEyeModel
from lvs_ros.core.urdf_model import load_robot

K = Intrinsics.from_vertical_fov(320, 240, 1.0)


@pytest.fixture(scope="module")
def model():
    return LegEyeModel(load_robot("hoap1"))


@pytest.fixture(scope="module")
def eyes(model):
    j, j3 = (-0.3, 0.6, 1.5), 0.4
    tip = model.tip_position(j, j3)
    q = {**model.leg_angles(j, j3), **model.camera_angles(*model.fixation_angles(tip + np.array((0.02, 0.0, 0.01))))}
    return tip_prior.EyesAt(model, q)


def test_all_off_gives_nothing_and_no_reason(eyes):
    given = frame_inputs.FrameInputs().of(frame_inputs.one_state(eyes), (K, K))
    assert (given.priors, given.reach, given.rows) == (None, None, None)
    assert (given.no_prior, given.no_reach, given.no_rows) == ("", "", "")


def test_the_inputs_are_the_prior_the_reach_check_and_the_epipolar_distance(model, eyes):
    rules = frame_inputs.FrameInputs(prior_radius=25.0, marker_radius=tip_prior.marker_radius(model),
                                     leg_reach=reach.LegReach(model), reach_margin=0.03, epipolar=True)
    given = rules.of(frame_inputs.one_state(eyes), (K, K))
    points, why = eyes.image_points(K, K)
    assert why == "" and given.priors == {"tip": (points, 25.0, eyes.image_radii(K, K, tip_prior.marker_radius(model)))}
    tip = model.tip_position([eyes.q[n] for n in LEG_JOINTS], eyes.q[REDUNDANT_JOINT])
    uv = tuple(tuple(project(T, K, tip)[:2]) for T in eyes.poses)
    assert given.reach["target"](uv) == ""                   # the tip itself is within reach
    assert given.rows(uv) == pytest.approx(0.0, abs=1e-6)    # a true point is on its epipolar line
    assert given.rows((uv[0], (uv[1][0], uv[1][1] + 3.0))) == pytest.approx(3.0, abs=0.3)


def test_without_cameras_each_rule_says_why_and_the_reach_check_refuses(model, eyes):
    rules = frame_inputs.FrameInputs(prior_radius=25.0, marker_radius=0.018, leg_reach=reach.LegReach(model),
                                     reach_margin=0.03, epipolar=True)
    given = rules.of(frame_inputs.one_state(eyes), None, "no right CameraInfo yet")
    assert given.priors is None and given.rows is None
    assert given.no_prior == given.no_reach == given.no_rows == "no right CameraInfo yet"
    assert given.reach["target"](((100.0, 100.0), (90.0, 100.0))) == "no reach check: no right CameraInfo yet"
    # a joint state too old for the right image: the same, with its reason
    stale = ((eyes, ""), (None, "joint_states 0.5 s older than the image"))
    given = rules.of(stale, (K, K))
    assert given.priors is None and given.no_prior == given.no_rows == "joint_states 0.5 s older than the image"
