"""`lvs launch sim`: every node its own process; Ctrl-C stops all cleanly; one dying stops all."""
import os
import pathlib
import re
import signal
import subprocess
import time

import pytest

from ros_helpers import executable, spin_until

NODES = {"stereo_camera", "blob_tracker", "binocular_space", "lvs_controller", "hoap1_bridge"}


def start_launch(tmp_path):
    proc = subprocess.Popen([str(executable("lvs")), "launch", "sim", "--log-dir", str(tmp_path / "logs")],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    pids, lines = {}, []
    while len(pids) < len(NODES):
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line)
        m = re.match(r"\s+\[(\d+)\] (\w+)", line)
        if m:
            pids[m.group(2)] = int(m.group(1))
    assert set(pids) == NODES, "".join(lines)
    return proc, pids


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as f:
        return f.read().split()[2] != "Z"


def test_graph_parameters_reach_the_command_line_as_dotted_names(tmp_path):
    """The graph file's parameters, its realtime overrides and the caller's, nested or dotted,
    merged per name (a caller's nested pybullet: {...} does not drop the file's other pybullet.*)."""
    from lvs_ros.launcher import Graph
    graph = Graph("sim", tmp_path, {"hoap1_bridge": {"pybullet": {"real_time_factor": 0.0}},
                                    "stereo_camera": {"pybullet.trigger": "joint_states"}}, realtime=True)
    nodes = {n["executable"]: n for n in graph.nodes}

    def overrides(exe):
        args = graph.command(nodes[exe])
        return [args[i + 1] for i, a in enumerate(args) if a == "-p"]
    assert overrides("hoap1_bridge") == ["pybullet.clock:=realtime", "pybullet.real_time_factor:=0.0"]
    assert overrides("stereo_camera") == ["use_sim_time:=false", "pybullet.trigger:=joint_states"]


def test_gaze_adds_its_node_and_the_bridge_wait_only_when_asked(tmp_path):
    from lvs_ros.launcher import Graph, LaunchError

    def p_args(graph, exe):
        node = next(n for n in graph.nodes if n["executable"] == exe)
        args = graph.command(node)
        return [args[i + 1] for i, a in enumerate(args) if a == "-p"]
    plain = Graph("sim", tmp_path)
    assert "active_gaze" not in [n["executable"] for n in plain.nodes]
    assert not any("lockstep_await_gaze" in a for a in p_args(plain, "hoap1_bridge"))
    gaze = Graph("sim", tmp_path, gaze=True)
    assert [n["executable"] for n in gaze.nodes][-1] == "active_gaze"
    assert "pybullet.lockstep_await_gaze:=true" in p_args(gaze, "hoap1_bridge")
    assert "use_sim_time:=true" in p_args(gaze, "active_gaze")
    realtime = Graph("sim", tmp_path, realtime=True, gaze=True)
    assert "use_sim_time:=false" in p_args(realtime, "active_gaze")
    bare = tmp_path / "bare_graph.yaml"
    bare.write_text("nodes:\n  - executable: hoap1_bridge\n")
    with pytest.raises(LaunchError, match="no `gaze` section"):
        Graph(str(bare), tmp_path, gaze=True)
    bad = tmp_path / "bad_graph.yaml"
    bad.write_text("nodes:\n  - executable: hoap1_bridge\ngaze: {nodes: [{params: x.yaml}]}\n")
    with pytest.raises(LaunchError, match="`gaze` must hold"):
        Graph(str(bad), tmp_path, gaze=True)


def test_ctrl_c_stops_every_node_cleanly(tmp_path, ros_node):
    proc, pids = start_launch(tmp_path)
    try:
        assert spin_until(ros_node, lambda: NODES <= set(ros_node.get_node_names()), 60.0)
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0 and "all nodes stopped" in out
    assert not any(alive(p) for p in pids.values())
    for name in NODES:
        assert (tmp_path / "logs" / f"{name}.log").exists()


def test_one_node_dying_stops_all_with_a_non_zero_exit(tmp_path, ros_node):
    proc, pids = start_launch(tmp_path)
    try:
        assert spin_until(ros_node, lambda: NODES <= set(ros_node.get_node_names()), 60.0)
        os.kill(pids["blob_tracker"], signal.SIGKILL)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1
    assert "blob_tracker exited" in out
    deadline = time.monotonic() + 10
    while any(alive(p) for p in pids.values()) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not any(alive(p) for p in pids.values())


