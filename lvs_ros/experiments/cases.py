"""Several graph sweeps of the same pairs side by side (e.g. a lens calibrated, uncalibrated,
no lens): per case the convergence rate, the time to converge and the final 3-D error, over
the runs every case has; then each case against the first, pair by pair.

    python -m lvs_ros.experiments.cases --case calibrated DIR... --case uncalibrated DIR... \
        [--md OUT]

Each case is one or more directories of `lvs sweep` outputs (searched recursively, sweep.json
or the runs.jsonl of a sweep stopped early; experiments.compare.load_runs); runs are matched by
(j3, pair, condition) and only the runs present in every case are counted, so that a sweep
stopped early compares like with like. Times and errors are over each case's converged runs:
median [q1, q3], the 90th percentile and the largest.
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
    text = summary(cases, keys) + ("\n\n" + against_first(cases, keys) if len(cases) > 1 else "")
    return report(text, args.md)


if __name__ == "__main__":
    sys.exit(main())
