"""Each custom message crosses a process boundary intact (publisher in a child process)."""
import math
import subprocess
import sys
import textwrap

import pytest

from ros_helpers import spin_until

PUBLISHER = textwrap.dedent("""
    import sys, time, rclpy
    from lvs_interfaces.msg import StereoFeatures, BinocularState, ServoStatus
    rclpy.init()
    node = rclpy.create_node("msg_publisher")
    msgs = {
        "StereoFeatures": StereoFeatures(tip=[1.5, 2.5, 3.5, 4.5], tip_found=[True, False],
                                         tip_area=[10.0, 0.0], target=[5.0, 6.0, 7.0, 8.0],
                                         target_found=[True, True], target_area=[20.0, 21.0]),
        "BinocularState": BinocularState(tip=[0.1, 0.2, 0.3], tip_valid=True, target=[0.4, 0.5, 0.6],
                                         target_valid=False, camera_angles=[0.01, -0.01, 0.9],
                                         tip_confidence=0.5, target_detail="coarse: ring outline"),
        "ServoStatus": ServoStatus(state=ServoStatus.HALTED_STALE_INPUT, state_name="HALTED_STALE_INPUT",
                                   error=[0.1, -0.2, 0.3], error_norm=0.374, gain=5.0, j3=0.5,
                                   command=[0.0, 0.0, 0.0], detail="stale"),
    }
    pubs = {k: node.create_publisher(type(m), "roundtrip/" + k, 10) for k, m in msgs.items()}
    for k, m in msgs.items():
        m.header.frame_id = k
        m.header.stamp.sec = 42
    end = time.time() + 30
    while time.time() < end:
        for k, m in msgs.items():
            pubs[k].publish(m)
        rclpy.spin_once(node, timeout_sec=0.05)
""")


def test_custom_messages_round_trip_between_processes(ros_node):
    from lvs_interfaces.msg import BinocularState, ServoStatus, StereoFeatures
    got = {}
    for cls in (StereoFeatures, BinocularState, ServoStatus):
        name = cls.__name__
        ros_node.create_subscription(cls, "roundtrip/" + name, lambda m, n=name: got.setdefault(n, m), 10)
    proc = subprocess.Popen([sys.executable, "-c", PUBLISHER])
    try:
        assert spin_until(ros_node, lambda: len(got) == 3, timeout=20.0), f"received only {list(got)}"
    finally:
        proc.terminate()
        proc.wait(10)
    f, b, s = got["StereoFeatures"], got["BinocularState"], got["ServoStatus"]
    assert f.header.frame_id == "StereoFeatures" and f.header.stamp.sec == 42
    assert list(f.tip) == [1.5, 2.5, 3.5, 4.5] and list(f.tip_found) == [True, False]
    assert list(f.target_area) == [20.0, 21.0]
    assert list(b.tip) == pytest.approx([0.1, 0.2, 0.3]) and b.tip_valid and not b.target_valid
    assert list(b.camera_angles) == pytest.approx([0.01, -0.01, 0.9])
    assert b.tip_confidence == 0.5 and b.target_confidence == 0.0 and b.target_detail == "coarse: ring outline"
    assert s.state == ServoStatus.HALTED_STALE_INPUT and s.state_name == "HALTED_STALE_INPUT"
    assert s.error_norm == pytest.approx(0.374) and s.detail == "stale" and math.isfinite(s.j3)
