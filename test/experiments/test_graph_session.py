"""lvs_ros.experiments.graph_session without a graph: the message of a refused set_parameters."""
from lvs_ros.experiments.graph_session import refusal

UNDECLARED = "Invalid access to undeclared parameter(s): ['target_xyz']"   # rclpy's reason


def test_an_old_un_namespaced_name_is_refused_naming_the_new_one():
    text = refusal("stereo_camera", "target_xyz", UNDECLARED)
    assert text.startswith(f"target_xyz: {UNDECLARED} (unknown parameter 'target_xyz'")
    assert "nearest declared name: 'pybullet.target_xyz'" in text


def test_a_declared_name_keeps_the_nodes_reason():
    assert refusal("hoap1_bridge", "pybullet.start_positions", "has 3 elements, needs 4") == \
        "pybullet.start_positions: has 3 elements, needs 4"
    assert refusal("some_other_node", "x", "why") == "x: why"
