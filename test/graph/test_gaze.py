"""Active gaze in the real graph, on the lockstep sim clock: a run that starts
with a point outside the images converges with the active_gaze node driving the cameras (as in
the in-process model of it) and does not without it; the eyes keep a moving target in both images while a still tip's V stays
put (binocular space adds the camera angles to the image term)."""
import dataclasses

import numpy as np
import pytest

from lvs_ros.core import simulate
from lvs_ros.core.kinematics import LegEyeModel
from lvs_ros.core.lvs_table import load_table
from lvs_ros.core.urdf_model import load_robot, share_dir
from lvs_ros.experiments import gaze, scenarios
from lvs_ros.experiments.graph_session import GraphSession


@pytest.fixture(scope="module")
def model():
    return LegEyeModel(load_robot("hoap1"))


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    with GraphSession(tmp_path_factory.mktemp("gaze_graph"), gaze=True) as s:
        yield s


def out_of_view_run(model):
    """The third default run (j3 = 60 deg) with the cameras starting away from its midpoint:
    one of tip and target outside the images, the other in both (by the model's projection)."""
    spec = scenarios.default_runs(model)[2]
    found = gaze.out_of_view_fixation(model, simulate.default_intrinsics(), spec.start_tip(model),
                                      np.asarray(spec.target_xyz), np.random.default_rng(3))
    assert found is not None
    fixate, seen = found
    assert not all(all(s) for s in seen.values())
    return dataclasses.replace(spec, fixate_xyz=tuple(fixate))


@pytest.mark.parametrize("active", [True, False], ids=["gaze", "cameras_still"])
def test_a_point_outside_one_image_at_the_start(session, model, active):
    spec = out_of_view_run(model)
    session.set_parameters("active_gaze", {"active": active})
    start = {}

    def before_start():
        start["found"] = list(session.features.tip_found) + list(session.features.target_found)

    r = session.run(spec, model, seconds=8.0, before_start=before_start)
    assert not all(start["found"]), f"the premise: a point is not found in one image at the start {start}"
    if active:
        assert r.converged and r.final_error_mm < 2.0, r.summary()
        assert r.limit_violations == 0 and r.max_velocity_ratio <= 1.0 + 1e-6
        # the in-process model of the same run (core.simulate with gaze): the same outcome, a
        # time to converge within the tolerance of test_model_agreement (measured over 50
        # such pairs: median +0.03 s, at most 0.27 s; docs/results.md)
        table = load_table(share_dir() / "config" / "hoap1_lvs_table.yaml", model.robot.sha256)
        m = gaze.model_run(model, spec, table, seconds=8.0)
        assert m.converged, m.detail
        assert r.time_to_converge_s == pytest.approx(m.time_to_converge_s, abs=0.5)
    else:
        assert not r.converged and r.final_state == "HALTED_FEATURE_LOST", r.summary()


def test_eyes_keep_a_moving_target_in_view_and_a_still_tips_V_stays_put(session, model):
    session.set_parameters("active_gaze", {"active": True})
    spec = scenarios.default_runs(model)[1]
    rows = gaze.still_tip_moving_target(session, model, spec, amplitude=0.06, frames=120)
    assert all(all(f) for f in rows["target_found"]) and all(all(f) for f in rows["tip_found"])
    A, truth = np.array(rows["camera_angles"]), np.array(rows["true_camera_angles"])
    # each V was computed with the camera angles of its own image (not a newer joint state)
    differ = [(i, A[i].tolist(), truth[i].tolist()) for i in range(len(A)) if not np.array_equal(A[i], truth[i])]
    assert not differ, f"{len(differ)} of {len(A)} frames: {differ[:5]}"
    sweep = A.max(axis=0) - A.min(axis=0)
    assert sweep.min() > np.radians(3.0), np.degrees(sweep)      # the eyes did move
    V = np.array(rows["tip_V"])
    spread = V.max(axis=0) - V.min(axis=0)
    # measured 3.7 / 6.7 / 4.2 mrad (docs/results.md) for a 5-9 deg sweep; without the camera
    # angles in V it would move by the sweep itself, 95-150 mrad
    assert np.all(spread < 0.010), spread
