"""`lvs bench --quick`: a well-formed bench.json, report and figures (structure and counts, not
timing). Starts the node graph twice for a few seconds: about 20 s."""
import json

from lvs_ros.cli import bench

NODES = {"stereo_camera", "blob_tracker", "binocular_space", "lvs_controller", "hoap1_bridge", "monitor"}


def check_run(r, mode):
    assert r["ok"], r.get("error")
    assert r["mode"] == mode and r["published"] > 0 and r["expected"] > 0
    assert 0 <= r["lost"] <= r["published"] and r["loss"] == r["lost"] / r["published"]
    lat = r["latency_ms"][r["headline"]]
    assert lat["n"] > 0 and lat["p50"] <= lat["p99"] <= lat["max"]
    assert len(r["latency_samples_ms"]) == lat["n"]
    cpu = r["cpu"]["process_pct"]
    assert set(cpu) <= NODES and "monitor" in cpu and "stereo_camera" in cpu
    assert all(v is not None and v >= 0 for v in cpu.values())
    assert r["cpu"]["window_s"] > 0 and len(r["cpu"]["loadavg_end"]) == 3


def test_quick_bench_writes_json_report_and_figures(tmp_path):
    out, fig = tmp_path / "bench", tmp_path / "fig"
    assert bench.main(["--quick", "--out", str(out), "--figures", str(fig)]) == 0
    doc = json.loads((out / "bench.json").read_text())
    meta = doc["meta"]
    assert meta["quick"] and meta["failed_runs"] == 0 and meta["machine"]["nproc"] >= 1
    assert meta["sections"] == list(bench.SECTIONS)

    [run] = doc["pipeline"]
    check_run(run, "pipeline")
    assert set(run["cpu"]["process_pct"]) == NODES
    assert run["commanded"] > 0 and run["features"] >= run["commanded"] and run["both_found"] > 0
    assert run["status"]["finite_error"] > 0           # the paused controller still computes V - V_d
    for stage in ("camera_out", "features_out", "binocular_out", "command_out", "command_received"):
        assert run["latency_ms"][stage]["n"] == run["commanded"]
    assert run["latency_ms"]["camera_out"]["p50"] <= run["latency_ms"]["command_received"]["p50"]
    assert run["node_totals"]["stereo_camera"] >= run["published"]

    [lever] = doc["levers"]["transport_only"]
    check_run(lever, "transport")
    assert lever["both_images"] > 0 and lever["lever"]

    control = doc["control"]
    assert {"lvs", "ibvs", "pbvs", "ibvs_cold", "pbvs_cold", "lvs_servo_step", "lvs_law"} <= set(control["methods"])
    assert all(t["median_s"] > 0 and t["min_s"] <= t["median_s"] <= t["max_s"] for t in control["methods"].values())
    assert all(v > 0 for v in control["ratio_to_lvs"].values()) and control["observations"] > 0

    assert doc["fit"]["fit_3dof"]["points"] > 0 and doc["fit"]["fit_4dof"]["nodes"] > 0
    [size] = doc["tracking_growth"]
    assert size["found"] == [True] * 4 and size["image_bytes"] > size["pixels"] * 3
    # the still pair stays in the window tracker's windows: the timed runs never fell back
    assert size["full_searches_in_window_runs"] == 0 and size["track_pair_full"]["median_s"] > 0
    assert size["encode_one"]["median_s"] > 0 and size["decode_one"]["median_s"] > 0

    report = (out / "report.md").read_text()
    assert report.startswith("# lvs bench")
    for heading in ("## Pipeline", "## Transport levers", "## Control law", "## Fits", "## Per-frame cost"):
        assert heading in report
    assert report.count("| 320x240 @ 30 Hz |") == 1
    assert meta["figures"] and all((fig / name).stat().st_size > 1000 for name in meta["figures"])
