"""experiments.cases: sweeps side by side over the runs every case has (a sweep stopped early
compares like with like), the statistics of the converged runs, and each case against the first."""
import json

from lvs_ros.experiments import cases


def _row(j3, pair, converged, t=1.0, mm=0.5):
    return {"j3_deg": j3, "pair": pair, "condition": "none", "method": "lvs", "converged": converged,
            "reason": "converged" if converged else "timeout", "final_error_px": 0.1,
            "final_error_mm": mm, "time_to_converge_s": t if converged else None}


def _write(directory, rows, finished=False):
    directory.mkdir(parents=True)
    if finished:
        (directory / "sweep.json").write_text(json.dumps({"runs": rows, "pairs": []}))
    else:
        (directory / "runs.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))


def test_only_the_runs_of_every_case_and_their_statistics(tmp_path, capsys):
    # case a: two slices, 0..9 at j3 0 and 0..4 at j3 30; case b stopped after 8 runs at j3 0
    _write(tmp_path / "a0", [_row(0.0, p, True, t=1.002 + 0.1 * p, mm=0.102 + 0.1 * p) for p in range(10)],
           finished=True)
    _write(tmp_path / "a1", [_row(30.0, p, p != 2) for p in range(5)])
    _write(tmp_path / "b0", [_row(0.0, p, p != 3, t=1.002 + 0.1 * p, mm=0.152 + 0.1 * p) for p in range(8)])
    runs = {"a": {**cases.load_runs(tmp_path / "a0"), **cases.load_runs(tmp_path / "a1")},
            "b": cases.load_runs(tmp_path / "b0")}
    keys = cases.shared(runs)
    assert keys == [(0.0, p, "none") for p in range(8)]
    table = cases.summary(runs, keys)
    # a: 8 of 8 converged; times 1.002 .. 1.702 s: median 1.352, q1 1.177, q3 1.527, p90 1.632;
    # errors 0.102 .. 0.802 mm: median 0.452, q1 0.277, q3 0.627, p90 0.732
    assert "| a | 0 | 8 / 8 (100.0 %) | 1.35 [1.18, 1.53] | 1.63 | 1.70 | 0.45 [0.28, 0.63] | 0.73 | 0.80 | - |" in table
    assert "| b | 0 | 7 / 8 (87.5 %) |" in table and "| 1 timeout |" in table
    diff = cases.against_first(runs, keys)
    assert "| b | 7 | +0.050, +0.050 | +0.000, +0.000 | j3 0 pair 3 (a) |" in diff
    assert cases.main(["--case", "a", str(tmp_path / "a0"), str(tmp_path / "a1"), "--case", "b", str(tmp_path / "b0"),
                       "--md", str(tmp_path / "out.md")]) == 0
    outcomes = cases.outcomes(runs, keys)
    assert "| a | 0 | 8 | 8 | **0** (0) | 0 | 0 | **0** | - |" in outcomes
    assert "| b | 0 | 8 | 7 | **0** (0) | 0 | 1 | **0** | - |" in outcomes
    assert capsys.readouterr().out.strip() == (tmp_path / "out.md").read_text().strip() == \
        f"{table}\n\n{outcomes}\n\n{diff}"


def test_cases_that_share_no_run(tmp_path):
    _write(tmp_path / "a", [_row(0.0, 0, True)])
    _write(tmp_path / "b", [_row(0.0, 1, True)])
    assert cases.main(["--case", "a", str(tmp_path / "a"), "--case", "b", str(tmp_path / "b")]) == 2


def test_how_each_run_ended_converged_near_or_far_halted_or_timed_out(tmp_path, capsys):
    rows = [_row(0.0, 0, True, mm=0.8),
            dict(_row(0.0, 1, True, mm=5.5), servo_state="RUNNING",
                 servo_detail="not converged: target confidence 0.50 (below 1): coarse: ring outline"),
            dict(_row(0.0, 2, True, mm=3.2), servo_state="CONVERGED"),
            dict(_row(0.0, 3, False), reason="feature_lost", servo_state="HALTED_FEATURE_LOST",
                 servo_detail="target lost: ambiguous: 2 rings match in both images"),
            dict(_row(0.0, 4, False), servo_state="HALTED_NO_PROGRESS", servo_detail="the error did not fall"),
            dict(_row(0.0, 5, False, mm=1.8), initial_error_mm=0.7),     # an older sweep's row: moved away
            dict(_row(0.0, 6, False, mm=1.7), reason="feature_lost", initial_error_mm=0.7)]   # halted, 1 mm
    _write(tmp_path / "a", rows)
    runs = {"a": cases.load_runs(tmp_path / "a")}
    keys = cases.shared(runs)
    assert [cases.outcome(runs["a"][k]) for k in keys] == [
        "converged", "converged far", "converged far", "halted", "halted", "timeout", "halted"]
    assert cases.outcome(runs["a"][keys[2]], mm=4.0) == "converged"
    table = cases.outcomes(runs, keys)
    assert "| a | 0 | 7 | 1 | **2** (1) | 3 | 1 | **1** | 2 HALTED_FEATURE_LOST, 1 HALTED_NO_PROGRESS |" in table
    each = cases.run_rows(runs, keys)
    assert ("| a | 0 | 1 | none | **converged far** | 0.10 | 5.50 | RUNNING: not converged: target "
            "confidence 0.50 (below 1): coarse: ring outline |") in each
    assert "| a | 0 | 3 | none | halted | 0.10 | 0.50 | HALTED_FEATURE_LOST: target lost: ambiguous" in each
    assert "| a | 0 | 5 | none | timeout | 0.10 | 1.80 | - |" in each
    assert cases.main(["--case", "a", str(tmp_path / "a"), "--runs", "--converged-mm", "6"]) == 0
    out = capsys.readouterr().out
    assert "**converged, > 6 mm**" in out and "| a | 0 | 7 | 3 | **0** (0) |" in out and each.splitlines()[2] in out
