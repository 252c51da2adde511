"""A lockstep run repeats frame for frame whatever the machine's load: the same run twice in one
graph, under a busy loop, gives the same frames, times and outcome (GraphSession: the run's
start from the servo's first running answer, its end at the frame it held; lvs_controller: j3
paired with the image; hoap1_bridge: a command acts from frame k + d also right after a reset).
The errors agree to TOLERANCE only: the servo starts after as many paused frames as the unpause
request took, and the leg held still under gravity moves by ~1e-10 m meanwhile."""
import subprocess
import sys

import numpy as np
import pytest

from lvs_ros.core.kinematics import LegEyeModel
from lvs_ros.core.urdf_model import load_robot
from lvs_ros.experiments.graph_session import GraphSession
from lvs_ros.experiments.scenarios import default_runs

FIGURES = ("converged", "frames", "time_to_converge_s", "duration_s", "final_state")
ERRORS = ("final_error_px", "final_error_mm", "initial_error_px", "initial_error_mm")
TOLERANCE = 1e-6     # [px], [mm]


def test_the_same_run_twice_under_load_gives_the_same_figures(tmp_path):
    model = LegEyeModel(load_robot("hoap1"))
    spec = default_runs(model)[0]       # j3 = 0
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        with GraphSession(tmp_path / "logs") as session:
            runs = [session.run(spec, model, seconds=5.0, hold=0.5) for _ in range(2)]
    finally:
        busy.kill()
        busy.wait()
    a, b = ({k: getattr(r, k) for k in FIGURES + ERRORS} for r in runs)
    assert a["converged"] and all(a[k] == b[k] for k in FIGURES), f"{a}\n{b}"
    assert all(a[k] == pytest.approx(b[k], abs=TOLERANCE) for k in ERRORS), f"{a}\n{b}"
    ta, tb = (np.array(r.trajectory) for r in runs)
    assert ta.shape == tb.shape and np.allclose(ta, tb, rtol=0, atol=1e-9)     # [s], [m]
    ea, eb = (np.array(r.image_errors) for r in runs)
    assert ea.shape == eb.shape and np.allclose(ea, eb, rtol=0, atol=TOLERANCE)
