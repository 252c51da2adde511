"""One way to run an lvs_ros program as a child process: the executable `ros2 run` would find,
its `--ros-args`, a process group of its own with its output in a log file, and a stop that
is Ctrl-C first (SIGINT), a second SIGINT for a process still in rclpy's wait, then SIGKILL;
the exit status is kept. No rclpy import (the launcher and the tests use it without a node).

Used by the launcher (every node of a graph), the demo's bag recorder, the bench and the
tests' node fixture."""
from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import time
from typing import Callable, Iterable, Sequence

# The rclpy executor of a node (ros.common.spin), chosen by this environment variable, one
# of EXECUTORS (unset or empty: the first). "events", the default (docs/bench.md
# section 10), is rclpy's experimental EventsExecutor (C++ dispatch: about half
# the CPU per callback of the Python executor); "single_threaded" is rclpy.spin.
# `lvs launch --executor` sets it for every node of a graph.
EXECUTOR_ENV = "LVS_EXECUTOR"
EXECUTORS = ("events", "single_threaded")

# The Fast DDS XML profile every node process gets (config/, docs/bench.md "The shipped Fast DDS
# profile"): fastdds_single_host.xml (shared memory with a segment that holds a 640x480 stereo
# pair, UDP on 127.0.0.1 only) when discovery stays on this host, fastdds_multihost.xml (UDP
# only, no address of its own) when ROS_AUTOMATIC_DISCOVERY_RANGE is not LOCALHOST or
# ROS_STATIC_PEERS names other hosts. A FASTRTPS_DEFAULT_PROFILES_FILE the user set, even to the
# empty string (Fast DDS's own defaults), is left alone. Fast DDS 2.14 (Jazzy's) reads only this
# variable (FASTDDS_DEFAULT_PROFILES_FILE is Fast DDS 3's name, not read here, so not set).
# scripts/ros_env.sh makes the same choice for the shell.
PROFILES_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"
SINGLE_HOST_PROFILE = "fastdds_single_host.xml"
MULTIHOST_PROFILE = "fastdds_multihost.xml"


def fastdds_profile(name: str) -> pathlib.Path | None:
    """config/<name> of the installed package (share/lvs_ros/config), else of the source tree
    this module lives in; None if neither has it."""
    from .core.urdf_model import share_dir
    for config in (share_dir() / "config", pathlib.Path(__file__).resolve().parents[1] / "config"):
        if (config / name).is_file():
            return config / name
    return None


def dds_environment(environ: dict) -> dict[str, str]:
    """The variables to add to `environ` (a process environment) for the shipped Fast DDS
    profile: {} if the user chose one (PROFILES_ENV present) or the file is missing."""
    if PROFILES_ENV in environ:
        return {}
    local = environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST") == "LOCALHOST" and \
        not environ.get("ROS_STATIC_PEERS", "").strip(" ;")
    path = fastdds_profile(SINGLE_HOST_PROFILE if local else MULTIHOST_PROFILE)
    if path is None:
        return {}
    return {PROFILES_ENV: str(path)}


def executable(name: str) -> pathlib.Path:
    """<prefix of lvs_ros>/lib/lvs_ros/<name>: where `ros2 run lvs_ros <name>` looks."""
    from ament_index_python.packages import get_package_prefix
    return pathlib.Path(get_package_prefix("lvs_ros")) / "lib" / "lvs_ros" / name


def package_root() -> str:
    """The directory holding the lvs_ros this process imported (install space or source tree)."""
    import lvs_ros
    return str(pathlib.Path(lvs_ros.__file__).resolve().parents[1])


def param_value(value) -> str:
    """A parameter value in the YAML syntax that `--ros-args -p name:=value` parses: booleans
    as true/false (also inside lists), floats as Python's shortest exact repr (numpy floats
    too), lists as [a,b,...]."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(param_value(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(float(value))
    return str(value)


def flat_params(params: dict | None, prefix: str = "") -> dict:
    """{dotted ROS name: value} of parameters given by dotted names, nested mappings or both,
    as a parameter file nests them under ros__parameters: {"pybullet": {"clock": "realtime"}}
    and {"pybullet.clock": "realtime"} both give {"pybullet.clock": "realtime"}. Later keys win
    (a nested and a dotted spelling of one name: the last)."""
    out: dict = {}
    for key, value in (params or {}).items():
        if isinstance(value, dict):
            out.update(flat_params(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def merge_params(*layers: dict | None) -> dict:
    """The layers' flat_params, each later one over the earlier ones."""
    out: dict = {}
    for layer in layers:
        out.update(flat_params(layer))
    return out


SCENE_PARAMETERS = ("pybullet.background", "pybullet.distractors", "pybullet.camera_effects")


def dressed_scene(stereo_camera: dict | None) -> bool:
    """Whether stereo_camera's parameters (dotted or nested) put anything besides the robot and
    the target in view: a photo wall, decoys or camera effects (docs/scenes.md). A graph's
    `real_scene` overrides apply then (config/sim_graph.yaml)."""
    params = flat_params(stereo_camera)
    return any(str(params.get(name, "")).strip().lower() not in ("", "none", "white")
               for name in SCENE_PARAMETERS)


