"""The tracker's confidence over the topics: StereoFeatures with a coarse target (a ring found by
its outline, confidence 0.5) into binocular_space -> lvs_controller, the tip's image points on
the target's: the controller never reports CONVERGED and its ServoStatus says why; the same
features with confidence 1 converge; a confidence that is not a number halts at the door."""
import math

from nodes.test_binocular_space import publish_inputs
from ros_helpers import spin_until

POINT = [169.5, 149.5, 129.5, 139.5]      # (u_L, u_R, v_L, v_R) [px]
PERIOD_NS = 33_333_333                      # the inputs' frame period [ns]
COARSE = "not converged: target confidence 0.50 (below 1): coarse: ring outline"


def features(target_confidence, detail=""):
    from lvs_interfaces.msg import StereoFeatures
    near = [POINT[0] + 0.1, POINT[1] + 0.1, POINT[2], POINT[3]]     # 0.1 px: under the threshold
    return StereoFeatures(tip=POINT, tip_found=[True, True], tip_area=[30.0, 30.0], tip_confidence=[1.0, 1.0],
                          target=near, target_found=[True, True], target_area=[90.0, 90.0],
                          target_confidence=[target_confidence] * 2, target_detail=detail)


def test_a_coarse_target_never_ends_the_run_converged(ros_node, launch_node):
    from lvs_interfaces.msg import ServoStatus
    statuses = []
    ros_node.create_subscription(ServoStatus, "lvs/servo_status", statuses.append, 50)
    procs = [launch_node("binocular_space"), launch_node("lvs_controller")]

    f = features(0.5, "coarse: ring outline")
    publish = publish_inputs(ros_node, f)     # one writer of each topic; f is what it publishes
    last = {"ns": -PERIOD_NS}

    def tick():
        # a camera's pace by this node's clock: a burst of stamps a millisecond apart would make
        # the controller's period (the median stamp interval), and so its stale limit, tiny
        now = ros_node.get_clock().now().nanoseconds
        if now - last["ns"] >= PERIOD_NS:
            last["ns"] = now
            publish()

    def drive(confidence, detail, until, timeout=60.0):
        f.target_confidence, f.target_detail = [confidence] * 2, detail
        statuses.clear()
        assert spin_until(ros_node, lambda: (tick() or True) and until(), timeout, step=0.01), \
            "\n".join(p.log() for p in procs)

    # 40 frames (1.3 s of input time, over 4 x converge_hold) under the threshold on a coarse target
    drive(0.5, "coarse: ring outline", lambda: sum(s.detail == COARSE for s in statuses) >= 40)
    assert "CONVERGED" not in {s.state_name for s in statuses}, {(s.state_name, s.detail) for s in statuses}
    coarse = [s for s in statuses if s.detail == COARSE]
    assert {s.state_name for s in coarse} == {"RUNNING"} and all(s.error_norm < 0.003 for s in coarse)
    # sure: converged, with no reason
    drive(1.0, "", lambda: any(s.state_name == "CONVERGED" for s in statuses))
    assert [s.detail for s in statuses if s.state_name == "CONVERGED"][0] == ""
    # NaN: refused by binocular_space (its points published invalid): a halt with the reason
    drive(math.nan, "", lambda: any(s.state_name.startswith("HALTED") for s in statuses))
    halt = next(s for s in statuses if s.state_name.startswith("HALTED"))
    assert halt.state_name == "HALTED_FEATURE_LOST" and list(halt.command) == [0.0, 0.0, 0.0]
