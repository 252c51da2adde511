"""20 % of the stereo frames dropped at random (seeded) by a relay between stereo_camera and
blob_tracker (lvs_ros.bench.frame_relay): the servo still converges, within 1.5x the time of
the same run through the relay without drop (lockstep: a dropped frame is a missed frame, the
bridge steps it after pybullet.lockstep_timeout holding the last command; times are simulated). And a
loop delay that jitters by 2 frames (the bridge's pybullet.lockstep_jitter_frames: each command comes
into effect 1..3 frames after its image, seeded) still converges, within 1.5x the time without
jitter."""
from __future__ import annotations

import json
import math


from faults.fault_helpers import MODEL, RELAYED, relay, write_graph
from lvs_ros.experiments import graph_session
from lvs_ros.experiments.scenarios import RunSpec

SLOWDOWN = 1.5
LOCKSTEP_TIMEOUT = 0.2      # [s] wall: a dropped frame costs this much wall time, not more
SECONDS = 10.0              # [s] simulated per run


def spec():
    def sp(r, phi, psi):
        return MODEL.spherical_to_cartesian(r, math.radians(phi), math.radians(psi))
    j3 = math.radians(30)
    return RunSpec(j3, tuple(MODEL.inverse_kinematics(sp(0.15, 80, 70), j3)), tuple(sp(0.19, 110, 50)))


def session(tmp, monkeypatch, realtime=False):
    path = write_graph(tmp / "graph.yaml", remappings=RELAYED)
    return graph_session.GraphSession(tmp / "logs", overrides={"hoap1_bridge": {"pybullet.lockstep_timeout": LOCKSTEP_TIMEOUT}},
                                      realtime=realtime, graph=str(path))


def run_through(tmp, monkeypatch, relay_args, realtime=False):
    r = relay(*relay_args)
    try:
        with session(tmp, monkeypatch, realtime) as s:
            result = s.run(spec(), MODEL, seconds=SECONDS)
    finally:
        r.terminate()
        out, _ = r.communicate(timeout=20)
    return result, out.strip().splitlines()[-1] if out.strip() else ""


def test_twenty_percent_drop_converges_within_1_5x(tmp_path, monkeypatch):
    base, _ = run_through(tmp_path / "nodrop", monkeypatch, ["--drop", "0"])
    drop, counts = run_through(tmp_path / "drop", monkeypatch, ["--drop", "0.2", "--seed", "1"])
    report = json.dumps({"no_drop": base.summary(), "drop_20": drop.summary(), "relay": counts})
    print("\n" + report)
    assert base.converged and drop.converged, report
    assert drop.time_to_converge_s <= SLOWDOWN * base.time_to_converge_s, report


def test_two_frame_jitter_converges_within_1_5x(tmp_path):
    """Jitter in simulated time, so that the outcome does not depend on the machine's load
    (on the wall clock, frame_relay --jitter-periods, it does: docs/reliability.md)."""
    runs = {}
    for jitter in (0, 2):
        with graph_session.GraphSession(tmp_path / f"jitter{jitter}", overrides={"hoap1_bridge": {
                "pybullet.lockstep_jitter_frames": jitter, "pybullet.lockstep_jitter_seed": 3}}) as s:
            runs[jitter] = s.run(spec(), MODEL, seconds=SECONDS)
    report = json.dumps({f"jitter_{j}": r.summary() for j, r in runs.items()})
    print("\n" + report)
    assert runs[0].converged and runs[2].converged, report
    assert runs[2].time_to_converge_s <= SLOWDOWN * runs[0].time_to_converge_s, report
    assert runs[2].final_error_mm < 1.5, report