def graph_layers(graph: dict, overrides: dict[str, dict] | None = None, realtime: bool = False,
                 gaze: bool = False) -> tuple[list[dict], dict[str, dict]]:
    """The nodes of a graph description (config/<name>_graph.yaml: launcher.load_graph's, or the
    file as YAML reads it, a section it lacks empty) and, per executable, the parameters over
    its entry's own `parameters`: the layers in this order, each over the ones before, the
    graph's `gaze` parameters (with gaze; its `gaze` nodes join the nodes), its `realtime`
    overrides (with realtime), its `real_scene` overrides when the scene is dressed
    (dressed_scene of stereo_camera's entry parameters under the caller's), and the caller's
    `overrides` last. A node's parameters: merge_params(entry's, layers.get(executable)). The
    one place of this rule: `lvs launch` (launcher.Graph) and launch/sim.launch.py both use it."""
    sections = graph.get("gaze") or {}
    nodes = list(graph["nodes"]) + (list(sections.get("nodes") or []) if gaze else [])
    overrides = overrides or {}
    dressed = dressed_scene(merge_params(next((n.get("parameters") for n in nodes
                                               if n["executable"] == "stereo_camera"), None),
                                         overrides.get("stereo_camera")))
    layers: dict[str, dict] = {}
    for layer in (sections.get("parameters") if gaze else None, graph.get("realtime") if realtime else None,
                  graph.get("real_scene") if dressed else None, overrides):
        for exe, params in (layer or {}).items():
            layers[exe] = merge_params(layers.get(exe), params)
    return nodes, layers


def ros_args(params_file=None, params: dict | None = None, remaps: dict | None = None) -> list[str]:
    """`--ros-args [--params-file F] [-p name:=value ...] [-r from:=to ...]` (the -p overrides
    after the file, so that they win); params by dotted names or nested (flat_params)."""
    args = ["--ros-args"]
    if params_file:
        args += ["--params-file", str(params_file)]
    for key, value in flat_params(params).items():
        args += ["-p", f"{key}:={param_value(value)}"]
    for source, target in (remaps or {}).items():
        args += ["-r", f"{source}:={target}"]
    return args


def node_command(name: str, params_file=None, params: dict | None = None,
                 remaps: dict | None = None) -> list[str]:
    """The command line of `ros2 run lvs_ros <name> --ros-args ...`."""
    return [str(executable(name))] + ros_args(params_file, params, remaps)


def module_command(module: str, *args) -> list[str]:
    """`python -m <module> args...` with this interpreter; start it with this_package=True so
    that it imports the same lvs_ros as this process."""
    return [sys.executable, "-m", module, *map(str, args)]


class Process:
    """A child process in a session (process group) of its own, its stdout and stderr in
    log_path (append=True: added to, as after a respawn). The environment is this process's
    with ROS_AUTOMATIC_DISCOVERY_RANGE defaulting to LOCALHOST, unbuffered Python output,
    `env` on top, with this_package the PYTHONPATH led by package_root(), and the shipped Fast
    DDS profile unless the result names one (dds_environment)."""

    def __init__(self, name: str, args: Sequence[str], log_path, env: dict | None = None,
                 append: bool = False, this_package: bool = False):
        self.name = name
        self.log_path = pathlib.Path(log_path)
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        environ = dict(os.environ)
        environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        environ["PYTHONUNBUFFERED"] = "1"
        if this_package:
            environ["PYTHONPATH"] = package_root() + os.pathsep + environ.get("PYTHONPATH", "")
        environ.update(env or {})
        environ.update(dds_environment(environ))
        with open(self.log_path, "a" if append else "w") as log:
            self.proc = subprocess.Popen(list(args), stdout=log, stderr=subprocess.STDOUT,
                                         env=environ, start_new_session=True)
        self.killed = False     # stop() had to send SIGKILL

    @property
    def pid(self) -> int:
        return self.proc.pid

    @property
    def returncode(self) -> int | None:
        """The exit status once it ended (negative: the signal that ended it), else None."""
        return self.proc.poll()

    def running(self) -> bool:
        return self.proc.poll() is None

    def interrupt(self) -> None:
        """SIGINT (Ctrl-C) to the process itself, if it still runs."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)

    def kill(self) -> None:
        """SIGKILL to its whole process group (children it started too), then reap it."""
        if self.proc.poll() is None:
            self.killed = True
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.proc.wait()

    def stop(self, timeout: float = 10.0, idle: Callable[[float], None] | None = None) -> int:
        """stop_all([self]): its exit status."""
        stop_all([self], timeout, idle)
        return self.proc.returncode

    def log(self) -> str:
        try:
            return self.log_path.read_text()
        except OSError:
            return ""

    def tail(self, lines: int = 15) -> str:
        """The last `lines` lines of its log."""
        return "\n".join(self.log().splitlines()[-lines:])


def stop_all(processes: Iterable[Process], timeout: float = 10.0,
             idle: Callable[[float], None] | None = None) -> None:
    """Ctrl-C to every one still running and up to `timeout` [s] for them to end; a second
    SIGINT to those still running (once, on a machine at load 7-13, a node did not leave
    rclpy's wait within 10 s of the first) and `timeout` more; then SIGKILL (exit status -9:
    a test that asserts a clean exit still fails). Waiting calls idle(seconds) instead of
    sleeping when given (the demo spins its node meanwhile)."""
    processes = list(processes)
    for _ in range(2):
        pending = [p for p in processes if p.running()]
        if not pending:
            return
        for p in pending:
            p.interrupt()
        deadline = time.monotonic() + timeout
        while any(p.running() for p in pending) and time.monotonic() < deadline:
            (idle or time.sleep)(0.05)
    for p in processes:
        p.kill()
