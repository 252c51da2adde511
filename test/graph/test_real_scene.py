"""The simulated graph in front of a photograph with blob_tracker's robust stereo tracker
(lockstep simulated time): a photo-background demo converges, a decoy that cannot be told from
the tip marker halts the servo with the tracker's reason, the tip prior (joint_states, the URDF,
CameraInfo) tells a decoy ball from the marker where it lies outside the prior's radius, a
decoy ring put beside the target mid-run is never followed, and with blob_tracker's default
(wider) colour ranges no run ends converged off the target."""
import json
import math

import numpy as np
import pytest
import subprocess

from lvs_ros.launcher import Graph
from ros_helpers import executable, spin_until

# colour ranges about the simulation's pure marker and target colours (docs/tracking.md,
# "Real scenes"): blob_tracker's defaults take much of a photo's orange and brown as well
TIGHT = {"tip_hsv_low": [21, 190, 100], "tip_hsv_high": [33, 255, 255],
         "target_hsv_low": [176, 200, 80], "target_hsv_high": [4, 255, 255]}
ROBUST = {"robust": True, **TIGHT}
PRIOR_PX = 25.0     # tip_prior_radius: the decoy ball below lies some 30 px from the marker


# The tests whose scenes were laid out in pixels at 320 x 240 run there, with the real_scene
# layer's pixel sizes as they are at that width (the layer renders a dressed scene at 640 x 480)
AT_320 = {"stereo_camera": {"width": 320, "height": 240},
          "blob_tracker": {"row_tolerance": 4.0, "min_separation": 20.0, "tip_prior_radius": 25.0,
                           "target_max_jump": 30.0}}


def at_320(overrides: dict) -> dict:
    """overrides over AT_320, node by node."""
    return {node: {**AT_320.get(node, {}), **overrides.get(node, {})} for node in {*AT_320, *overrides}}


def tip_error(model, joints, target) -> float:
    """|tip - target| [m] at the leg angles of the last joint state (the encoders: no offsets here)."""
    from lvs_ros.core.kinematics import LEG_JOINTS, REDUNDANT_JOINT
    names = list(joints[-1].name)
    leg = np.array([joints[-1].position[names.index(j)] for j in (*LEG_JOINTS, REDUNDANT_JOINT)])
    return float(np.linalg.norm(model.tip_position(leg[:3], leg[3]) - target))


def decoy_ball_graph(tmp_path, blob_tracker):
    """The j3 = 30 deg run with a yellow ball of the marker's size 4 cm to the marker's side as
    the left eye sees it (the same rows in both eyes, the same size, the same colour), in front
    of the cat: (model, target, Graph overrides)."""
    model, j3, start, target, fixate, side = run_geometry()
    decoy = (model.tip_position(start, j3) + 0.04 * side).tolist()
    distractors = tmp_path / "decoy.yaml"
    distractors.write_text(f"- {{shape: sphere, rgba: [1.0, 0.9, 0.0, 1.0], size: 0.018, xyz: {decoy}}}\n")
    return model, target, {
        "hoap1_bridge": {"pybullet.start_positions": [*map(float, start), j3], "pybullet.fixate_point": fixate.tolist()},
        "stereo_camera": {"pybullet.target_xyz": target.tolist(), "pybullet.background": "skimage:chelsea",
                          "pybullet.distractors": str(distractors)},
        "blob_tracker": blob_tracker}


def run_geometry():
    """The j3 = 30 deg default run's (model, j3, start joints, target, fixation point, the
    left eye's image-right direction in base_link): where decoys at the same rows go."""
    from lvs_ros.core.kinematics import LegEyeModel
    from lvs_ros.core.urdf_model import load_robot
    from lvs_ros.experiments.scenarios import default_runs
    model = LegEyeModel(load_robot("hoap1"))
    run = default_runs(model)[1]
    j3, start, target = run.j3, np.array(run.start), np.array(run.target_xyz)
    fixate = run.fixation_point(model)
    q = model.camera_angles(*model.fixation_angles(fixate))
    return model, j3, start, target, fixate, model.camera_pose("left", q)[:3, 0]


