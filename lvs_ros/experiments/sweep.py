"""The work of `lvs sweep` (lvs_ros/cli/sweep.py parses its arguments): the error conditions, the
seeded start/target pairs, the runs through the in-process model (core.simulate, worker
processes) or the node graph (experiments.graph_session), sweep.json, runs.jsonl, report.md and
the plots. One row builder for both loops."""
from __future__ import annotations

import dataclasses
import datetime
import json
import logging
import math
import multiprocessing
import os
import pathlib
import platform
import sys
import time

import numpy as np

from ..core import baselines, fit, simulate
from ..core.kinematics import LegEyeModel
from ..core.lvs_table import load_table
from ..core.urdf_model import load_robot, share_dir
from ..core.visibility import TipVisibility
from . import plotting

log = logging.getLogger(__name__)

KINDS = ("cam_diff", "cam_common", "joint_all", "joint_alt")
KIND_TITLES = {
    "cam_diff": "camera angles, differential (+e, -e, +e): vergence error 2e",
    "cam_common": "camera angles, common mode (+e, +e, +e)",
    "joint_all": "joint offsets on j0..j3, all +e",
    "joint_alt": "joint offsets on j0..j3, alternating (+e, -e, +e, -e)",
}
DEFAULT_J3_DEG = (0.0, 30.0, 45.0, 60.0)
DEFAULT_MAGNITUDES_DEG = (2.0, 5.0, 10.0)
QUICK_MAGNITUDES_DEG = (5.0,)


@dataclasses.dataclass(frozen=True)
class Condition:
    name: str
    kind: str                   # "none" or one of KINDS
    error_deg: float            # signed e
    camera_bias_deg: tuple
    joint_offsets_deg: tuple

    def errors(self, noise_px: float, round_pixels: bool) -> simulate.Errors:
        return simulate.Errors(camera_bias=tuple(math.radians(v) for v in self.camera_bias_deg),
                               joint_offsets=tuple(math.radians(v) for v in self.joint_offsets_deg),
                               pixel_noise=noise_px, round_pixels=round_pixels)


def conditions(magnitudes_deg) -> list[Condition]:
    out = [Condition("none", "none", 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0))]
    signed = sorted({s * m for m in magnitudes_deg for s in (-1.0, 1.0) if m != 0})
    patterns = {
        "cam_diff": lambda e: ((e, -e, e), (0.0,) * 4),
        "cam_common": lambda e: ((e, e, e), (0.0,) * 4),
        "joint_all": lambda e: ((0.0,) * 3, (e, e, e, e)),
        "joint_alt": lambda e: ((0.0,) * 3, (e, -e, e, -e)),
    }
    for kind in KINDS:
        for e in signed:
            cam, joint = patterns[kind](e)
            out.append(Condition(f"{kind}{e:+g}", kind, e, cam, joint))
    return out


# ---------- the work, one task per (j3, pair), in a worker process or in-process ----------
_W: dict = {}


def _init_worker(settings: dict) -> None:
    model = LegEyeModel(load_robot(settings["robot"]))
    table = load_table(settings["table"], model.robot.sha256)
    _W.clear()
    _W.update(settings)
    _W["model"] = model
    _W["controllers"] = {m: baselines.controller(m, model, table, gain=settings["gains"][m],
                                                 adaptive=settings.get("adaptive_gain", False))
                         for m in settings["methods"]}
    _W["conditions"] = [Condition(**c) for c in settings["conditions"]]
    _W["config"] = simulate.SimConfig(**settings["sim"])


