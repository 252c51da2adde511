"""A target must be a point the leg can reach (blob_tracker's target_reach_margin), in the
simulated graph (lvs demo, lockstep simulated time): the two photo-sweep runs whose true
target failed the ring's shape test and whose servo followed the decoy ring (docs/sweep.md,
"Why two photo-scene runs moved away from the target") now halt with the reach reason and
never move toward the decoy; a photo run whose target is found still converges."""
import json
import math

import pytest
import subprocess

from ros_helpers import executable

MARGIN = 0.03   # [m] target_reach_margin
# the sweep's options of those runs (figures/photo_sweep/wrong_target/scripts/repro.sh)
SWEEP = ["--j3", "0", "--seconds", "3.3", "--rate", "30", "--adaptive-gain",
         "--background", "skimage:astronaut", "--distractors", "default", "--camera-effects", "realistic",
         "-p", "blob_tracker.robust:=true", "-p", "blob_tracker.tip_hsv_low:=[21,190,100]",
         "-p", "blob_tracker.tip_hsv_high:=[33,255,255]", "-p", "blob_tracker.target_hsv_low:=[176,200,80]",
         "-p", "blob_tracker.target_hsv_high:=[4,255,255]", "-p", "blob_tracker.tip_prior_radius:=25",
         "-p", "lvs_controller.gain:=4.0",
         # the runs as they were: the true ring not parted on its chroma (the real_scene layer's
         # bead_contrast finds it in both and the decoy is then no candidate to refuse)
         "-p", "blob_tracker.bead_contrast:=0",
         # at 320 x 240, as the sweep ran them, with the layer's pixel sizes at that width
         "-p", "stereo_camera.width:=320", "-p", "stereo_camera.height:=240", "-p", "blob_tracker.row_tolerance:=4.0",
         "-p", "blob_tracker.min_separation:=20.0", "-p", "blob_tracker.target_max_jump:=30.0"]
# j3 = 0, pairs 1 and 4 of `lvs sweep --pairs 100`: start joints [deg], target [m]
DECOY_RUNS = {"pair 1": ("6.8574,55.633,87.3956", "0.173501,0.030205,-0.068517"),
              "pair 4": ("12.2032,22.4622,57.5417", "0.149503,-0.016145,-0.032617")}


def demo(tmp_path, *args) -> dict:
    summary = tmp_path / "summary.json"
    out = subprocess.run([str(executable("lvs")), "demo", "--no-progress", "--summary", str(summary),
                          "--log-dir", str(tmp_path / "logs"), "--plot", str(tmp_path / "t.png"), *args],
                         capture_output=True, text=True, timeout=900)
    # (exit 1 when a run does not converge: the summary says how each ended)
    assert summary.exists(), out.stdout + out.stderr
    return json.loads(summary.read_text())


def decoy_ring():
    """base_link [m] of the `default` distractor preset's ring (sim.dressing)."""
    from lvs_ros.core.kinematics import LegEyeModel
    from lvs_ros.core.urdf_model import load_robot
    from lvs_ros.core import tip_prior
    from lvs_ros.sim.dressing import distractor_preset
    model = LegEyeModel(load_robot("hoap1"))
    marker = tip_prior.marker_radius(model)
    ring, = (d for d in distractor_preset("default", model, marker, 2.0 * marker) if d.shape == "ring")
    return ring.xyz


@pytest.mark.parametrize("run", sorted(DECOY_RUNS))
def test_a_run_that_followed_the_decoy_ring_halts_with_the_reach_reason(tmp_path, run):
    start, target = DECOY_RUNS[run]
    r, = demo(tmp_path, f"--start={start}", f"--target-xyz={target}", *SWEEP,
              "-p", f"blob_tracker.target_reach_margin:={MARGIN}")["runs"]
    decoy = decoy_ring()
    tips = [p[1:] for p in r["trajectory"]]
    # never a step toward the decoy ring (within the sim's settling), nor away from the target
    assert min(math.dist(p, decoy) for p in tips) >= math.dist(tips[0], decoy) - 2e-3, r["final_detail"]
    assert r["final_error_mm"] <= r["initial_error_mm"] + 2.0, r["final_detail"]
    # halted on the decoy ring, with the reason (the tip's may be beside it)
    assert r["final_state"] == "HALTED_FEATURE_LOST", r["final_detail"]
    assert "target lost: a ring at (" in r["final_detail"], r["final_detail"]
    assert f"m beyond the leg's reach (target_reach_margin {MARGIN:g} m)" in r["final_detail"]


def test_a_photo_run_whose_target_is_found_converges_with_the_rule_on(tmp_path):
    r, = demo(tmp_path, "--j3", "30", "--seconds", "10", "--background", "skimage:chelsea",
              "-p", "blob_tracker.robust:=true", "-p", "blob_tracker.tip_hsv_low:=[21,190,100]",
              "-p", "blob_tracker.tip_hsv_high:=[33,255,255]", "-p", "blob_tracker.target_hsv_low:=[176,200,80]",
              "-p", "blob_tracker.target_hsv_high:=[4,255,255]",
              "-p", f"blob_tracker.target_reach_margin:={MARGIN}")["runs"]
    assert r["final_state"] == "CONVERGED" and r["final_error_px"] < 0.5, r
    assert r["final_error_mm"] < 1.5 and r["time_to_converge_s"] <= 3.0, r
