"""The graph sweep beside the in-process sweep over the same pairs: per j3 and
condition the convergence of each, how often they agree, times to converge and final errors.

    python -m lvs_ros.experiments.compare --graph out/sweep_graph --model out/sweep_model \
        [--within 3] [--md OUT]

Each of --graph and --model is a directory of `lvs sweep` outputs (sweep.json), searched
recursively; runs are paired by (j3, pair, condition). --within S: a run counts as converged
only if its hold began within S seconds (run the sweeps with a time limit of S plus the
hold). Below the table: the graph's joint-limit record (largest velocity
and command over the URDF limit, frames past a position limit) and every run where the two
differ or the graph failed, with how much of the tip marker the target leaves in sight.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys

import numpy as np


def _rows(root):
    """Every run row under root: sweep.json where a sweep finished, else its runs.jsonl (the
    rows of a sweep still running or stopped)."""
    for directory in sorted({p.parent for p in pathlib.Path(root).rglob("*")
                             if p.name in ("sweep.json", "runs.jsonl")}):
        if (directory / "sweep.json").exists():
            yield from json.loads((directory / "sweep.json").read_text())["runs"]
        else:
            for line in (directory / "runs.jsonl").read_text().splitlines():
                if line.strip():
                    yield json.loads(line)


def load_runs(root, within: float | None = None) -> dict:
    runs = {}
    for r in _rows(root):
        if r["method"] == "lvs":
            if within is not None and r["converged"] and r["time_to_converge_s"] > within + 1e-9:
                r = dict(r, converged=False, reason=f"converged after {within:g} s")
            runs[(r["j3_deg"], r["pair"], r["condition"])] = r
    return runs


def load_pairs(root) -> dict:
    pairs = {}
    for path in sorted(pathlib.Path(root).rglob("sweep.json")):
        for p in json.loads(path.read_text())["pairs"]:
            pairs[(p["j3_deg"], p["pair"])] = p
    return pairs


def limits_record(graph: dict) -> str:
    rows = [r for r in graph.values() if "max_velocity_ratio" in r]
    if not rows:
        return "joint limits: not recorded by these graph runs"
    return (f"joint limits over {len(rows)} graph runs: largest |velocity| / URDF limit "
            f"{max(r['max_velocity_ratio'] for r in rows):.4f} (true joint states), largest |command| / "
            f"limit {max(r['max_command_ratio'] for r in rows):.4f}, frames with a joint past a position "
            f"limit {sum(r['limit_violations'] for r in rows)}")


def differences(graph: dict, model: dict, pairs: dict) -> str:
    lines = ["| j3 [deg] | pair | condition | graph | model | target in sight (left, right) |",
             "|---:|---:|---|---|---|---|"]

    def outcome(r):
        if r["converged"]:
            return f"converged {r['time_to_converge_s']:.2f} s, {r['final_error_mm']:.2f} mm"
        return f"{r['reason']} ({r['final_error_px']} px, {r['final_error_mm']} mm)"
    for k in sorted(set(graph) & set(model)):
        g, m = graph[k], model[k]
        if g["converged"] and m["converged"]:
            continue
        seen = pairs.get((k[0], k[1]), {}).get("tip_visible", {}).get("target", "-")
        lines.append(f"| {k[0]:g} | {k[1]} | {k[2]} | {outcome(g)} | {outcome(m)} | {seen} |")
    return "\n".join(lines) if len(lines) > 2 else "(none)"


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
    ap.add_argument("--within", type=float, help="converged only if the hold began within this many s")
    ap.add_argument("--md", help="write the table here too")
    args = ap.parse_args(argv)
    graph, model = load_runs(args.graph, args.within), load_runs(args.model, args.within)
    if not set(graph) & set(model):
        print("no shared runs", file=sys.stderr)
        return 2
    table = (compare(graph, model) + "\n\n" + limits_record(graph) + "\n\nRuns that differ or fail:\n\n"
             + differences(graph, model, load_pairs(args.graph) or load_pairs(args.model)))
    return report(table, args.md)


def report(text: str, md=None) -> int:
    """Print the tables, and write them to the file md too when given; exit status 0."""
    print(text)
    if md:
        pathlib.Path(md).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
