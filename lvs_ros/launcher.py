"""Start a node graph as separate processes, each with its parameter file and a log of its own;
stop all of them cleanly on Ctrl-C or as soon as one dies, unless its entry in the graph file
says `respawn: true` (then it is started again after `respawn_delay` seconds, as launch_ros's
Node(respawn=True, respawn_delay=...)). No rclpy import: this is the
`ros2 launch` stand-in for machines that have only Python (launch/sim.launch.py reads the same
graph file on a full ROS install)."""
from __future__ import annotations

import logging
import pathlib
import signal
import time

import yaml

from .core.urdf_model import share_dir
from .process import (EXECUTOR_ENV, Process, dressed_scene, executable, graph_layers, merge_params,  # noqa: F401
                      node_command, param_value, stop_all)

log = logging.getLogger(__name__)


class LaunchError(RuntimeError):
    pass


def load_graph(name: str) -> dict:
    """config/<name>_graph.yaml (or `name` itself if it is a path ending in .yaml): {"nodes":
    [{"executable", "params", "parameters", "remappings", "respawn", "respawn_delay"}, ...],
    "realtime": {executable: {param: value}}, "gaze": {"nodes": [...], "parameters":
    {executable: {param: value}}}, "real_scene": {executable: {param: value}}} (gaze: what
    active gaze adds; real_scene: what a dressed scene changes; empty when the file has none)."""
    path = pathlib.Path(name) if name.endswith(".yaml") else share_dir() / "config" / f"{name}_graph.yaml"
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise LaunchError(f"{path}: cannot be read ({exc})") from None
    nodes = doc.get("nodes") if isinstance(doc, dict) else None
    if not isinstance(nodes, list) or not all(isinstance(n, dict) and "executable" in n for n in nodes):
        raise LaunchError(f"{path}: not a graph description (needs a list `nodes` of entries "
                          f"with an `executable`)")
    realtime = doc.get("realtime", {})
    if not isinstance(realtime, dict) or not all(isinstance(v, dict) for v in realtime.values()):
        raise LaunchError(f"{path}: `realtime` must map executables to parameter overrides")
    gaze = doc.get("gaze", {"nodes": [], "parameters": {}})
    if not isinstance(gaze, dict) or not isinstance(gaze.get("nodes", []), list) or \
            not all(isinstance(n, dict) and "executable" in n for n in gaze.get("nodes", [])) or \
            not isinstance(gaze.get("parameters", {}), dict) or \
            not all(isinstance(v, dict) for v in gaze.get("parameters", {}).values()):
        raise LaunchError(f"{path}: `gaze` must hold `nodes` (entries with an `executable`) and "
                          f"`parameters` (executables to parameter overrides)")
    gaze = {"nodes": gaze.get("nodes", []), "parameters": gaze.get("parameters", {})}
    for n in nodes + gaze["nodes"]:
        delay = n.get("respawn_delay", 0.0)
        if not isinstance(n.get("respawn", False), bool) or isinstance(delay, bool) or \
                not isinstance(delay, (int, float)) or not 0 <= delay < float("inf"):
            raise LaunchError(f"{path}: {n['executable']}: respawn must be true or false and "
                              f"respawn_delay a number of seconds >= 0")
    real_scene = doc.get("real_scene", {})
    if not isinstance(real_scene, dict) or not all(isinstance(v, dict) for v in real_scene.values()):
        raise LaunchError(f"{path}: `real_scene` must map executables to parameter overrides")
    return {"nodes": nodes, "realtime": realtime, "gaze": gaze, "real_scene": real_scene}


NodeProcess = Process     # a node of a graph: name, proc (the Popen), log_path