def _clean(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def result_row(j3_deg: float, pair_index: int, condition: str, method: str, r, reason: str,
               detail: str | None = None) -> dict:
    """One run's row of sweep.json, from a core.simulate result or a graph_session.RunResult
    (both have converged, final/initial errors [px, mm], time_to_converge_s, duration_s)."""
    row = {"j3_deg": j3_deg, "pair": pair_index, "condition": condition, "method": method,
           "converged": r.converged, "reason": reason,
           "final_error_px": _clean(round(r.final_error_px, 4)),
           "final_error_mm": _clean(round(r.final_error_mm, 4)),
           "time_to_converge_s": None if r.time_to_converge_s is None else round(r.time_to_converge_s, 4),
           "duration_s": round(r.duration_s, 4),
           "initial_error_px": _clean(round(r.initial_error_px, 3)),
           "initial_error_mm": _clean(round(r.initial_error_mm, 3))}
    if detail is not None:
        row["detail"] = detail
    return row


def _run_task(task: tuple) -> list[dict]:
    j3_index, j3_deg, pair_index, start_joints, target = task
    out = []
    for ci, cond in enumerate(_W["conditions"]):
        errors = cond.errors(_W["noise_px"], _W["round"])
        seed = [int(_W["seed"]), j3_index, pair_index, ci]   # shared by the methods: paired runs
        for method in _W["methods"]:
            r = simulate.simulate(_W["model"], _W["controllers"][method], np.array(start_joints),
                                  math.radians(j3_deg), np.array(target), errors=errors,
                                  config=_W["config"], seed=int(np.random.SeedSequence(seed).generate_state(1)[0]))
            out.append(result_row(j3_deg, pair_index, cond.name, method, r, r.reason,
                                  None if r.converged else r.detail))
    return out


def _r_phi_psi_deg(rpp) -> list:
    """(r [m], phi [rad], psi [rad]) as [r, phi [deg], psi [deg]], rounded for the JSON."""
    return [round(rpp[0], 5)] + np.round(np.degrees(rpp[1:]), 3).tolist()


def _graph_rows(session, model, task: tuple, conds: list[Condition], time_limit: float):
    """The rows of one (j3, pair) task, run through the node graph (LVS only), each yielded as
    its run ends (a graph run takes seconds: the progress bar moves run by run)."""
    from ..experiments.scenarios import RunSpec
    j3_index, j3_deg, pair_index, start_joints, target = task
    for cond in conds:
        spec = RunSpec(math.radians(j3_deg), tuple(start_joints), tuple(target), f"pair {pair_index}",
                       tuple(math.radians(v) for v in cond.camera_bias_deg),
                       tuple(math.radians(v) for v in cond.joint_offsets_deg))
        r = session.run(spec, model, seconds=time_limit, hold=0.0)
        reason = "converged" if r.converged else (
            "feature_lost" if r.final_state == "HALTED_FEATURE_LOST" else "timeout")
        row = result_row(j3_deg, pair_index, cond.name, "lvs", r, reason, None if r.converged else
                         f"final state {r.final_state}, image error {r.final_error_px:.2f} px")
        row.update({"servo_state": r.final_state, "servo_detail": r.final_detail,
                    "halts": r.halts, "frames": r.frames, "wall_s": round(r.wall_s, 2),
                    "max_velocity_ratio": round(r.max_velocity_ratio, 5),
                    "max_command_ratio": round(r.max_command_ratio, 5),
                    "limit_violations": r.limit_violations,
                    # the tracked image error of every frame, [t [s], px] (None: a feature lost),
                    # so that another convergence criterion can be read off the run afterwards
                    "image_errors_px": [[round(t, 4), _clean(round(e, 3))] for t, e in r.image_errors]})
        yield row


# ---------- statistics and the report ----------
def _quartiles(values) -> dict | None:
    v = np.array([x for x in values if x is not None], dtype=float)
    if len(v) == 0:
        return None
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return {"median": float(med), "q1": float(q1), "q3": float(q3), "iqr": float(q3 - q1), "n": int(len(v))}


def aggregate(runs: list[dict], group_keys=("method", "condition", "j3_deg")) -> list[dict]:
    """Per group: success rate, reasons of failure, and quartiles over the converged runs of
    the final errors and the convergence time. j3_deg = 'all' pools the j3 values."""
    groups: dict = {}
    for r in runs:
        for j3 in (r["j3_deg"], "all"):
            groups.setdefault((r["method"], r["condition"], j3), []).append(r)
    out = []
    for (method, cond, j3), rs in groups.items():
        ok = [r for r in rs if r["converged"]]
        reasons: dict = {}
        for r in rs:
            if not r["converged"]:
                reasons[r["reason"]] = reasons.get(r["reason"], 0) + 1
        out.append({"method": method, "condition": cond, "j3_deg": j3, "n": len(rs), "converged": len(ok),
                    "success_rate": len(ok) / len(rs), "failures": reasons,
                    "final_error_mm": _quartiles(r["final_error_mm"] for r in ok),
                    "final_error_px": _quartiles(r["final_error_px"] for r in ok),
                    "time_to_converge_s": _quartiles(r["time_to_converge_s"] for r in ok)})
    return out


def _fmt_q(q, fmt="{:.2f}") -> str:
    if q is None:
        return "-"
    return f"{fmt.format(q['median'])} [{fmt.format(q['q1'])}, {fmt.format(q['q3'])}]"


def write_report(path: pathlib.Path, doc: dict) -> None:
    meta, summary = doc["meta"], doc["summary"]
    methods = meta["methods"]
    index = {(s["method"], s["condition"], s["j3_deg"]): s for s in summary}
    conds = [c["name"] for c in meta["conditions"]]
    j3s = meta["j3_deg"]
    L = []
    L.append("# lvs sweep: LVS vs IBVS vs PBVS under calibration errors\n")
    L.append(f"- command: `{meta['command']}`")
    L.append(f"- date: {meta['date']}; machine: {meta['machine']}; jobs: {meta['jobs']}; "
             f"wall time: {meta['wall_time_s']:.0f} s for {meta['runs']} runs")
    L.append(f"- robot `{meta['robot']}`, table `{meta['table']}`; camera {meta['camera']}")
    hidden = ""
    if meta.get("min_visible"):
        hidden = (f"targets leaving less than {meta['min_visible']:g} of the tip marker in sight of a "
                  "camera redrawn (hidden: " + ", ".join(
                      f"{j:g} deg: {r.get('hidden', 0)}" for j, r in zip(j3s, meta["rejected_by_reason"]))
                  + "); ")
    L.append(f"- pairs per j3: {meta['pairs']} (rejected draws per j3: "
             + ", ".join(f"{j:g} deg: {n}" for j, n in zip(j3s, meta["rejected_draws"])) + "); "
             + hidden + f"j3 = {', '.join(f'{j:g}' for j in j3s)} deg; seed {meta['seed']}")
    L.append("- gains [1/s]: " + ", ".join(f"{m.upper()} {meta['gains'][m]:g}" for m in methods)
             + f"; max velocity {meta['max_velocity']} rad/s; pixel noise {meta['noise_px']:g} px"
             + (", rounded to whole pixels" if meta["round"] else ""))
    sim = meta["sim"]
    L.append(f"- loop: T = {sim['frame_period']:.4f} s, {sim['delay_frames']} frame of delay, "
             f"{sim['substeps']} substep(s); converged = {'tracked' if meta.get('loop', '').startswith('node graph') else 'true'} "
             f"image error < {sim['converge_px']:g} px in "
             f"both images for {sim['converge_hold']:g} s; time limit {sim['time_limit']:g} s; diverged = "
             f"3-D error > {sim['diverge_factor']:g} x initial")
    L.append("- conditions: " + "; ".join(f"`{k}` {t}" for k, t in KIND_TITLES.items()))
    L.append("- statistics: success = converged; final errors and times are median [q1, q3] over "
             "the converged runs only; final errors [mm] are the true ones at the stop, final errors [px] "
             "the model's true ones or the graph's tracked ones.\n")

    L.append("## Success rate [%], all j3 pooled\n")
    L.append("| condition | " + " | ".join(f"{m.upper()} success" for m in methods) + " | "
             + " | ".join(f"{m.upper()} time [s]" for m in methods) + " |")
    L.append("|---|" + "---:|" * (2 * len(methods)))
    for c in conds:
        cells = [f"{100 * index[(m, c, 'all')]['success_rate']:.1f}" for m in methods]
        cells += [_fmt_q(index[(m, c, 'all')]["time_to_converge_s"]) for m in methods]
        L.append(f"| {c} | " + " | ".join(cells) + " |")
    L.append("")
    L.append("## Success rate [%] per j3\n")
    L.append("| condition | " + " | ".join(f"{m.upper()} j3={j:g}" for m in methods for j in j3s) + " |")
    L.append("|---|" + "---:|" * (len(methods) * len(j3s)))
    for c in conds:
        L.append(f"| {c} | " + " | ".join(f"{100 * index[(m, c, j)]['success_rate']:.0f}"
                                          for m in methods for j in j3s) + " |")
    L.append("")
    for j in list(j3s) + ["all"]:
        title = "all j3 pooled" if j == "all" else f"j3 = {j:g} deg"
        L.append(f"## Details, {title}\n")
        L.append("| condition | method | n | success % | final error [mm] | final error [px] | "
                 "time to converge [s] | failures |")
        L.append("|---|---|---:|---:|---|---|---|---|")
        for c in conds:
            for m in methods:
                s = index[(m, c, j)]
                fails = ", ".join(f"{k} {v}" for k, v in sorted(s["failures"].items())) or "-"
                L.append(f"| {c} | {m.upper()} | {s['n']} | {100 * s['success_rate']:.1f} | "
                         f"{_fmt_q(s['final_error_mm'], '{:.3f}')} | {_fmt_q(s['final_error_px'], '{:.3f}')} | "
                         f"{_fmt_q(s['time_to_converge_s'])} | {fails} |")
        L.append("")
    if meta.get("plots"):
        L.append("## Plots\n")
        for p in meta["plots"]:
            L.append(f"![{p}]({p})")
        L.append("")
    path.write_text("\n".join(L))


def write_plots(directory: pathlib.Path, doc: dict) -> list[str]:
    plt = plotting.pyplot()
    meta = doc["meta"]
    methods = meta["methods"]
    index = {(s["method"], s["condition"], s["j3_deg"]): s for s in doc["summary"]}
    conds = {c["name"]: c for c in meta["conditions"]}
    # distinct line styles and marker sizes, so that coinciding curves (often at 100 %) stay visible
    styles = {"lvs": ("tab:blue", "o", "-", 9), "ibvs": ("tab:orange", "s", "--", 6),
              "pbvs": ("tab:green", "^", ":", 5)}
    names = []

    def series(kind, method, j3, key):
        pts = sorted([(0.0, "none")] + [(c["error_deg"], n) for n, c in conds.items() if c["kind"] == kind])
        xs, ys = [], []
        for e, n in pts:
            s = index.get((method, n, j3))
            if s is None:
                continue
            if key == "success":
                xs.append(e)
                ys.append(100 * s["success_rate"])
            elif s["time_to_converge_s"] is not None:
                xs.append(e)
                ys.append(s["time_to_converge_s"]["median"])
        return xs, ys

    for fname, kinds, key, ylabel in (
            ("sweep_camera_errors.png", ("cam_diff", "cam_common"), "success", "success rate [%]"),
            ("sweep_joint_errors.png", ("joint_all", "joint_alt"), "success", "success rate [%]"),
            ("sweep_time.png", KINDS, "time", "median time to converge [s]")):
        ncols = min(2, len(kinds))
        nrows = math.ceil(len(kinds) / ncols)
        fig, axes = plt.subplots(nrows, ncols, figsize=(5.6 * ncols, 3.9 * nrows), squeeze=False)
        for ax, kind in zip(axes.flat, kinds):
            for m in methods:
                color, marker, ls, ms = styles.get(m, ("k", "x", "-", 6))
                xs, ys = series(kind, m, "all", key)
                ax.plot(xs, ys, marker=marker, color=color, ls=ls, ms=ms, label=f"{m.upper()} (all j3)", lw=2)
                for j3 in meta["j3_deg"]:
                    xs, ys = series(kind, m, j3, key)
                    ax.plot(xs, ys, color=color, lw=0.6, alpha=0.45)
            ax.set_title(KIND_TITLES[kind], fontsize=9)
            ax.set_xlabel("error e [deg]")
            ax.set_ylabel(ylabel)
            if key == "success":
                ax.set_ylim(-3, 103)
            ax.grid(True, alpha=0.4)
            ax.legend(fontsize=8)
        fig.suptitle(f"lvs sweep, {meta['pairs']} pairs per j3 (thin lines: each j3 of "
                     f"{', '.join(f'{j:g}' for j in meta['j3_deg'])} deg)", fontsize=10)
        fig.tight_layout()
        plotting.save(fig, directory / fname, dpi=90)
        names.append(fname)
    return names


def _display_path(path: pathlib.Path) -> str:
    """A path under the package's share directory (or the cwd) relative to it."""
    for root in (share_dir(), pathlib.Path.cwd()):
        try:
            return str(path.resolve().relative_to(root.resolve()))
        except ValueError:
            pass
    return str(path)


def _machine() -> str:
    name = platform.system()
    try:
        for line in pathlib.Path("/etc/os-release").read_text().splitlines():
            if line.startswith("PRETTY_NAME="):
                name = line.split("=", 1)[1].strip('"')
    except OSError:
        pass
    return f"{os.cpu_count()}-core {platform.machine()}, {name}, Python {platform.python_version()}"


def parse_pair_slice(text: str) -> tuple:
    """'START:STOP' (either may be empty) as (start, stop) of a slice; ValueError otherwise."""
    parts = text.split(":")
    if len(parts) != 2:
        raise ValueError(f"--pair-slice must be START:STOP, got {text!r}")
    return tuple(int(v) if v else None for v in parts)


def _draw_pairs(args, model: LegEyeModel, K) -> tuple[list[tuple], list[dict], list, list]:
    """Per j3, the seeded start/target pairs: (tasks, their documentation, rejected draws per
    j3, rejections by reason per j3). A task is (j3 index, j3 [deg], pair index, start
    joints [rad], target [m])."""
    pairs_doc, tasks, rejected, reasons = [], [], [], []
    sight = TipVisibility(model)
    for ji, j3_deg in enumerate(args.j3):
        rng = np.random.default_rng([args.seed, ji, int(round(j3_deg * 1000))])
        why: dict = {}
        pairs, rej = simulate.sample_pairs(model, math.radians(j3_deg), args.pairs, rng,
                                           fit.PAPER_SPHERICAL_REGION, args.min_distance_mm / 1000.0, K,
                                           min_visible=args.min_visible, rejections=why)
        rejected.append(rej)
        reasons.append(why)
        for pi, p in enumerate(pairs):
            camera_q = model.camera_angles(*model.fixation_angles(0.5 * (p.start_xyz + p.target_xyz)))
            seen = {"start": sight.fractions(p.start_joints, math.radians(j3_deg), camera_q),
                    "target": sight.fractions(p.target_joints, math.radians(j3_deg), camera_q)}
            tasks.append((ji, float(j3_deg), pi, p.start_joints.tolist(), p.target_xyz.tolist()))
            pairs_doc.append({"j3_deg": float(j3_deg), "pair": pi,
                              "start_deg": np.round(np.degrees(p.start_joints), 4).tolist(),
                              "start_xyz_m": np.round(p.start_xyz, 6).tolist(),
                              "target_xyz_m": np.round(p.target_xyz, 6).tolist(),
                              "start_r_phi_psi": _r_phi_psi_deg(p.start_rpp),
                              "target_r_phi_psi": _r_phi_psi_deg(p.target_rpp),
                              "tip_visible": {k: [round(v, 3) for v in lr] for k, lr in seen.items()}})
    return tasks, pairs_doc, rejected, reasons


def _select_tasks(args, tasks: list, pairs_doc: list) -> tuple[list, list]:
    """--pair-slice keeps those pairs (drawn as for all of --pairs); --by-pair orders the tasks
    pair by pair over every j3."""
    if args.pair_slice:
        lo, hi = parse_pair_slice(args.pair_slice)
        keep = set(range(args.pairs)[slice(lo, hi)])
        tasks = [t for t in tasks if t[2] in keep]
        pairs_doc = [d for d in pairs_doc if d["pair"] in keep]
    if args.by_pair:
        tasks = sorted(tasks, key=lambda t: (t[2], t[0]))
    return tasks, pairs_doc


def _progress_bar(args, n_runs: int):
    """tqdm over the runs on stderr (a terminal, or --progress; never with -q); None without tqdm."""
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover
        return None
    return tqdm(total=n_runs, desc="sweep", unit="run", smoothing=0.05,
                disable=(not sys.stderr.isatty() and not args.progress) or not log.isEnabledFor(logging.INFO))


def graph_overrides(args, table_path: pathlib.Path) -> dict[str, dict]:
    """{node: {parameter: value}} of a graph sweep: the controller's gain, table and adaptive
    gain, the scene options (cli.scene_args), the camera options (cli.cameras), then -p's
    NODE.PARAM:=VALUE, which win over all the others."""
    from .cameras import merged
    overrides = {"lvs_controller": {"gain": args.lvs_gain, "table": str(table_path),
                                    "adaptive_gain": bool(args.adaptive_gain)}}
    if getattr(args, "stereo_scene", None):
        overrides["stereo_camera"] = dict(args.stereo_scene)
    overrides = merged(overrides, getattr(args, "camera_overrides", {}))
    return merged(getattr(args, "param_overrides", {}), overrides)


def _run_all(args, tasks: list, conds: list[Condition], settings: dict, model: LegEyeModel,
             table_path: pathlib.Path, out: pathlib.Path, bar) -> list[dict]:
    """Every run's row: through the node graph (--graph), in this process (--jobs 1) or in a
    pool of workers. Each row is also appended to OUT/runs.jsonl as its run ends: what a long
    sweep that fails or is stopped has done so far (sweep.json and report.md come at the end)."""
    runs: list[dict] = []
    session = pool = None
    if args.graph:
        from ..experiments.graph_session import GraphSession
        session = GraphSession(args.log_dir or out / "logs", args.robot, overrides=graph_overrides(args, table_path))
        args.graph_parameters = session.graph.overrides    # with the graph file's layers (real_scene)
        results = ([row] for t in tasks for row in _graph_rows(session, model, t, conds, args.time_limit))
    elif args.jobs == 1:
        _init_worker(settings)
        results = map(_run_task, tasks)
    else:
        pool = multiprocessing.get_context("fork").Pool(args.jobs, initializer=_init_worker, initargs=(settings,))
        results = pool.imap_unordered(_run_task, tasks, chunksize=1)
    partial = open(out / "runs.jsonl", "w")
    try:
        for rows in results:
            runs.extend(rows)
            for row in rows:
                partial.write(json.dumps(row) + "\n")
            partial.flush()
            if bar:
                bar.set_postfix_str(f"{sum(r['converged'] for r in runs)} of {len(runs)} converged", refresh=False)
                bar.update(len(rows))
    finally:
        partial.close()
        if pool is not None:
            pool.close()
            pool.join()
        if session is not None:
            session.close()
        if bar:
            bar.close()
    order = {n: i for i, n in enumerate(c.name for c in conds)}
    runs.sort(key=lambda r: (r["j3_deg"], r["pair"], order[r["condition"]], args.methods.index(r["method"])))
    return runs


def _print_totals(doc: dict, args, conds: list[Condition], out: pathlib.Path, wall: float) -> None:
    pooled = {(s["method"], s["condition"]): s for s in doc["summary"] if s["j3_deg"] == "all"}
    for m in args.methods:
        ok = sum(pooled[(m, c.name)]["converged"] for c in conds)
        n = sum(pooled[(m, c.name)]["n"] for c in conds)
        print(f"  {m.upper():5s} converged {ok}/{n} ({100 * ok / n:.1f} %)")
    log.info(f"  wrote {out / 'sweep.json'}, {out / 'report.md'}"
             + ("" if args.no_plots else f" and {len(doc['meta']['plots'])} plots") + f" in {wall:.1f} s")


def _camera_line(K, graph_parameters: dict | None) -> str:
    """The cameras the runs saw: the model's (K: the pairs are drawn with it), or the graph's
    stereo_camera where its parameters (a layer such as real_scene, -p) set another size."""
    line = f"{K.width}x{K.height}, f = {K.fx:.2f} px (vertical field of view 1 rad)"
    cam = (graph_parameters or {}).get("stereo_camera") or {}
    w, h = int(cam.get("width", K.width)), int(cam.get("height", K.height))
    if (w, h) == (K.width, K.height):
        return line
    return f"{w}x{h} in the graph (its stereo_camera parameters); the pairs drawn with the model's {line}"


def run_sweep(args, command: str) -> int:
    """The sweep that the parsed `lvs sweep` arguments describe; writes its files into args.out."""
    t_start = time.monotonic()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    model = LegEyeModel(load_robot(args.robot))
    table_path = pathlib.Path(args.table) if args.table else share_dir() / "config" / f"{args.robot}_lvs_table.yaml"
    load_table(table_path, model.robot.sha256)   # fail early on a mismatched table
    conds = conditions(QUICK_MAGNITUDES_DEG if args.quick else args.magnitudes_deg)
    if args.conditions:
        conds = [c for c in conds if c.name in args.conditions]
    gains = {"lvs": args.lvs_gain, "ibvs": args.ibvs_gain, "pbvs": args.pbvs_gain}
    sim = dataclasses.asdict(simulate.SimConfig(time_limit=args.time_limit))
    K = simulate.default_intrinsics()

    tasks, pairs_doc, rejected, reasons = _draw_pairs(args, model, K)
    settings = {"robot": args.robot, "table": str(table_path), "methods": list(args.methods), "gains": gains,
                "conditions": [dataclasses.asdict(c) for c in conds], "sim": sim, "seed": args.seed,
                "noise_px": args.noise_px, "round": args.round, "adaptive_gain": args.adaptive_gain}
    tasks, pairs_doc = _select_tasks(args, tasks, pairs_doc)
    n_runs = len(tasks) * len(conds) * len(args.methods)
    log.info(f"lvs sweep: {len(args.j3)} j3 x {args.pairs} pairs x {len(conds)} conditions x "
             f"{len(args.methods)} methods = {n_runs} runs, {args.jobs} job(s)")
    runs = _run_all(args, tasks, conds, settings, model, table_path, out, _progress_bar(args, n_runs))
    wall = time.monotonic() - t_start

    doc = {"meta": {
        "command": command.strip(), "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "machine": _machine(), "jobs": args.jobs, "wall_time_s": round(wall, 1), "runs": len(runs),
        "robot": args.robot, "table": _display_path(table_path), "urdf_sha256": model.robot.sha256,
        "camera": _camera_line(K, getattr(args, "graph_parameters", None)),
        "pairs": args.pairs, "pair_slice": args.pair_slice, "j3_deg": [float(j) for j in args.j3],
        "rejected_draws": rejected,
        "rejected_by_reason": reasons, "min_visible": args.min_visible,
        "min_distance_mm": args.min_distance_mm, "region": fit.PAPER_SPHERICAL_REGION, "seed": args.seed,
        "methods": list(args.methods), "gains": gains, "max_velocity": list(baselines.MAX_VELOCITY),
        "noise_px": args.noise_px, "round": args.round, "sim": sim,
        "adaptive_gain": bool(args.adaptive_gain),
        "loop": "node graph, lockstep simulated time" if args.graph else "in-process model",
        "parameters": getattr(args, "graph_parameters", None),
        "conditions": [dataclasses.asdict(c) for c in conds]},
        "pairs": pairs_doc, "summary": aggregate(runs), "runs": runs}
    if not args.no_plots:
        doc["meta"]["plots"] = write_plots(out, doc)
    write_report(out / "report.md", doc)
    (out / "sweep.json").write_text(json.dumps(doc, allow_nan=False))
    _print_totals(doc, args, conds, out, wall)
    return 0
