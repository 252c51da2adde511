"""The whole simulated graph over real topics: it servos the tip onto the target for
j3 = 0, 30, 60 deg (lvs demo, lockstep simulated time, so the outcome does not depend on the
machine's load), and a target that leaves the field of view halts the leg until it returns."""
import json
import math
import subprocess

import numpy as np

from lvs_ros.launcher import Graph
from ros_helpers import executable, spin_until

# Bounds stated for the default runs (docs/demo.md gives the measured values): converged in
# image space, and within 1.5 mm in 3-D, in at most 3 s of simulated time.
MAX_ERROR_PX = 0.5
MAX_ERROR_MM = 1.5
MAX_TIME_S = 3.0


def test_demo_converges_for_j3_0_30_60(tmp_path):
    summary = tmp_path / "summary.json"
    out = subprocess.run([str(executable("lvs")), "demo", "--no-progress", "--summary", str(summary),
                          "--plot", str(tmp_path / "trajectories.png"), "--log-dir", str(tmp_path / "logs"),
                          "--seconds", "10"], capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stdout + out.stderr
    doc = json.loads(summary.read_text())
    runs = doc["runs"]
    assert doc["clock"] == "lockstep"
    assert [round(r["j3_deg"]) for r in runs] == [0, 30, 60]
    for r in runs:
        assert r["converged"] and r["final_state"] == "CONVERGED", r
        assert r["final_error_px"] < MAX_ERROR_PX and r["final_error_mm"] < MAX_ERROR_MM, r
        assert r["time_to_converge_s"] <= MAX_TIME_S and not r["halts"], r
        assert r["frames"] > 0 and len(r["trajectory"]) > 10
    assert (tmp_path / "trajectories.png").stat().st_size > 10_000


def test_target_out_of_view_halts_the_leg_and_its_return_resumes(tmp_path, ros_node):
    from geometry_msgs.msg import PointStamped
    from lvs_interfaces.msg import ServoStatus
    from sensor_msgs.msg import JointState
    from lvs_ros.core.kinematics import LEG_JOINTS, LegEyeModel
    from lvs_ros.core.urdf_model import load_robot
    from lvs_ros.experiments.scenarios import default_runs
    model = LegEyeModel(load_robot("hoap1"))
    run = default_runs(model)[1]                        # the j3 = 30 deg run of the paper's Fig. 13
    j3, start, target = run.j3, np.array(run.start), np.array(run.target_xyz)
    fixate = run.fixation_point(model)

    def sp(r, phi, psi):
        return model.spherical_to_cartesian(r, math.radians(phi), math.radians(psi))
    overrides = {"hoap1_bridge": {"pybullet.start_positions": [*map(float, start), j3],
                                  "pybullet.fixate_point": fixate.tolist()},
                 "stereo_camera": {"pybullet.target_xyz": target.tolist()}}
    from lvs_interfaces.msg import StereoFeatures
    status, joints, features = [], [], []
    ros_node.create_subscription(ServoStatus, "lvs/servo_status", status.append, 50)
    ros_node.create_subscription(StereoFeatures, "lvs/features", features.append, 50)
    ros_node.create_subscription(JointState, "joint_states", joints.append, 50)
    move = ros_node.create_publisher(PointStamped, "lvs/target_position", 10)

    def put_target(xyz):
        msg = PointStamped()
        msg.header.frame_id = "base_link"
        msg.point.x, msg.point.y, msg.point.z = map(float, xyz)
        move.publish(msg)

    def leg():
        names = list(joints[-1].name)
        return np.array([joints[-1].position[names.index(n)] for n in LEG_JOINTS])

    with Graph("sim", tmp_path / "logs", overrides) as graph:
        def state():
            return status[-1].state_name if status else None
        assert spin_until(ros_node, lambda: state() == "CONVERGED" or bool(graph.dead()), 90.0), \
            (state(), [graph.tail(p) for p in graph.procs])
        # the target jumps far out of the cameras' view
        away = target + np.array([0.0, 2.0, 0.0])
        assert spin_until(ros_node, lambda: put_target(away) or state() == "HALTED_FEATURE_LOST", 30.0)
        halted = status[-1]
        assert list(halted.command) == [0.0, 0.0, 0.0] and "target" in halted.detail
        spin_until(ros_node, lambda: put_target(away) or False, 0.5)
        q0 = leg()
        spin_until(ros_node, lambda: put_target(away) or False, 1.0)
        assert np.max(np.abs(leg() - q0)) < 1e-3       # the leg stays still
        assert state() == "HALTED_FEATURE_LOST"
        # it comes back somewhere else in view: the servo resumes and converges there
        back = sp(0.17, 100, 60)
        assert spin_until(ros_node, lambda: put_target(back) or state() in ("RUNNING", "CONVERGED"), 30.0), \
            (state(), status[-1].detail, [(list(f.tip_found), list(f.tip), list(f.tip_area)) for f in features[-3:]])
        assert spin_until(ros_node, lambda: put_target(back) or state() == "CONVERGED", 60.0), state()
        assert not graph.dead()
