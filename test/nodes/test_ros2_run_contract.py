"""`ros2 run lvs_ros <exe>` resolves <prefix of lvs_ros>/lib/lvs_ros/<exe> through the ament
index; every node executable must be there and start (join the ROS graph)."""
import os
import subprocess

import pytest
from ament_index_python.packages import get_package_prefix, get_package_share_directory

from ros_helpers import executable, spin_until

NODES = ["stereo_camera", "blob_tracker", "binocular_space", "lvs_controller", "hoap1_bridge"]


def test_package_is_in_the_ament_index_with_its_files():
    share = get_package_share_directory("lvs_ros")
    for rel in ("package.xml", "config/sim_graph.yaml", "config/hoap1_lvs_table.yaml",
                "urdf/hoap1.urdf", "urdf/paper.urdf", "launch/sim.launch.py"):
        assert os.path.exists(os.path.join(share, rel)), rel
    assert os.path.isdir(os.path.join(get_package_prefix("lvs_interfaces"), "share", "lvs_interfaces", "msg"))


@pytest.mark.parametrize("name", NODES)
def test_node_executable_starts_and_joins_the_graph(name, launch_node, ros_node):
    path = executable(name)
    assert path.is_file() and os.access(path, os.X_OK)
    proc = launch_node(name)
    seen = spin_until(ros_node, lambda: name in ros_node.get_node_names() or proc.proc.poll() is not None, 30.0)
    assert proc.proc.poll() is None, proc.log()
    assert seen and name in ros_node.get_node_names()
    assert proc.stop() == 0   # Ctrl-C is a clean exit


def test_executor_choice_single_threaded_runs_and_an_unknown_one_is_a_configuration_error(launch_node, ros_node):
    """events is the default (every other test runs it); rclpy.spin is the choice."""
    from lvs_ros.process import EXECUTORS
    assert EXECUTORS[0] == "events"
    proc = launch_node("blob_tracker", env={"LVS_EXECUTOR": "single_threaded"})
    seen = spin_until(ros_node, lambda: "blob_tracker" in ros_node.get_node_names() or not proc.running(), 30.0)
    assert seen and proc.proc.poll() is None, proc.log()
    assert proc.stop() == 0
    bad = launch_node("binocular_space", env={"LVS_EXECUTOR": "multi"})
    assert bad.proc.wait(60) == 1
    assert "LVS_EXECUTOR='multi': one of events, single_threaded" in bad.log()


def test_lvs_command_is_installed_and_answers():
    out = subprocess.run([str(executable("lvs")), "--help"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and "offline least-squares fits" in out.stdout