def test_photo_background_demo_converges_with_the_robust_tracker(tmp_path):
    summary = tmp_path / "summary.json"
    params = [a for k, v in ROBUST.items() for a in ("-p", f"blob_tracker.{k}:={json.dumps(v)}")]
    out = subprocess.run([str(executable("lvs")), "demo", "--no-progress", "--background", "skimage:chelsea",
                          "--summary", str(summary), "--log-dir", str(tmp_path / "logs"),
                          "--plot", str(tmp_path / "t.png"), "--seconds", "10", *params],
                         capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stdout + out.stderr
    for r in json.loads(summary.read_text())["runs"]:
        assert r["final_state"] == "CONVERGED" and r["final_error_px"] < 0.5, r
        assert r["final_error_mm"] < 1.5 and r["time_to_converge_s"] <= 3.0, r


@pytest.mark.parametrize("prior_px", [0.0, 60.0], ids=["no prior", "a prior wider than the gap"])
def test_a_decoy_beside_the_marker_halts_the_servo_with_the_reason(tmp_path, ros_node, prior_px):
    """The marker cannot be told from the decoy: without the tip prior, or with one whose
    radius takes in both balls. The servo never starts toward either."""
    from lvs_interfaces.msg import ServoStatus
    _, _, overrides = decoy_ball_graph(tmp_path, {**ROBUST, "tip_prior_radius": prior_px})
    overrides = at_320(overrides)
    status = []
    ros_node.create_subscription(ServoStatus, "lvs/servo_status", status.append, 50)
    with Graph("sim", tmp_path / "logs", overrides) as graph:
        assert spin_until(ros_node, lambda: len(status) >= 30 or bool(graph.dead()), 90.0), \
            [graph.tail(p) for p in graph.procs]
        seen = sorted({(s.state_name, s.detail) for s in status})
        # from the first frame on: halted, the tip ambiguous, never a step toward either ball
        assert {s.state_name for s in status} <= {"WAITING", "HALTED_FEATURE_LOST"}, seen
        halted = status[-1]
        assert list(halted.command) == [0.0, 0.0, 0.0]
        assert halted.detail.startswith("tip lost: ambiguous: 2 spheres"), seen
        # it stays halted: it never picks one of the two
        spin_until(ros_node, lambda: False, 3.0)
        assert {s.state_name for s in status[-20:]} == {"HALTED_FEATURE_LOST"}, [s.detail for s in status[-20:]]
        assert not graph.dead(), [graph.tail(p) for p in graph.dead()]


def test_the_tip_prior_tells_the_decoy_ball_from_the_marker_and_the_servo_converges(tmp_path, ros_node):
    """The same scene with tip_prior_radius 25 px: the decoy, some 30 px from where the joint
    angles and the URDF put the marker, is not the marker; the servo converges on the true
    target, and every frame had its prior (no 'no tip prior' reason)."""
    from lvs_interfaces.msg import ServoStatus, StereoFeatures
    from sensor_msgs.msg import JointState
    model, target, overrides = decoy_ball_graph(tmp_path, {**ROBUST, "tip_prior_radius": PRIOR_PX})
    overrides = at_320(overrides)
    status, joints, features = [], [], []
    ros_node.create_subscription(ServoStatus, "lvs/servo_status", status.append, 50)
    ros_node.create_subscription(JointState, "joint_states", joints.append, 50)
    ros_node.create_subscription(StereoFeatures, "lvs/features", features.append, 50)
    with Graph("sim", tmp_path / "logs", overrides) as graph:
        assert spin_until(ros_node, lambda: any(s.state_name == "CONVERGED" for s in status) or bool(graph.dead()),
                          120.0), sorted({(s.state_name, s.detail) for s in status})
        spin_until(ros_node, lambda: False, 1.0)
        # halted only while blob_tracker had no prior yet (no CameraInfo or joint state at start-up)
        seen = sorted({(s.state_name, s.detail) for s in status})
        first_run = next(i for i, s in enumerate(status) if s.state_name == "RUNNING")
        # before it first ran, a writer of the previous test's graph may linger in DDS (a node
        # stopped by SIGKILL leaves when its lease ends: docs/reliability.md): a held leg, named
        early = [s for s in status[:first_run] if s.state_name == "HALTED_COMMAND_CONFLICT"]
        assert all("second writer" in s.detail for s in early), seen
        status = [s for s in status[:first_run] if s.state_name != "HALTED_COMMAND_CONFLICT"] + status[first_run:]
        assert {s.state_name for s in status} <= {"WAITING", "HALTED_FEATURE_LOST", "RUNNING", "CONVERGED"}, seen
        assert all("ambiguous" in s.detail and "no tip prior" in s.detail
                   for s in status if s.state_name == "HALTED_FEATURE_LOST"), seen
        assert tip_error(model, joints, target) < 3e-3
        running = [f for f in features if f.tip_found[0]]
        assert running and not [f.tip_detail for f in running if "no tip prior" in f.tip_detail]
        assert not graph.dead(), [graph.tail(p) for p in graph.dead()]


def test_a_decoy_ring_put_beside_the_target_mid_run_is_never_followed(tmp_path, ros_node):
    """As soon as the servo runs, a red bead ring of the target's size appears beside the
    target (on the side away from the tip's path, at its rows in both eyes, some 3 cm between
    the rings' beads), the tip prior on. The target is tracked in its window, the decoy about
    80 px away: the servo keeps the true target and converges on it (within 3 mm), never
    halting and never following the decoy."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from lvs_interfaces.msg import ServoStatus
    from sensor_msgs.msg import JointState
    model, j3, start, target, fixate, side = run_geometry()
    decoy = tmp_path / "ring.yaml"
    decoy.write_text(f"- {{shape: ring, rgba: [1.0, 0.0, 0.0, 1.0], size: 0.036, "
                     f"xyz: {(target - 0.12 * side).tolist()}}}\n")
    overrides = {"hoap1_bridge": {"pybullet.start_positions": [*map(float, start), j3],
                                  "pybullet.fixate_point": fixate.tolist()},
                 "stereo_camera": {"pybullet.target_xyz": target.tolist(), "pybullet.background": "skimage:chelsea"},
                 "blob_tracker": {**ROBUST, "tip_prior_radius": PRIOR_PX}}
    overrides = at_320(overrides)
    status, joints = [], []
    ros_node.create_subscription(ServoStatus, "lvs/servo_status", status.append, 50)
    ros_node.create_subscription(JointState, "joint_states", joints.append, 50)
    with Graph("sim", tmp_path / "logs", overrides) as graph:
        client = ros_node.create_client(SetParameters, "/stereo_camera/set_parameters")
        assert client.wait_for_service(timeout_sec=60.0)
        assert spin_until(ros_node, lambda: any(s.state_name == "RUNNING" for s in status) or bool(graph.dead()),
                          90.0), [(s.state_name, s.detail) for s in status[-3:]]
        value = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=str(decoy))
        future = client.call_async(SetParameters.Request(parameters=[Parameter(name="pybullet.distractors",
                                                                               value=value)]))
        assert spin_until(ros_node, future.done, 20.0) and future.result().results[0].successful
        n = len(status)
        assert spin_until(ros_node, lambda: any(s.state_name == "CONVERGED" for s in status[n:]), 90.0), \
            sorted({(s.state_name, s.detail) for s in status[n:]})
        spin_until(ros_node, lambda: False, 2.0)
        after = [(s.state_name, s.detail) for s in status[n:]]
        # the decoy came mid-run (the servo was still running with it in view), then: converged
        assert after[0] == ("RUNNING", "") and {a for a, _ in after} == {"RUNNING", "CONVERGED"}, sorted(set(after))
        assert status[-1].state_name == "CONVERGED"
        assert tip_error(model, joints, target) < 3e-3, tip_error(model, joints, target)
        assert not graph.dead(), [graph.tail(p) for p in graph.dead()]


def test_the_robust_tracker_with_the_default_ranges_never_converges_off_the_target(tmp_path):
    """blob_tracker's default (wider) colour ranges take some of the cat's fur with the ring's
    beads: the demo's j3 = 30 deg run once converged 20.8 mm from the target. Each run must
    converge on the target (< 3 mm) or halt with a reason. (A photo brings the graph's
    real_scene settings: their ranges, prior and jump rule are set back to the node's defaults.)"""
    from lvs_ros.ros.schemas import SCHEMAS
    defaults = [arg for name in ("tip_hsv_low", "tip_hsv_high", "target_hsv_low", "target_hsv_high",
                                 "tip_prior_radius", "target_max_jump")
                for arg in ("-p", f"blob_tracker.{name}:={json.dumps(_list(SCHEMAS['blob_tracker'][name].default))}")]
    summary = tmp_path / "summary.json"
    out = subprocess.run([str(executable("lvs")), "demo", "--no-progress", "--background", "skimage:chelsea",
                          "--summary", str(summary), "--log-dir", str(tmp_path / "logs"),
                          "--plot", str(tmp_path / "t.png"), "--seconds", "10", "-p", "blob_tracker.robust:=true",
                          *defaults],
                         capture_output=True, text=True, timeout=900)
    runs = json.loads(summary.read_text())["runs"]
    assert len(runs) == 3, out.stdout + out.stderr
    for r in runs:
        assert r["final_state"] == "CONVERGED" or r["final_state"].startswith("HALTED"), r
        if r["final_state"] == "CONVERGED":
            assert r["final_error_mm"] < 3.0, r


def _list(value):
    return list(value) if isinstance(value, tuple) else value


def tip_truth(model, joint_state):
    """The tip marker's true image centre (u, v) [px] in each eye (left, right) at a joint state,
    through stereo_camera's default pinhole (320 x 240, vertical_fov 1 rad; no distortion)."""
    from lvs_ros.core.camera import Intrinsics
    from lvs_ros.sim.scene import sphere_image_centre
    from lvs_ros.core import tip_prior
    q = dict(zip(joint_state.name, joint_state.position))
    K = Intrinsics.from_vertical_fov(320, 240, 1.0)
    tip = model.leg.forward(q)[:3, 3]
    return [sphere_image_centre(model.camera_pose(s, q), K, tip, tip_prior.marker_radius(model)) for s in ("left", "right")]


def test_a_marker_cut_by_a_red_ring_behind_it_is_tracked_with_the_prior_at_its_centre(tmp_path, ros_node):
    """The j3 = 0 deg run's start with a red bead ring of the target's size 2.5 cm behind the
    marker, its beads along the marker's rim in both eyes, through the `realistic` camera
    effects: the blur turns the yellow beside the red orange, and the marker's blob fails the
    sphere's shape tests (18 of 20 noisy frames offline). With the tip prior it is the cut
    disc of the marker's image size there: found in every frame that has a prior, at its
    circle's centre within 1 px of the sphere's true image centre in both eyes."""
    from lvs_interfaces.msg import StereoFeatures
    from sensor_msgs.msg import JointState
    from lvs_ros.core import stereo_tracking
    from lvs_ros.core.kinematics import LegEyeModel
    from lvs_ros.core.urdf_model import load_robot
    from lvs_ros.experiments.scenarios import default_runs
    model = LegEyeModel(load_robot("hoap1"))
    run = default_runs(model)[0]
    start, target = np.array(run.start), np.array(run.target_xyz)
    fixate = run.fixation_point(model)
    q = {**model.leg_angles(start, run.j3), **model.camera_angles(*model.fixation_angles(fixate))}
    tip = model.tip_position(start, run.j3)
    eyes = 0.5 * (model.camera_pose("left", q)[:3, 3] + model.camera_pose("right", q)[:3, 3])
    # behind the marker, its centre 3.6 cm above it as the right eye sees it (one ring radius)
    ring = tip - 0.025 * (eyes - tip) / np.linalg.norm(eyes - tip) - 0.036 * model.camera_pose("right", q)[:3, 1]
    distractors = tmp_path / "ring.yaml"
    distractors.write_text(f"- {{shape: ring, rgba: [1.0, 0.0, 0.0, 1.0], size: 0.036, xyz: {np.round(ring, 4).tolist()}}}\n")
    overrides = {"hoap1_bridge": {"pybullet.start_positions": [*map(float, start), run.j3],
                                  "pybullet.fixate_point": fixate.tolist()},
                 "stereo_camera": {"pybullet.target_xyz": target.tolist(), "pybullet.background": "skimage:chelsea",
                                   "pybullet.camera_effects": "realistic", "pybullet.distractors": str(distractors)},
                 "blob_tracker": {**ROBUST, "tip_prior_radius": PRIOR_PX}}
    overrides = at_320(overrides)
    features, joints = [], []
    ros_node.create_subscription(StereoFeatures, "lvs/features", features.append, 50)
    ros_node.create_subscription(JointState, "joint_states", joints.append, 50)
    with Graph("sim", tmp_path / "logs", overrides) as graph:
        with_prior = lambda: [f for f in features if "no tip prior" not in f.tip_detail]  # noqa: E731
        assert spin_until(ros_node, lambda: len(with_prior()) >= 30 or bool(graph.dead()), 120.0), \
            [graph.tail(p) for p in graph.procs]
        assert not graph.dead(), [graph.tail(p) for p in graph.dead()]
    frames = with_prior()
    stamps = [j.header.stamp.sec + j.header.stamp.nanosec * 1e-9 for j in joints]
    # every frame with a prior: the tip found; the cut test is what found it in some of them
    assert all(f.tip_found[0] and f.tip_found[1] for f in frames), sorted({f.tip_detail for f in frames})
    assert sum(f.tip_detail.startswith(stereo_tracking.CUT_DETAIL) for f in frames) >= 3, \
        sorted({f.tip_detail for f in frames})
    errors = []
    for f in frames:
        t = f.header.stamp.sec + f.header.stamp.nanosec * 1e-9
        before = [k for k, s in enumerate(stamps) if s <= t + 1e-9]
        if not before or t - stamps[before[-1]] > 0.04:
            continue        # no joint state of the frame's step received: not scored
        truth = tip_truth(model, joints[before[-1]])
        errors.append(max(math.hypot(f.tip[0] - truth[0][0], f.tip[2] - truth[0][1]),
                          math.hypot(f.tip[1] - truth[1][0], f.tip[3] - truth[1][1])))
    assert len(errors) >= 10 and max(errors) < 1.0, errors


def test_a_target_that_vanishes_beside_a_decoy_ring_halts_the_servo_which_never_follows_the_decoy(tmp_path, ros_node):
    """target_max_jump 30 px: as soon as the servo runs a red bead ring of the target's size
    appears 12 cm beside the target, then the true target is taken out of view. The decoy is
    then the one ring in view, found from scratch some 80 px from the target's last confident
    position: not taken. The servo halts "target lost: a ring N px from the target's last
    position" and the tip does not move toward the decoy. ~/reset_tracking (a target moved on
    purpose) then lets the tracker take the decoy as the target."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from std_srvs.srv import Trigger
    from lvs_interfaces.msg import ServoStatus
    from geometry_msgs.msg import PointStamped
    model, j3, start, target, fixate, side = run_geometry()
    decoy_xyz = target - 0.12 * side
    decoy = tmp_path / "ring.yaml"
    decoy.write_text(f"- {{shape: ring, rgba: [1.0, 0.0, 0.0, 1.0], size: 0.036, xyz: {decoy_xyz.tolist()}}}\n")
    overrides = {"hoap1_bridge": {"pybullet.start_positions": [*map(float, start), j3],
                                  "pybullet.fixate_point": fixate.tolist()},
                 "stereo_camera": {"pybullet.target_xyz": target.tolist(), "pybullet.background": "skimage:chelsea"},
                 # the jump rule alone: the decoy lies 3.8 cm beyond the leg's reach, which the
                 # photo's real_scene layer would refuse too, even after the reset
                 "blob_tracker": {**ROBUST, "tip_prior_radius": PRIOR_PX, "target_max_jump": 30.0,
                                  "target_reach_margin": 0.0}}
    overrides = at_320(overrides)
    status, tips, marks = [], [], []     # marks: how many true tips had come with each status
    ros_node.create_subscription(ServoStatus, "lvs/servo_status", lambda m: (status.append(m), marks.append(len(tips))), 50)
    ros_node.create_subscription(PointStamped, "lvs/sim/tip_position", tips.append, 50)
    with Graph("sim", tmp_path / "logs", overrides) as graph:
        client = ros_node.create_client(SetParameters, "/stereo_camera/set_parameters")
        reset = ros_node.create_client(Trigger, "/blob_tracker/reset_tracking")
        assert client.wait_for_service(timeout_sec=60.0) and reset.wait_for_service(timeout_sec=60.0)

        def set_camera(name, value):
            future = client.call_async(SetParameters.Request(parameters=[Parameter(name=name, value=value)]))
            assert spin_until(ros_node, future.done, 20.0) and future.result().results[0].successful
        assert spin_until(ros_node, lambda: any(s.state_name == "RUNNING" for s in status) or bool(graph.dead()),
                          90.0), [(s.state_name, s.detail) for s in status[-3:]]
        set_camera("pybullet.distractors", ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=str(decoy)))
        # the true target out of every view (behind the head)
        set_camera("pybullet.target_xyz", ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY,
                                                         double_array_value=[-0.5, 0.0, 0.5]))
        n = len(status)
        assert spin_until(ros_node, lambda: sum(s.state_name == "HALTED_FEATURE_LOST" for s in status[n:]) >= 20, 90.0), \
            sorted({(s.state_name, s.detail) for s in status[n:]})
        spin_until(ros_node, lambda: False, 2.0)
        halted = [s for s in status[n:] if s.state_name == "HALTED_FEATURE_LOST"]
        first = status.index(halted[0])
        after = status[first:]
        # from the first halt on: halted, the reason the jump, never a step
        assert {s.state_name for s in after} == {"HALTED_FEATURE_LOST"}, sorted({(s.state_name, s.detail) for s in after})
        assert all("target lost: a ring" in s.detail and "px from the target's last position" in s.detail
                   for s in after[5:]), sorted({s.detail for s in after})
        assert all(list(s.command) == [0.0, 0.0, 0.0] for s in after)
        # the tip stood still from the first halt on: not one step toward the decoy
        distance = [float(np.linalg.norm(np.array([p.point.x, p.point.y, p.point.z]) - decoy_xyz)) for p in tips]
        held = distance[max(marks[first] - 1, 0):]
        assert len(held) >= 10 and max(held) - min(held) < 1e-3, (min(held), max(held))
        # a target moved on purpose: the user says so, the decoy is the target now
        future = reset.call_async(Trigger.Request())
        assert spin_until(ros_node, future.done, 20.0) and future.result().success
        m = len(status)
        assert spin_until(ros_node, lambda: any(s.state_name == "RUNNING" for s in status[m:]), 60.0), \
            sorted({(s.state_name, s.detail) for s in status[m:]})
        assert not graph.dead(), [graph.tail(p) for p in graph.dead()]