class Graph:
    """realtime: the graph's `realtime` overrides (wall clock) under the caller's overrides.
    Parameters (the graph file's and the overrides) by dotted ROS names or nested mappings
    (process.flat_params): {"hoap1_bridge": {"pybullet.clock": "realtime"}} or
    {"hoap1_bridge": {"pybullet": {"clock": "realtime"}}}. executor: the rclpy executor of
    every node (ros.common.EXECUTORS; None: the nodes' own choice, the LVS_EXECUTOR of this
    environment or the events executor). gaze: with the graph file's `gaze` nodes and parameters (active
    gaze). A scene dressed by stereo_camera's parameters (process.dressed_scene: a photo,
    decoys or camera effects) brings the graph file's `real_scene` overrides, under the caller's
    (process.graph_layers: the layers and their order, as launch/sim.launch.py takes them)."""

    def __init__(self, name: str, log_dir, overrides: dict[str, dict] | None = None,
                 echo: bool = False, realtime: bool = False, executor: str | None = None,
                 gaze: bool = False):
        graph = load_graph(name)
        if gaze and not graph["gaze"]["nodes"]:
            raise LaunchError(f"graph {name!r} has no `gaze` section: no active gaze for it")
        # the nodes and, per executable, the layers over each entry's own parameters
        self.nodes, self.overrides = graph_layers(graph, overrides, realtime=realtime, gaze=gaze)
        self.log_dir = pathlib.Path(log_dir)
        self.echo = echo
        self.env = {EXECUTOR_ENV: executor} if executor is not None else {}
        self.procs: list[NodeProcess] = []
        self.died_at: dict[str, float] = {}     # respawn: monotonic time a node was seen dead
        self.respawns: dict[str, int] = {}      # respawn: restarts per node

    def command(self, node: dict) -> list[str]:
        exe = node["executable"]
        return node_command(exe, share_dir() / "config" / node["params"] if node.get("params") else None,
                            merge_params(node.get("parameters"), self.overrides.get(exe)),
                            node.get("remappings", {}))

    def start(self) -> "Graph":
        self.log_dir.mkdir(parents=True, exist_ok=True)
        for node in self.nodes:
            self.procs.append(self.spawn(node))
        return self

    def spawn(self, node: dict, mode: str = "w") -> NodeProcess:
        """mode "a": the log is appended to (a respawn)."""
        name = node["executable"]
        return Process(name, self.command(node), self.log_dir / f"{name}.log", env=self.env,
                       append=mode == "a")

    def supervise(self) -> tuple[list[NodeProcess], list[NodeProcess]]:
        """Call periodically: restarts each dead node whose entry has `respawn: true` once
        `respawn_delay` [s] passed since it was first seen dead (its log is appended to).
        Returns (restarted, fatal): the new processes, and the dead ones without respawn."""
        restarted, fatal = [], []
        for k, (node, p) in enumerate(zip(self.nodes, self.procs)):
            if p.proc.poll() is None:
                continue
            if not node.get("respawn", False):
                fatal.append(p)
                continue
            died = self.died_at.setdefault(p.name, time.monotonic())
            if time.monotonic() - died >= float(node.get("respawn_delay", 0.0)):
                del self.died_at[p.name]
                self.procs[k] = self.spawn(node, mode="a")
                self.respawns[p.name] = self.respawns.get(p.name, 0) + 1
                restarted.append(self.procs[k])
        return restarted, fatal

    def dead(self) -> list[NodeProcess]:
        return [p for p in self.procs if p.proc.poll() is not None]

    def stop(self, timeout: float = 8.0) -> None:
        """All nodes at once: SIGINT, a second SIGINT after `timeout` [s], SIGKILL after
        another (process.stop_all)."""
        stop_all(self.procs, timeout)

    def tail(self, p: NodeProcess, lines: int = 15) -> str:
        return p.tail(lines)

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()


def run_graph(name: str, log_dir, overrides=None, realtime: bool = False,
              executor: str | None = None, gaze: bool = False) -> int:
    """Run until Ctrl-C (exit 0) or until a node without `respawn: true` dies (all stopped,
    exit 1); a node with it is started again."""
    graph = Graph(name, log_dir, overrides, realtime=realtime, executor=executor, gaze=gaze)
    stop = {"signal": False}

    def on_signal(signum, frame):
        stop["signal"] = True

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    graph.start()
    log.info(f"lvs launch {name}: {len(graph.procs)} nodes, logs in {graph.log_dir}")
    for p in graph.procs:
        log.info(f"  [{p.proc.pid}] {p.name}")
    code = 0
    try:
        reported: set[int] = set()
        while not stop["signal"]:
            for node, p in zip(graph.nodes, graph.procs):
                if node.get("respawn", False) and p.proc.poll() is not None and p.proc.pid not in reported:
                    reported.add(p.proc.pid)
                    log.warning(f"lvs launch: {p.name} exited with status {p.proc.returncode}; respawning "
                                f"in {float(node.get('respawn_delay', 0.0)):g} s\n{graph.tail(p)}")
            restarted, dead = graph.supervise()
            for p in restarted:
                log.info(f"lvs launch: respawned {p.name}\n  [{p.proc.pid}] {p.name}")
            if dead:
                for p in dead:
                    log.error(f"lvs launch: {p.name} exited with status {p.proc.returncode}; stopping all\n"
                              f"{graph.tail(p)}")
                code = 1
                break
            time.sleep(0.2)
    finally:
        graph.stop()
        for s, h in old.items():
            signal.signal(s, h)
    log.info(f"lvs launch {name}: all nodes stopped")
    return code
