"""j3 under control over topics: lvs_controller with j3_control, the goal sent on
lvs/j3_goal once the tip converged; j3 follows it to 60 deg and back while the tip holds."""
import math

from lvs_ros.core.kinematics import LegEyeModel
from lvs_ros.core.urdf_model import load_robot
from lvs_ros.experiments import scenarios
from lvs_ros.experiments.demo import J3Plan, J3Sequencer, excursion, j3_goal_publisher
from lvs_ros.experiments.graph_session import GraphSession

# [px] tracked, [mm] true: the tip's largest distance from the target while j3 moves 60 deg at
# 0.5 rad/s with the feed-forward. Measured with `lvs demo --j3-goal 60 --j3-back`
# (docs/results.md, "j3 under control"): 3.28 / 2.99 px, 4.85 / 4.06 mm; without the
# feed-forward 9.04 / 9.43 px, 10.9 / 11.5 mm. The bounds sit between the two.
MAX_EXCURSION_PX = 5.0
MAX_EXCURSION_MM = 7.0
J3_TOLERANCE = math.radians(0.5)


def test_j3_follows_its_goal_while_the_tip_holds(tmp_path):
    model = LegEyeModel(load_robot("hoap1"))
    spec = scenarios.default_runs(model)[0]        # Fig. 12, j3 = 0
    plan = J3Plan(math.radians(60.0), back=True, tolerance=J3_TOLERANCE)
    extra = plan.extra_time(spec.j3)
    with GraphSession(tmp_path / "logs", overrides={"lvs_controller": {"j3_control": True}}) as session:
        publish = j3_goal_publisher(session)
        publish(spec.j3)
        session.spin(0.2)
        seq = J3Sequencer(plan, spec.j3, publish)
        r = session.run(spec, model, seconds=5.0 + extra, hold=extra, progress=seq)
        final_j3 = session.status.j3
    phases = [excursion(ph, r.trajectory, r.image_errors, r.target_xyz_m) for ph in seq.phases]
    report = f"{r.summary()}\n{phases}"
    assert r.converged and r.final_error_px < 0.5, report
    assert [round(p["goal_deg"], 6) for p in phases] == [60.0, 0.0], report
    assert all("t_reached" in p and "t_end" in p for p in phases), report
    assert abs(final_j3 - spec.j3) < J3_TOLERANCE, report
    for p in phases:
        assert p["lost_frames"] == 0, report
        assert p["max_error_px"] < MAX_EXCURSION_PX and p["max_error_mm"] < MAX_EXCURSION_MM, report
    assert not r.halts and r.limit_violations == 0, report
