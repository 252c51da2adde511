"""Graph sweep runs read at other convergence thresholds: `python3 criterion.py RUNS.jsonl`.

A runs.jsonl of `lvs sweep --graph` whose rows carry image_errors_px (the tracked image error of
every frame): how many runs converge at 0.5 and 1.0 px (held for 0.3 s, as the graph session
holds it: 10 frames of integer-ns stamps, started within 3 s), their final 3-D errors, those
over 3 mm, and how the others ended."""
import json, sys, statistics
path = sys.argv[1]
rows = [json.loads(l) for l in open(path)]
def conv_time(series, px, hold=0.3, limit=3.0):
    below = None
    for t, e in series:
        if e is not None and e < px:
            if below is None: below = t
            # the session holds on integer-ns stamps (9 frames of 33333333 ns fall short of 0.3 s): 10 frames
            if t - below >= hold + 1e-3 and below <= limit: return below
        else:
            below = None
    return None
for px in (0.5, 1.0):
    ok = [r for r in rows if r.get("image_errors_px") is not None and conv_time(r["image_errors_px"], px) is not None]
    mm = [r["final_error_mm"] for r in ok]
    far = [r for r in ok if r["final_error_mm"] > 3.0]
    print(f"criterion {px} px: {len(ok)}/{len(rows)} converged within 3 s; final mm median {statistics.median(mm) if mm else None}, "
          f"max {max(mm) if mm else None}; >3 mm: {[(r['j3_deg'], r['pair'], r['final_error_mm']) for r in far]}")
halted_start = [r for r in rows if r["reason"] == "feature_lost" and r["max_command_ratio"] == 0.0]
print("halted before any command:", len(halted_start), "halted later:", sum(r["reason"] == "feature_lost" for r in rows) - len(halted_start))
print("recorded converged:", sum(r["converged"] for r in rows), "timeouts:", sum(r["reason"] == "timeout" for r in rows))
print("servo CONVERGED but > 3 mm:", [(r['j3_deg'], r['pair'], r['final_error_mm'], r['reason']) for r in rows if r['servo_state'] == 'CONVERGED' and r['final_error_mm'] > 3])
