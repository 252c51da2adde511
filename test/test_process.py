"""lvs_ros.process: the ROS arguments, the log file, the process group and the staged stop
(SIGINT, a second SIGINT, SIGKILL) with the exit status; on plain Python children."""
import os
import sys
import time

import numpy as np

from lvs_ros import process as P

# Says "ready" once its SIGINT handler is installed; exits with status 3 on the n-th SIGINT
# (never with n = 0).
CHILD = """
import signal, sys, time
n, seen = int(sys.argv[1]), []
def on_int(signum, frame):
    seen.append(signum)
    if len(seen) == n:
        print("interrupted", len(seen), flush=True)
        sys.exit(3)
signal.signal(signal.SIGINT, on_int)
print("ready", flush=True)
while True:
    time.sleep(0.05)
"""


def child(tmp_path, interrupts: int) -> P.Process:
    p = P.Process("child", [sys.executable, "-c", CHILD, str(interrupts)], tmp_path / "child.log")
    while "ready" not in p.log():
        assert p.running(), p.log()
        time.sleep(0.05)
    return p


def test_param_values_one_convention():
    assert P.param_value(True) == "true" and P.param_value(False) == "false"
    assert P.param_value([True, 0.1, np.float64(0.25), 3]) == "[true,0.1,0.25,3]"
    assert P.param_value(np.float64(1e-5)) == "1e-05" and P.param_value("pybullet") == "pybullet"


def test_ros_args_order_params_file_then_overrides_then_remaps():
    args = P.ros_args("a.yaml", {"x": 1.5, "flag": True}, {"in": "out"})
    assert args == ["--ros-args", "--params-file", "a.yaml", "-p", "x:=1.5", "-p", "flag:=true",
                    "-r", "in:=out"]
    assert P.ros_args() == ["--ros-args"]


def test_nested_parameters_become_dotted_ros_names():
    """A backend's namespace (pybullet.*) nested as in a parameter file, or dotted as -p takes it."""
    given = {"robot": "hoap1", "pybullet": {"clock": "realtime", "a": {"b": 1}}, "pybullet.gravity": 0.0}
    assert P.flat_params(given) == {"robot": "hoap1", "pybullet.clock": "realtime", "pybullet.a.b": 1,
                                    "pybullet.gravity": 0.0}
    assert P.ros_args(params={"pybullet": {"clock": "realtime"}}) == ["--ros-args", "-p", "pybullet.clock:=realtime"]
    # later layers win, whichever spelling each uses
    assert P.merge_params({"pybullet": {"clock": "lockstep", "gravity": 1.0}}, None,
                          {"pybullet.clock": "realtime"}) == {"pybullet.clock": "realtime", "pybullet.gravity": 1.0}


def test_the_graph_layers_in_their_order_and_real_scene_only_for_a_dressed_scene():
    """gaze's parameters, then realtime's, then real_scene's (a dressed scene only), then the
    caller's, each over the ones before; gaze's nodes only with gaze; a section the file lacks
    is empty."""
    graph = {"nodes": [{"executable": "stereo_camera", "parameters": {"pybullet": {"background": "white"}}},
                       {"executable": "blob_tracker"}],
             "gaze": {"nodes": [{"executable": "active_gaze"}], "parameters": {"blob_tracker": {"a": 1, "b": 1, "c": 1}}},
             "realtime": {"blob_tracker": {"b": 2, "c": 2}},
             "real_scene": {"blob_tracker": {"c": 3, "d": 3}}}
    nodes, layers = P.graph_layers(graph)
    assert [n["executable"] for n in nodes] == ["stereo_camera", "blob_tracker"] and layers == {}
    nodes, layers = P.graph_layers(graph, {"blob_tracker": {"e": 4}}, realtime=True, gaze=True)
    assert [n["executable"] for n in nodes][-1] == "active_gaze"
    assert layers == {"blob_tracker": {"a": 1, "b": 2, "c": 2, "e": 4}}
    _, layers = P.graph_layers(graph, {"stereo_camera": {"pybullet": {"background": "skimage:coffee"}},
                                       "blob_tracker": {"d": 4}}, realtime=True)
    assert layers["blob_tracker"] == {"b": 2, "c": 3, "d": 4}
    # the entry's own stereo_camera parameters dress a scene too; no gaze section, no gaze
    _, layers = P.graph_layers({"nodes": [{"executable": "stereo_camera", "parameters": {
        "pybullet.distractors": "default"}}], "real_scene": {"blob_tracker": {"c": 3}}}, gaze=True)
    assert layers == {"blob_tracker": {"c": 3}}


def test_first_sigint_stops_a_well_behaved_child_and_its_log_is_kept(tmp_path):
    p = child(tmp_path, 1)
    assert os.getpgid(p.pid) == p.pid          # a process group of its own
    assert p.stop(timeout=30.0) == 3 and not p.killed
    assert p.tail(1) == "interrupted 1"


def test_a_second_sigint_before_sigkill(tmp_path):
    p = child(tmp_path, 2)
    # the first SIGINT is ignored: the second one, sent after `timeout`, ends it
    assert p.stop(timeout=2.0) == 3 and not p.killed
    assert "interrupted 2" in p.log()


def test_sigkill_when_both_sigints_are_ignored(tmp_path):
    p = child(tmp_path, 0)
    assert p.stop(timeout=0.3) == -9 and p.killed and not p.running()
    assert p.stop() == -9        # stopping again: the same status


def test_append_keeps_the_previous_log(tmp_path):
    log = tmp_path / "child.log"
    for _ in range(2):
        P.Process("echo", [sys.executable, "-c", "print('once')"], log, append=True).proc.wait(30)
    assert log.read_text() == "once\nonce\n"
