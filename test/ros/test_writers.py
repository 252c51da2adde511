"""ros/writers.py: the one-writer rule (no ROS graph needed)."""
from lvs_ros.ros.writers import qualified, writer_conflict

TOPIC = "/lvs/joint_velocity_command"


def test_the_source_alone_is_no_conflict_and_no_writer_neither():
    assert writer_conflict(TOPIC, ["/lvs_controller"], "/lvs_controller") == ""
    assert writer_conflict(TOPIC, [], "/lvs_controller") == ""


def test_another_writer_or_a_second_one_is_named():
    assert writer_conflict(TOPIC, ["/lvs_controller", "/intruder"], "/lvs_controller") == \
        f"writer /intruder on {TOPIC} is not its source /lvs_controller"
    assert "second writer /lvs_controller" in writer_conflict(TOPIC, ["/lvs_controller"] * 2, "/lvs_controller")
    assert "is not its source" in writer_conflict(TOPIC, ["/teleop"], "/lvs_controller")


def test_any_source_and_not_single_allows_every_writer():
    assert writer_conflict(TOPIC, ["/a", "/b"], None, single=False) == ""
    assert "second writer /b" in writer_conflict("/joint_states", ["/a", "/b"], None)


def test_qualified_names():
    assert qualified("lvs_controller") == "/lvs_controller" and qualified("/ns/x") == "/ns/x"
