"""The graph sweep beside the in-process sweep over the same pairs (issue 8): per j3 and
condition the convergence of each, how often they agree, times to converge and final errors.

    python -m lvs_ros.experiments.compare --graph out/sweep_graph --model out/sweep_model [--md OUT]

Each of --graph and --model is a directory of `lvs sweep` outputs (sweep.json), searched
recursively; runs are paired by (j3, pair, condition).
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys

import numpy as np


def load_runs(root) -> dict:
    runs = {}
    for path in sorted(pathlib.Path(root).rglob("sweep.json")):
        for r in json.loads(path.read_text())["runs"]:
            if r["method"] == "lvs":
                runs[(r["j3_deg"], r["pair"], r["condition"])] = r
    return runs


def quartiles(values) -> str:
    v = np.array([x for x in values if x is not None], dtype=float)
    if len(v) == 0:
        return "-"
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return f"{med:.2f} [{q1:.2f}, {q3:.2f}]"


def compare(graph: dict, model: dict) -> str:
    keys = sorted(set(graph) & set(model))
    lines = ["| j3 [deg] | condition | runs | graph converged | model converged | agree | "
             "graph time [s] | model time [s] | graph final 3-D [mm] | graph failures |",
             "|---:|---|---:|---:|---:|---:|---|---|---|---|"]
    groups: dict = {}
    for k in keys:
        groups.setdefault((k[0], k[2]), []).append(k)
        groups.setdefault(("all", k[2]), []).append(k)
        groups.setdefault(("all", "all"), []).append(k)
    order = sorted(groups, key=lambda g: (g[0] == "all", g[0] if g[0] != "all" else 0, g[1] == "all", g[1]))
    for g in order:
        ks = groups[g]
        gc = [graph[k] for k in ks if graph[k]["converged"]]
        mc = [model[k] for k in ks if model[k]["converged"]]
        agree = sum(graph[k]["converged"] == model[k]["converged"] for k in ks)
        fails: dict = {}
        for k in ks:
            if not graph[k]["converged"]:
                fails[graph[k]["reason"]] = fails.get(graph[k]["reason"], 0) + 1
        j3 = g[0] if g[0] == "all" else f"{g[0]:g}"
        lines.append(f"| {j3} | {g[1]} | {len(ks)} | {len(gc)} ({100 * len(gc) / len(ks):.1f} %) | "
                     f"{len(mc)} ({100 * len(mc) / len(ks):.1f} %) | {agree} ({100 * agree / len(ks):.1f} %) | "
                     f"{quartiles(r['time_to_converge_s'] for r in gc)} | "
                     f"{quartiles(r['time_to_converge_s'] for r in mc)} | "
                     f"{quartiles(r['final_error_mm'] for r in gc)} | "
                     + (", ".join(f"{n} {c}" for n, c in sorted(fails.items())) or "-") + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lvs_ros.experiments.compare", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--graph", required=True)
    ap.add_argument("--model", required=True)
    ap.add_argument("--md", help="write the table here too")
    args = ap.parse_args(argv)
    graph, model = load_runs(args.graph), load_runs(args.model)
    if not set(graph) & set(model):
        print("no shared runs", file=sys.stderr)
        return 2
    table = compare(graph, model)
    print(table)
    if args.md:
        pathlib.Path(args.md).write_text(table + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
