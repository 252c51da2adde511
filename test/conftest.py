"""Shared fixtures: node processes started through the ros2 run contract, and a test node."""
from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from ros_helpers import executable

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("MPLBACKEND", "Agg")


def _param_arg(key, value) -> str:
    if isinstance(value, bool):
        value = "true" if value else "false"
    elif isinstance(value, (list, tuple)):
        value = "[" + ",".join(str(v) for v in value) + "]"
    return f"{key}:={value}"


class NodeProcess:
    def __init__(self, name: str, params: dict | None, params_file, log_dir: pathlib.Path, remaps):
        args = [str(executable(name)), "--ros-args"]
        if params_file:
            args += ["--params-file", str(params_file)]
        for k, v in (params or {}).items():
            args += ["-p", _param_arg(k, v)]
        for a, b in (remaps or {}).items():
            args += ["-r", f"{a}:={b}"]
        self.log_path = log_dir / f"{name}.log"
        self._log = open(self.log_path, "w")
        self.proc = subprocess.Popen(args, stdout=self._log, stderr=subprocess.STDOUT)

    def log(self) -> str:
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text()

    def stop(self, timeout: float = 10.0) -> int:
        """Ctrl-C, as a user stops a node; its exit status. Once, on a machine at load 7-13,
        a node did not leave rclpy's wait within 10 s of SIGINT: a second SIGINT is sent
        before SIGKILL (a node that only exits by SIGKILL still fails its test: -9)."""
        if self.proc.poll() is None:
            for attempt in range(2):
                self.proc.send_signal(signal.SIGINT)
                try:
                    self.proc.wait(timeout)
                    break
                except subprocess.TimeoutExpired:
                    continue
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()
        if not self._log.closed:
            self._log.close()
        return self.proc.returncode


@pytest.fixture
def launch_node(tmp_path, request):
    """launch_node('blob_tracker', params={...}) starts the installed executable."""
    procs: list[NodeProcess] = []

    def start(name, params=None, params_file=None, remaps=None):
        p = NodeProcess(name, params, params_file, tmp_path, remaps)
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
