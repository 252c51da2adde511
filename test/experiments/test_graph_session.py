"""GraphSession: the message of a refused set_parameters (no graph), and that its processes end
with it: Ctrl-C (SIGINT) and SIGTERM (kill, a CI timeout) on the process that holds a session
stop the graph's nodes, which run in sessions of their own and would otherwise be left running
without their parent."""
import os
import pathlib
import signal
import subprocess
import sys
import types

import pytest

from lvs_ros.experiments.graph_session import refusal

SCRIPT = """
import signal, sys
# as in a terminal: a test runner started in the background may have inherited SIGINT ignored
signal.signal(signal.SIGINT, signal.default_int_handler)
from lvs_ros.experiments.graph_session import GraphSession
session = GraphSession(sys.argv[1])
print("ready", *[p.proc.pid for p in session.graph.procs], flush=True)
while True:
    session.spin(0.1)
"""


def alive(pid: int) -> bool:
    """A process that exists and is not a zombie (an orphan is re-parented and still runs)."""
    try:
        stat = pathlib.Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_to_the_session_stops_every_node(tmp_path, signum):
    proc = subprocess.Popen([sys.executable, "-c", SCRIPT, str(tmp_path / "logs")],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    nodes = []
    try:
        for line in proc.stdout:         # waits for the graph to come up, however long it takes
            if line.startswith("ready"):
                nodes = [int(v) for v in line.split()[1:]]
                break
        assert len(nodes) == 5, f"the session did not come up:\n{proc.stdout.read() if proc.poll() is not None else ''}"
        assert all(alive(pid) for pid in nodes)
        proc.send_signal(signum)
        out = proc.communicate(timeout=120)[0]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for pid in nodes:          # whatever happened, leave no node behind for the next test
            if alive(pid):
                os.killpg(pid, signal.SIGKILL)
    assert proc.returncode != 0, out
    left = [pid for pid in nodes if alive(pid)]
    assert not left, f"nodes {left} still run after {signal.Signals(signum).name}\n{out}"


UNDECLARED = "Invalid access to undeclared parameter(s): ['target_xyz']"   # rclpy's reason


def test_an_old_un_namespaced_name_is_refused_naming_the_new_one():
    text = refusal("stereo_camera", "target_xyz", UNDECLARED)
    assert text.startswith(f"target_xyz: {UNDECLARED} (unknown parameter 'target_xyz'")
    assert "nearest declared name: 'pybullet.target_xyz'" in text


def test_a_declared_name_keeps_the_nodes_reason():
    assert refusal("hoap1_bridge", "pybullet.start_positions", "has 3 elements, needs 4") == \
        "pybullet.start_positions: has 3 elements, needs 4"
    assert refusal("some_other_node", "x", "why") == "x: why"


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")   # the swallowed one
def test_a_ctrl_c_that_a_finalizer_swallows_is_raised_by_the_next_spin():
    """Python raises KeyboardInterrupt wherever the main thread is when SIGINT comes; inside a
    finalizer (rclpy's Future.__del__ during spin_once) it is printed as "Exception ignored"
    and lost, and a session spun on (a fresh clone's run of the SIGINT test above timed out
    so). The session's handler remembers it and its spin raises it after spin_once."""
    import types
    from lvs_ros.experiments import graph_session

    class Victim:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(100_000):    # the handler runs here, inside the finalizer
                pass

    class Executor:
        def spin_once(self, timeout_sec):
            Victim()                     # collected at once: its __del__ runs in spin_once

    session = types.SimpleNamespace(executor=Executor())
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        assert graph_session._remember_sigint() is signal.default_int_handler
        with pytest.raises(KeyboardInterrupt):
            graph_session.GraphSession._spin_once(session, 0.0)
        assert not graph_session._PENDING
    finally:
        signal.signal(signal.SIGINT, old)
        graph_session._PENDING.clear()


# _RunRecord, fed as GraphSession's monitor feeds it: the frames, commands and true tips of a
# run, in an order a busy machine may give them (no graph)
PERIOD_NS = 33_333_333


def record_after_reset(after_ns: int = 10 * PERIOD_NS, hold: float = 0.0, seconds: float = 10.0):
    from lvs_ros.experiments import graph_session
    model = types.SimpleNamespace(robot=types.SimpleNamespace(joints={}))
    record = graph_session._RunRecord(after_ns, PERIOD_NS, model, converge_px=0.5, converge_hold=0.1)
    record.ends(hold, seconds)
    return record


def header(k: int):
    """The header of frame k (of period PERIOD_NS)."""
    stamp_ns = k * PERIOD_NS
    return types.SimpleNamespace(stamp=types.SimpleNamespace(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9))


def true_tip(k: int, x: float):
    """The true tip of frame k at (x, 0, 0) [m]."""
    return types.SimpleNamespace(header=header(k), point=types.SimpleNamespace(x=x, y=0.0, z=0.0))


def frame(k: int, error_px: float):
    """The features of frame k with a tracked image error of error_px [px] in both images."""
    d = error_px / 2 ** 0.5
    return types.SimpleNamespace(header=header(k), tip_found=[True, True], target_found=[True, True],
                                 tip=[d, 0.0, d, 0.0], target=[0.0, 0.0, 0.0, 0.0])


def status(k: int, state_name: str, detail: str = ""):
    """A servo status stamped by the servo's clock at frame k."""
    return types.SimpleNamespace(header=header(k), state_name=state_name, detail=detail)


def command(k: int, velocity: float):
    return types.SimpleNamespace(header=header(k), name=["j0"], velocity=[velocity])


def feed(record, k: int, error_px: float, velocity: float, tip_x: float = 0.0, state: str = "RUNNING") -> None:
    """Frame k, in order: its true tip, its tracked error [px], its status and command (j0)."""
    record.tip(true_tip(k, tip_x))
    record.frame(frame(k, error_px))
    record.state(status(k + 1, state))
    record.command(command(k, velocity))


def test_the_run_starts_at_the_servos_first_running_answer_however_late_the_monitor_takes_it():
    # the monitor has seen frame 16 when it unpauses the servo, which is still at frame 15 and
    # answers it running; the graph runs on while the request is in flight, and the monitor
    # takes the features before the statuses and commands of the same frames
    record = record_after_reset()
    errors = dict(zip(range(11, 23), (5.0,) * 6 + (0.4, 0.3, 0.3, 0.3, 0.3, 0.3)))

    def frames(ks):
        for k in ks:
            record.tip(true_tip(k, 0.0))
            record.frame(frame(k, errors[k]))

    def answers(ks, state, velocity):
        for k in ks:
            record.state(status(k + 1, state))
            record.command(command(k, velocity))
    frames(range(11, 17))
    answers(range(11, 15), "WAITING", 0.0)
    record.unpausing(16 * PERIOD_NS)
    frames(range(17, 23))
    answers(range(15, 23), "RUNNING", 0.1)
    assert record.t0 == 15 * PERIOD_NS
    assert record.done and record.frames == 5 and record.converged_at == pytest.approx(2 * PERIOD_NS * 1e-9)
    assert record.initial()[0] == 5.0


def test_a_watchdog_repeat_running_is_not_the_servos_first_running_answer():
    # the servo answered frame 12 paused, was unpaused, and its watchdog repeated that answer
    # (frame 12's stamp) running before frame 13 came: the bridge does not take the repeat
    record = record_after_reset()
    feed(record, 11, 5.0, 0.0, state="WAITING")
    record.unpausing(11 * PERIOD_NS)
    feed(record, 12, 5.0, 0.0, state="WAITING")
    record.command(command(12, 0.1))
    feed(record, 13, 5.0, 0.1)
    assert record.t0 == 13 * PERIOD_NS


def test_without_a_running_answer_the_run_starts_at_the_unpause():
    record = record_after_reset()
    feed(record, 11, 5.0, 0.0, state="WAITING")
    record.unpausing(11 * PERIOD_NS)
    for k in range(12, 20):
        feed(record, k, 5.0, 0.0, state="HALTED_FEATURE_LOST")
    assert record.t0 == 11 * PERIOD_NS and record.frames == 8


def test_a_servo_that_never_runs_ends_its_run_at_the_time_limit():
    record = record_after_reset(seconds=0.25)
    record.unpausing(10 * PERIOD_NS)
    for k in range(11, 30):
        feed(record, k, 5.0, 0.0, state="WAITING")
    assert record.done and record.t0 == 10 * PERIOD_NS and record.frames == 8
    # the servo's last state and its detail are the run's (RunResult.final_state, final_detail)
    record.state(status(31, "HALTED_FEATURE_LOST", "target lost: a ring in the left image only"))
    assert (record.last_state, record.last_detail) == ("HALTED_FEATURE_LOST", "target lost: a ring in the left image only")


def test_the_run_ends_at_the_frame_it_held_and_its_final_error_is_that_frames():
    record = record_after_reset()
    record.unpausing(10 * PERIOD_NS)
    errors = (5.0, 0.4, 0.3, 0.3, 0.3, 0.2, 0.1)     # from frame 11 (t0): held from 12 at 15
    for k, e in zip(range(11, 18), errors):
        feed(record, k, e, 0.1, tip_x=0.001 * k)
    record.tip(true_tip(20, 0.5))        # the graph ran on while the pause was in flight
    assert record.done and record.last_ns == 15 * PERIOD_NS and record.frames == 4
    assert record.tip_known()
    error_px, tip = record.final()
    assert error_px == pytest.approx(0.3) and tip[0] == pytest.approx(0.015)
