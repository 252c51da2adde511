"""Several graph sweeps of the same pairs side by side (e.g. a lens calibrated, uncalibrated,
no lens): per case the convergence rate, the time to converge and the final 3-D error, over
the runs every case has; then each case against the first, pair by pair.

    python -m lvs_ros.experiments.cases --case calibrated DIR... --case uncalibrated DIR... \
        [--converged-mm MM] [--runs] [--md OUT]

Each case is one or more directories of `lvs sweep` outputs (searched recursively, sweep.json
or the runs.jsonl of a sweep stopped early; experiments.compare.load_runs); runs are matched by
(j3, pair, condition) and only the runs present in every case are counted, so that a sweep
stopped early compares like with like. Times and errors are over each case's converged runs:
median [q1, q3], the 90th percentile and the largest.

Then how each run ended: converged in the image within --converged-mm (3 mm) of the target in
3-D, converged in the image but farther (a wrong or coarse feature: with how many of those
the servo itself reported CONVERGED), halted (the servo's HALTED_* state and its reason), or
timed out, and how many ended farther from the target than they started (the servo followed
something else); --runs adds one row per run with the servo's last state and its detail (the reason).
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from .compare import load_runs, quartiles, report


def shared(cases: dict[str, dict]) -> list:
    """The (j3, pair, condition) keys every case ran, sorted."""
    keys = None
    for runs in cases.values():
        keys = set(runs) if keys is None else keys & set(runs)
    return sorted(keys or ())


def _spread(values) -> str:
    v = np.array([x for x in values if x is not None], dtype=float)
    if len(v) == 0:
        return "- | - | -"
    return f"{quartiles(v)} | {np.percentile(v, 90):.2f} | {v.max():.2f}"


def _failures(rows) -> str:
    counts: dict = {}
    for r in rows:
        if not r["converged"]:
            counts[r["reason"]] = counts.get(r["reason"], 0) + 1
    return ", ".join(f"{n} {c}" for c, n in sorted(counts.items())) or "-"


CONVERGED_MM = 3.0      # [mm] a run converged in the image farther than this from the target is wrong


def servo_state(row: dict) -> str:
    """The servo's last state of a run ('' where the sweep did not record it)."""
    if row.get("servo_state"):
        return row["servo_state"]
    return "HALTED_FEATURE_LOST" if row["reason"] == "feature_lost" else ""


def outcome(row: dict, mm: float = CONVERGED_MM) -> str:
    """converged | converged far (converged in the image, more than mm [mm] from the target in
    3-D) | halted (the servo's last state is a HALTED_* one) | timeout."""
    if row["converged"]:
        return "converged" if row["final_error_mm"] <= mm else "converged far"
    return "halted" if servo_state(row).startswith("HALTED") else "timeout"


MOVED_AWAY_MM = 1.0     # [mm] past the tracker's sub-millimetre jitter and the rows' rounding


def moved_away(row: dict) -> bool:
    """The run ended more than MOVED_AWAY_MM farther from the target in 3-D than it started:
    the servo followed something else."""
    start, end = row.get("initial_error_mm"), row["final_error_mm"]
    return start is not None and end is not None and end > start + MOVED_AWAY_MM


def _halts(rows) -> str:
    counts: dict = {}
    for r in rows:
        if outcome(r) == "halted":
            counts[servo_state(r)] = counts.get(servo_state(r), 0) + 1
    return ", ".join(f"{n} {state}" for state, n in sorted(counts.items())) or "-"


def outcomes(cases: dict[str, dict], keys: list, mm: float = CONVERGED_MM) -> str:
    """One row per case and j3 (then all j3): how the runs ended (outcome), the runs that
    converged in the image farther than mm from the target with how many of them the servo
    reported CONVERGED, the runs that ended farther from the target than they started
    (moved_away), the halts by state (run_rows gives each one's reason)."""
    lines = [f"| case | j3 [deg] | runs | converged, <= {mm:g} mm | **converged, > {mm:g} mm** (servo CONVERGED) | "
             f"halted | timed out | **ended > {MOVED_AWAY_MM:g} mm farther than it started** | halts by state |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---|"]
    j3s = sorted({k[0] for k in keys})
    for name, runs in cases.items():
        for j3 in [*j3s, "all"] if len(j3s) > 1 else j3s:
            rows = [runs[k] for k in keys if j3 == "all" or k[0] == j3]
            ends = [outcome(r, mm) for r in rows]
            far = [r for r, e in zip(rows, ends) if e == "converged far"]
            said = sum(servo_state(r) == "CONVERGED" for r in far)
            label = j3 if j3 == "all" else f"{j3:g}"
            lines.append(f"| {name} | {label} | {len(rows)} | {ends.count('converged')} | **{len(far)}** ({said}) | "
                         f"{ends.count('halted')} | {ends.count('timeout')} | **{sum(map(moved_away, rows))}** | "
                         f"{_halts(rows)} |")
    return "\n".join(lines)