def test_a_dressed_scene_brings_the_real_scene_overrides_under_the_callers(tmp_path):
    """A photo, decoys or camera effects on stereo_camera switch blob_tracker to the graph's
    real_scene settings (the robust tracker); the white scene keeps the node's own file; -p wins."""
    from lvs_ros.launcher import Graph
    from lvs_ros.process import dressed_scene
    assert not dressed_scene({}) and not dressed_scene({"pybullet.distractors": "none"})
    assert not dressed_scene({"pybullet": {"background": "white", "camera_effects": ""}})
    assert dressed_scene({"pybullet": {"background": "skimage:astronaut"}})
    assert dressed_scene({"pybullet.camera_effects": "realistic"})

    def blob_tracker(overrides):
        graph = Graph("sim", tmp_path, overrides)
        return graph.command(next(n for n in graph.nodes if n["executable"] == "blob_tracker"))

    assert not any("robust" in a for a in blob_tracker({}))
    dressed = blob_tracker({"stereo_camera": {"pybullet.background": "skimage:astronaut"}})
    assert "robust:=true" in dressed and "tip_prior_radius:=50.0" in dressed
    mine = blob_tracker({"stereo_camera": {"pybullet.distractors": "default"},
                         "blob_tracker": {"tip_prior_radius": 40.0}})
    assert "tip_prior_radius:=40.0" in mine and "tip_prior_radius:=50.0" not in mine


def load_sim_launch(monkeypatch):
    """launch/sim.launch.py with stand-ins for launch and launch_ros (not installable here):
    each action keeps what it was given; LaunchConfiguration(name).perform(context) is
    context[name]."""
    import importlib.util
    import sys
    import types

    class Action:
        def __init__(self, *args, **kwargs):
            self.args, self.kwargs = args, kwargs

    class LaunchConfiguration(Action):
        def perform(self, context):
            return context[self.args[0]]
    modules = {"launch": {"LaunchDescription": Action},
               "launch.actions": {n: Action for n in ("DeclareLaunchArgument", "EmitEvent", "OpaqueFunction",
                                                      "RegisterEventHandler", "SetEnvironmentVariable")},
               "launch.event_handlers": {"OnProcessExit": Action}, "launch.events": {"Shutdown": Action},
               "launch.substitutions": {"LaunchConfiguration": LaunchConfiguration},
               "launch_ros": {}, "launch_ros.actions": {"Node": Action}}
    for name, attrs in modules.items():
        monkeypatch.setitem(sys.modules, name, types.SimpleNamespace(**attrs))
    path = pathlib.Path(__file__).resolve().parents[1] / "launch" / "sim.launch.py"
    spec = importlib.util.spec_from_file_location("sim_launch", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module, Action


@pytest.mark.parametrize("realtime,gaze,background", [(False, False, ""), (True, False, ""),
                                                      (False, True, "skimage:astronaut"),
                                                      (True, True, "skimage:coffee")])
def test_sim_launch_py_gives_every_node_the_parameters_lvs_launch_gives_it(tmp_path, monkeypatch, realtime, gaze,
                                                                          background):
    """ros2 launch lvs_ros sim.launch.py and lvs launch sim: the same nodes with the same
    parameter files and the same parameters (the graph's layers in one order, a dressed scene's
    real_scene layer), with and without realtime, gaze and a photo background."""
    from lvs_ros.launcher import Graph
    from lvs_ros.process import merge_params
    module, Action = load_sim_launch(monkeypatch)
    assert isinstance(module.generate_launch_description(), Action)
    context = {"realtime": str(realtime).lower(), "gaze": str(gaze).lower(), "background": background,
               "distractors": "", "camera_effects": ""}
    launched = {a.kwargs["executable"]: a.kwargs for a in module.nodes(context) if "executable" in a.kwargs}
    graph = Graph("sim", tmp_path, {"stereo_camera": {"pybullet.background": background}} if background else None,
                  realtime=realtime, gaze=gaze)
    assert list(launched) == [n["executable"] for n in graph.nodes]
    for node in graph.nodes:
        exe = node["executable"]
        files = [p for p in launched[exe]["parameters"] if isinstance(p, str)]
        given = [p for p in launched[exe]["parameters"] if isinstance(p, dict)]
        assert [pathlib.Path(f).name for f in files] == ([node["params"]] if node.get("params") else []), exe
        assert (given[0] if given else {}) == merge_params(node.get("parameters"), graph.overrides.get(exe)), exe
    blob_tracker = launched["blob_tracker"]["parameters"][-1]
    assert (isinstance(blob_tracker, dict) and blob_tracker.get("robust") is True) == bool(background)
