"""`lvs fit --robot paper --no-table`: R and C beside eq. 4-5, and the same in JSON."""
import json

import numpy as np
import pytest

from lvs_ros.cli import fit as fit_cli
from lvs_ros.core import fit


def test_paper_fit_prints_and_writes_eq_4_5(tmp_path, capsys):
    path = tmp_path / "fit.json"
    assert fit_cli.main(["--robot", "paper", "--no-table", "--json", str(path)]) == 0
    out = capsys.readouterr().out
    assert "grid every 10 deg: 125 points" in out
    assert "R[0][1]: -0.142 against the printed -0.148, probably a misprint" in out
    assert "paper's robot" not in out
    doc = json.loads(path.read_text())
    assert doc["units"] == {"R": "deg/deg", "C": "deg"}
    assert doc["grid_step_deg"] == 10 and doc["points"] == 125
    assert np.allclose(doc["R_paper"], fit.PAPER_R_EQ4) and np.allclose(doc["C_paper"], fit.PAPER_C_EQ5_DEG)
    R, C = np.array(doc["R"]), np.array(doc["C"])
    assert R.shape == (3, 3) and C.shape == (3,)
    d = np.abs(R - fit.PAPER_R_EQ4)
    assert d[0, 1] == pytest.approx(0.006, abs=0.001)
    d[0, 1] = 0.0
    assert d.max() < 0.01 and np.abs(C - fit.PAPER_C_EQ5_DEG).max() < 0.01
    res = doc["residuals_deg"]
    assert np.all(np.array(res["binocular"]["rms"]) < np.array(res["cartesian"]["rms"]))


def test_another_robots_3dof_fit_says_eq_4_5_are_the_papers_robots(capsys):
    assert fit_cli.main(["--robot", "hoap1", "--no-table"]) == 0
    out = capsys.readouterr().out
    note = out.index("eq. 4-5 are the paper's robot's (urdf/paper.urdf); hoap1 has another geometry")
    assert note < out.index("largest |difference|") and "`lvs fit --robot paper` reproduces eq. 4-5" in out