def _number(value, fmt: str) -> str:
    return "-" if value is None else fmt.format(value)


def run_rows(cases: dict[str, dict], keys: list, mm: float = CONVERGED_MM) -> str:
    """One row per case and run: its outcome, final image and 3-D errors, the servo's last
    state and detail."""
    lines = ["| case | j3 [deg] | pair | condition | outcome | final image error [px] | final 3-D error [mm] | "
             "servo's last state: detail |", "|---|---:|---:|---|---|---:|---:|---|"]
    for name, runs in cases.items():
        for k in keys:
            r = runs[k]
            end = outcome(r, mm)
            state = servo_state(r) + (f": {r['servo_detail']}" if r.get("servo_detail") else "")
            lines.append(f"| {name} | {k[0]:g} | {k[1]} | {k[2]} | {'**' + end + '**' if end == 'converged far' else end} | "
                         f"{_number(r['final_error_px'], '{:.2f}')} | {_number(r['final_error_mm'], '{:.2f}')} | "
                         f"{state or '-'} |")
    return "\n".join(lines)


def summary(cases: dict[str, dict], keys: list) -> str:
    """One row per case and j3 (then all j3): converged, time, final 3-D error, failures."""
    lines = ["| case | j3 [deg] | converged | time to converge [s]: median [q1, q3] | p90 | largest | "
             "final 3-D error [mm]: median [q1, q3] | p90 | largest | failures |",
             "|---|---:|---:|---|---:|---:|---|---:|---:|---|"]
    j3s = sorted({k[0] for k in keys})
    for name, runs in cases.items():
        for j3 in [*j3s, "all"] if len(j3s) > 1 else j3s:
            rows = [runs[k] for k in keys if j3 == "all" or k[0] == j3]
            ok = [r for r in rows if r["converged"]]
            label = j3 if j3 == "all" else f"{j3:g}"
            lines.append(f"| {name} | {label} | {len(ok)} / {len(rows)} ({100 * len(ok) / len(rows):.1f} %) | "
                         f"{_spread(r['time_to_converge_s'] for r in ok)} | "
                         f"{_spread(r['final_error_mm'] for r in ok)} | {_failures(rows)} |")
    return "\n".join(lines)


def against_first(cases: dict[str, dict], keys: list) -> str:
    """Each other case minus the first, over the runs converged in both: the final 3-D error
    and the time to converge (median and the largest in size), and the runs where one
    converged and the other did not."""
    (first, base), *others = cases.items()
    lines = [f"| case - {first} | converged in both | final 3-D error [mm]: median, largest | "
             "time to converge [s]: median, largest | converged in one only |", "|---|---:|---|---|---|"]
    for name, runs in others:
        both = [k for k in keys if runs[k]["converged"] and base[k]["converged"]]
        one = [k for k in keys if runs[k]["converged"] != base[k]["converged"]]
        cells = []
        for field in ("final_error_mm", "time_to_converge_s"):
            d = np.array([runs[k][field] - base[k][field] for k in both], dtype=float)
            cells.append(f"{np.median(d):+.3f}, {d[np.argmax(np.abs(d))]:+.3f}" if len(d) else "-")
        only = ", ".join(f"j3 {k[0]:g} pair {k[1]} ({name if runs[k]['converged'] else first})" for k in one)
        lines.append(f"| {name} | {len(both)} | {cells[0]} | {cells[1]} | {only or '-'} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lvs_ros.experiments.cases", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", nargs="+", action="append", required=True, metavar=("NAME", "DIR"),
                    help="a case's name and its sweep directories")
    ap.add_argument("--converged-mm", type=float, default=CONVERGED_MM,
                    help="a run converged in the image farther than this from the target [mm] is "
                         "counted apart (default: %(default)s)")
    ap.add_argument("--runs", action="store_true", help="one row per run too")
    ap.add_argument("--md", help="write the tables here too")
    args = ap.parse_args(argv)
    cases = {}
    for name, *dirs in args.case:
        if not dirs:
            ap.error(f"--case {name}: no directory")
        runs: dict = {}
        for d in dirs:
            runs.update(load_runs(d))
        cases[name] = runs
    keys = shared(cases)
    if not keys:
        print("no runs shared by every case", file=sys.stderr)
        return 2
    tables = [summary(cases, keys), outcomes(cases, keys, args.converged_mm)]
    if len(cases) > 1:
        tables.append(against_first(cases, keys))
    if args.runs:
        tables.append(run_rows(cases, keys, args.converged_mm))
    text = "\n\n".join(tables)
    return report(text, args.md)


if __name__ == "__main__":
    sys.exit(main())
