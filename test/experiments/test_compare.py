"""experiments.compare: graph and model runs paired by (j3, pair, condition), from finished
sweeps (sweep.json) and from a sweep's runs.jsonl, with --within's stricter verdict."""
import json

from lvs_ros.experiments import compare


def _row(pair, converged, t=1.0, mm=0.5, **extra):
    return {"j3_deg": 0.0, "pair": pair, "condition": "none", "method": "lvs", "converged": converged,
            "reason": "converged" if converged else "timeout", "final_error_px": 0.1 if converged else 2.0,
            "final_error_mm": mm, "time_to_converge_s": t if converged else None, **extra}


def test_pairs_runs_from_sweep_json_and_runs_jsonl(tmp_path):
    (tmp_path / "model").mkdir()
    (tmp_path / "model" / "sweep.json").write_text(json.dumps({
        "runs": [_row(0, True), _row(1, True, t=3.2), _row(2, True)],
        "pairs": [{"j3_deg": 0.0, "pair": p, "tip_visible": {"target": [1.0, 0.95]}} for p in range(3)]}))
    (tmp_path / "graph").mkdir()
    rows = [_row(0, True, max_velocity_ratio=0.3, max_command_ratio=0.3, limit_violations=0),
            _row(1, True, t=2.9, max_velocity_ratio=0.5, max_command_ratio=0.4, limit_violations=0),
            _row(2, False, max_velocity_ratio=0.2, max_command_ratio=0.2, limit_violations=1)]
    (tmp_path / "graph" / "runs.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    graph = compare.load_runs(tmp_path / "graph", within=3.0)
    model = compare.load_runs(tmp_path / "model", within=3.0)
    assert sorted(graph) == sorted(model) == [(0.0, p, "none") for p in range(3)]
    assert not model[(0.0, 1, "none")]["converged"]          # converged, but after 3 s
    assert graph[(0.0, 1, "none")]["converged"]
    table = compare.compare(graph, model)
    assert "| all | all | 3 | 2 (66.7 %) | 2 (66.7 %) | 1 (33.3 %) |" in table
    limits = compare.limits_record(graph)
    assert "0.5000" in limits and "0.4000" in limits and "limit 1" in limits
    diff = compare.differences(graph, model, compare.load_pairs(tmp_path / "model"))
    assert "| 0 | 1 | none |" in diff and "| 0 | 2 | none |" in diff and "[1.0, 0.95]" in diff
    assert "| 0 | 0 | none |" not in diff
