"""Shared fixtures: node processes started through the ros2 run contract, and a test node."""
from __future__ import annotations

import os
import pathlib
import sys
import time

import pytest

from lvs_ros.process import Process, dds_environment, node_command

ROOT = pathlib.Path(__file__).resolve().parents[1]

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
# The shipped Fast DDS profile (config/fastdds_single_host.xml) for the test's own nodes too,
# as every node process gets it (lvs_ros.process), unless the caller chose a profile.
os.environ.update(dds_environment(os.environ))
os.environ.setdefault("MPLBACKEND", "Agg")


class NodeProcess(Process):
    """An installed node started as `ros2 run lvs_ros <name> --ros-args ...` would start it,
    its log in log_dir/<name>.log; stop() is lvs_ros.process's (SIGINT, a second SIGINT,
    SIGKILL: a node that only exits by SIGKILL still fails its test, -9)."""

    def __init__(self, name: str, params: dict | None, params_file, log_dir: pathlib.Path, remaps,
                 env: dict | None = None):
        super().__init__(name, node_command(name, params_file, params, remaps), log_dir / f"{name}.log",
                         env=env)


@pytest.fixture
def launch_node(tmp_path, request):
    """launch_node('blob_tracker', params={...}) starts the installed executable (env: variables
    added to its environment)."""
    procs: list[NodeProcess] = []

    def start(name, params=None, params_file=None, remaps=None, env=None):
        p = NodeProcess(name, params, params_file, tmp_path, remaps, env)
        procs.append(p)
        return p

    yield start
    failed = request.node.rep_call.failed if hasattr(request.node, "rep_call") else False
    for p in procs:
        p.stop()
        if failed:
            sys.stderr.write(f"----- log of {p.log_path.name} -----\n{p.log()}\n")


@pytest.hookimpl(tryfirst=True, hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    setattr(item, "rep_" + rep.when, rep)


@pytest.fixture
def ros_node():
    """An rclpy node of the test's own in a fresh context; spin it with spin_until()."""
    import rclpy
    from rclpy.context import Context
    ctx = Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node(f"test_{os.getpid()}_{time.monotonic_ns()}", context=ctx)
    from rclpy.executors import SingleThreadedExecutor
    node.executor_ = SingleThreadedExecutor(context=ctx)
    node.executor_.add_node(node)
    yield node
    node.executor_.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=ctx)
