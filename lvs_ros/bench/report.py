"""The Markdown report and the figures of `lvs bench`, from its JSON document."""
from __future__ import annotations

import math
import pathlib

from .monitor import STAGES
from ..experiments import plotting

NODES = ("stereo_camera", "blob_tracker", "binocular_space", "lvs_controller", "hoap1_bridge")
SHORT = {"stereo_camera": "camera", "blob_tracker": "tracker", "binocular_space": "binocular",
         "lvs_controller": "controller", "hoap1_bridge": "bridge", "monitor": "monitor"}


def _f(v, fmt="{:.1f}", none="-") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return none
    return fmt.format(v)


def _us(t: dict) -> str:
    return f"{t['median_s'] * 1e6:.1f} ({t['min_s'] * 1e6:.1f}-{t['max_s'] * 1e6:.1f})"


def _ms(t: dict, digits: int = 2) -> str:
    f = "{:." + str(digits) + "f}"
    return f"{f.format(t['median_s'] * 1e3)} ({f.format(t['min_s'] * 1e3)}-{f.format(t['max_s'] * 1e3)})"


def frame_cpu_ms(r: dict) -> float | None:
    """CPU of the graph's processes (monitor excluded) per published frame [ms]."""
    if not r.get("ok") or not r.get("published"):
        return None
    cpu = r["cpu"]["process_pct"]
    total = sum(v for k, v in cpu.items() if k != "monitor" and v is not None)
    rate = r["published"] / r["window_s"]
    return 10.0 * total / rate if rate > 0 else None    # (% of a core / 100) / rate * 1000


def groups(runs: list[dict]) -> list[tuple[str, list[dict]]]:
    """Runs of the same spec (repeats, --repeat) together, in first-run order."""
    out: dict[str, list[dict]] = {}
    for r in runs:
        out.setdefault(r.get("lever") or r["label"], []).append(r)
    return list(out.items())


def agg(values, fmt="{:.1f}") -> str:
    """One value as it is; several (repeats) as median (min-max)."""
    v = [x for x in values if x is not None and not (isinstance(x, float) and not math.isfinite(x))]
    if not v:
        return "-"
    if len(v) == 1:
        return fmt.format(v[0])
    v = sorted(v)
    med = v[len(v) // 2] if len(v) % 2 else 0.5 * (v[len(v) // 2 - 1] + v[len(v) // 2])
    return f"{fmt.format(med)} ({fmt.format(v[0])}-{fmt.format(v[-1])})"


def _failed(first: str, runs: list[dict], columns: int) -> str | None:
    bad = [r for r in runs if not r.get("ok")]
    if len(bad) == len(runs):
        error = str(bad[0].get("error", "failed")).splitlines()[0][:80]
        return f"| {first} | failed: {error} |" + " |" * (columns - 2)
    return None


def run_row(runs: list[dict], first: str) -> str:
    failed = _failed(first, runs, 11)
    if failed:
        return failed
    ok = [r for r in runs if r.get("ok")]
    if len(ok) < len(runs):
        first += f" ({len(runs) - len(ok)} of {len(runs)} runs failed)"
    lat = [r["latency_ms"][r["headline"]] for r in ok]
    def cpu(n):
        return agg([r["cpu"]["process_pct"].get(n) for r in ok], "{:.0f}")
    answered = agg([r["both_images"] if r.get("mode") == "transport" else r["commanded"] for r in ok], "{:d}")
    if ok[0].get("mode") != "transport":
        answered = f"{agg([r['features'] for r in ok], '{:d}')} / {answered}"
    cpus = " / ".join(cpu(n) for n in NODES if n in ok[0]["cpu"]["process_pct"])
    return (f"| {first} | {agg([r['expected'] for r in ok], '{:d}')} "
            f"| {agg([r['published'] for r in ok], '{:d}')} ({agg([r.get('published_rate_hz') for r in ok])} Hz) "
            f"| {answered} | {agg([r['lost'] for r in ok], '{:d}')} "
            f"({agg([100 * r['loss'] if r['loss'] is not None else None for r in ok])} %) "
            f"| {agg([x['p50'] for x in lat])} | {agg([x['p99'] for x in lat])} | {agg([x['max'] for x in lat])} "
            f"| {cpus} | {cpu('monitor')} | {agg([r['cpu']['others_pct'] for r in ok], '{:.0f}')} % / "
            f"{agg([r['cpu']['loadavg_end'][0] for r in ok], '{:.2f}')} |")


RUN_HEAD = ("| {first} | frames due | published (rate) | tracked / commanded | lost | p50 [ms] | p99 [ms] | max [ms] "
            "| CPU [% of a core]: camera / tracker / binocular / controller / bridge | monitor | others / load |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|")


def stage_row(runs: list[dict], first: str) -> str:
    failed = _failed(first, runs, 9)
    if failed:
        return failed
    ok = [r for r in runs if r.get("ok")]
    cells = [f"{agg([r['latency_ms'][k]['p50'] for r in ok])} / {agg([r['latency_ms'][k]['p99'] for r in ok])}"
             for k in STAGES]
    return (f"| {first} | " + " | ".join(cells)
            + f" | {agg([r['command_transport_ms']['p50'] for r in ok], '{:.2f}')} "
              f"| {agg([r['watchdog_commands'] for r in ok], '{:d}')} |")


STAGE_HEAD = ("| run | camera published (render + convert + left image) | tracker published | "
              "binocular published | command published | command at monitor | command transport p50 "
              "| watchdog commands |\n|---|---|---|---|---|---|---|---|")


def transport_row(runs: list[dict], first: str) -> str:
    failed = _failed(first, runs, 9)
    if failed:
        return failed
    ok = [r for r in runs if r.get("ok")]
    def L(k, q, fmt="{:.1f}"):
        return agg([r["latency_ms"][k][q] for r in ok], fmt)
    def cpu(n):
        return agg([r["cpu"]["process_pct"].get(n) for r in ok], "{:.0f}")
    return (f"| {first} | {agg([r['published'] for r in ok], '{:d}')} ({agg([r.get('published_rate_hz') for r in ok])} Hz) "
            f"| {agg([r['both_images'] for r in ok], '{:d}')} | {agg([r['lost'] for r in ok], '{:d}')} "
            f"| {L('image_transport', 'p50', '{:.2f}')} / {L('image_transport', 'p99', '{:.2f}')} "
            f"| {L('pair_received', 'p50')} / {L('pair_received', 'p99')} "
            f"| {L('pair_callback', 'p50')} / {L('pair_callback', 'p99')} / {L('pair_callback', 'max')} "
            f"| {cpu('stereo_camera')} / {cpu('monitor')} "
            f"| {agg([r['cpu']['others_pct'] for r in ok], '{:.0f}')} % / "
            f"{agg([r['cpu']['loadavg_end'][0] for r in ok], '{:.2f}')} |")


TRANSPORT_HEAD = ("| lever | frames published (rate) | both images received | lost | one image, DDS write to read "
                  "p50 / p99 [ms] | stamp to both images read by DDS p50 / p99 [ms] | stamp to both images in "
                  "Python p50 / p99 / max [ms] | CPU camera / reader [%] | others / load |\n"
                  "|---|---|---|---|---|---|---|---|---|")


def render_markdown(doc: dict) -> str:
    meta = doc["meta"]
    m = meta["machine"]
    out = [f"# lvs bench: {m['date_utc']}", "",
           f"`{meta['command']}` (took {meta['duration_s'] / 60:.1f} min)", "",
           f"Machine: {m['nproc']} cores, {m['cpu_model']}, Linux {m['kernel']}, Python {m['python']}, "
           f"numpy {m.get('numpy')}, OpenCV {m.get('opencv')}, PyBullet {m.get('pybullet')}, Fast DDS "
           f"{m.get('fastdds')} ({m.get('rmw')}), ROS_DOMAIN_ID {m['ros_domain_id']}, discovery "
           f"{m['discovery_range']}. Load average at the start {m['loadavg_start']}, at the end "
           f"{meta.get('loadavg_end')}. Other work shares the machine: every run gives the CPU used by "
           "processes not ours during its window ('others', in % of one core; the machine has "
           f"{m['nproc'] * 100} %) and the 1-minute load at its end.", ""]
    if doc.get("pipeline"):
        out += ["## Pipeline: the node graph, leg held still", "",
                "Latency: from the image stamp (taken before rendering) to the command's arrival at the "
                "monitor's DDS reader. Frames due: rate x window; published: frames whose CameraInfo "
                "reached the monitor; tracked: with StereoFeatures; commanded: with a command carrying "
                "their stamp; lost = published - commanded. CPU over the window. Several repeats: "
                "median (min-max).", "",
                RUN_HEAD.format(first="size @ rate"),
                *[run_row(g, f"{g[0]['spec']['width']}x{g[0]['spec']['height']} @ {g[0]['spec']['rate_hz']:g} Hz")
                  for _, g in groups(doc["pipeline"])], "",
                "Where the time goes (p50 / p99 [ms] from the image stamp to each stage's publication, by "
                "the DDS source timestamps):", "", STAGE_HEAD,
                *[stage_row(g, name) for name, g in groups(doc["pipeline"])], ""]
    lev = doc.get("levers") or {}
    if lev.get("transport_only"):
        out += ["## Transport levers: camera -> one Python reader, 640x480 @ 60 Hz, pre-rendered frames", "",
                "Only hoap1_bridge (for joint_states), the synthetic camera (stereo_camera's publish path "
                "with one pre-rendered pair) and the monitor, which reads both images.", "",
                TRANSPORT_HEAD, *[transport_row(g, name) for name, g in groups(lev["transport_only"])], ""]
    if lev.get("pipeline"):
        out += ["## Levers in the whole pipeline, 640x480 @ 60 Hz", "", RUN_HEAD.format(first="lever"),
                *[run_row(g, name) for name, g in groups(lev["pipeline"])], "", STAGE_HEAD,
                *[stage_row(g, name) for name, g in groups(lev["pipeline"])], ""]
    if doc.get("pipeline_growth"):
        out += ["## Pipeline growth with the image size", "",
                "CPU per frame: the graph's processes (monitor excluded) per published frame.", "",
                RUN_HEAD.format(first="run | CPU per frame [ms]").replace("|---|", "|---|---|", 1)]
        for name, g in groups(doc["pipeline_growth"]):
            row = run_row(g, name)
            first, rest = row.split(" | ", 1)
            out.append(f"{first} | {agg([frame_cpu_ms(r) for r in g])} | {rest}")
        out.append("")
    if doc.get("tracking_growth"):
        out += ["## Per-frame cost in one process as the image grows", "",
                "Median (fastest-slowest repeat) [ms]. Render: both images with TinyRenderer. Track: "
                "blob_tracker's work on both images as config/blob_tracker.yaml sets it up: in the "
                "window tracker's windows (wall time, then its CPU time), and in the whole image (a "
                "new tracker, as after a lost feature). Message: one image's CDR bytes written "
                "(cdr.encode, stereo_camera) and read in place (cdr.decode, "
                "blob_tracker); rclpy's way beside it: built, serialized, deserialized.", "",
                "| size | render pair | track pair, window (wall) | track pair, window CPU | track pair, whole image "
                "| HSV of one image | encode / decode one | build / serialize / deserialize one | found |",
                "|---|---|---|---|---|---|---|---|---|"]
        for g in doc["tracking_growth"]:
            def ms3(*keys):
                return " / ".join(_ms(g[k], 3) if k in g else "-" for k in keys)
            cpu = _f(g["track_pair_cpu_s"] * 1e3, "{:.2f}") if g.get("track_pair_cpu_s") is not None else "-"
            full = _ms(g["track_pair_full"]) if "track_pair_full" in g else "-"
            out.append(f"| {g['width']}x{g['height']} | {_ms(g['render_pair'], 1)} | {_ms(g['track_pair'])} "
                       f"| {cpu} | {full} | {_ms(g['hsv_one'], 3)} | {ms3('encode_one', 'decode_one')} "
                       f"| {ms3('build_one', 'serialize_one', 'deserialize_one')} | {sum(g['found'])}/4 |")
        out.append("")
    if doc.get("control"):
        c = doc["control"]
        names = {"lvs": "LVS (eq. 2 + 10)", "ibvs": "IBVS, camera poses cached", "ibvs_cold": "IBVS, camera poses recomputed",
                 "pbvs": "PBVS, camera poses cached", "pbvs_cold": "PBVS, camera poses recomputed",
                 "lvs_servo_step": "LVS as lvs_controller steps (LinearVisualServo.step)",
                 "lvs_law": "eq. 10 alone"}
        out += ["## Control law: one step, in one process", "",
                f"{c['observations']} observations of Table 2's region (j3 = 0, 30, 60 deg), cycled; "
                f"{c['methods']['lvs']['number']} calls per repeat, {c['methods']['lvs']['repeat']} repeats; "
                "median (fastest-slowest repeat).", "",
                "| step | time [us] | / LVS |", "|---|---|---|"]
        for k, label in names.items():
            t = c["methods"][k]
            ratio = c["ratio_to_lvs"].get(k, t["median_s"] / c["methods"]["lvs"]["median_s"])
            out.append(f"| {label} | {_us(t)} | {ratio:.2f} |")
        out += ["", "The paper: \"the amount of the calculation is very small compared to the conventional "
                "visual servoing schemes\".", ""]
    if doc.get("fit"):
        f3, f4 = doc["fit"]["fit_3dof"], doc["fit"]["fit_4dof"]
        out += ["## Fits", "", "| fit | size | wall time [s] median (min-max), repeats |", "|---|---|---|",
                f"| 3-DOF (section 2.3), {f3['robot']} | {f3['points']} joint-grid points every {f3['grid_step_deg']:g} deg "
                f"| {f3['median_s']:.2f} ({f3['min_s']:.2f}-{f3['max_s']:.2f}), {f3['repeat']} |",
                f"| 4-DOF table (section 3.1), {f4['robot']} | {f4['nodes']} nodes x {f4['j3_values']} j3 values "
                f"| {f4['median_s']:.2f} ({f4['min_s']:.2f}-{f4['max_s']:.2f}), {f4['repeat']} |", ""]
    return "\n".join(out) + "\n"


def plot(doc: dict, directory: pathlib.Path, prefix: str = "bench_") -> list[str]:
    """Latency distributions and the growth with image size, as PNG files."""
    import matplotlib.ticker
    import numpy as np
    plt = plotting.pyplot()
    paths = []
    panels = [("pipeline", doc.get("pipeline") or []),
              ("pipeline levers, 640x480 @ 60 Hz", (doc.get("levers") or {}).get("pipeline") or []),
              ("transport levers, 640x480 @ 60 Hz", (doc.get("levers") or {}).get("transport_only") or [])]
    panels = [(t, runs) for t, runs in panels if any(r.get("ok") for r in runs)]
    if panels:
        fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4), squeeze=False)
        for ax, (title, runs) in zip(axes[0], panels):
            for name, g in groups(runs):
                v = np.sort(np.concatenate([np.asarray(r.get("latency_samples_ms") or [], float)
                                            for r in g if r.get("ok")] or [np.zeros(0)]))
                if v.size:
                    ax.plot(v, np.arange(1, v.size + 1) / v.size, label=name)
            ax.axvline(10.0, color="k", lw=0.8, ls="--")
            ax.set_xscale("log")
            ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
            ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
            ax.set_xlabel("latency from the image stamp [ms]")
            ax.set_ylabel("fraction of frames")
            ax.set_title(title, fontsize=10)
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=6)
        fig.tight_layout()
        paths.append(plotting.save(fig, directory / f"{prefix}latency.png", dpi=90).name)
    tg = doc.get("tracking_growth") or []
    pg = [r for r in doc.get("pipeline_growth") or [] if r.get("ok")]
    if tg or pg:
        fig, ax = plt.subplots(figsize=(6, 4))
        if tg:
            px = [g["pixels"] / 1e6 for g in tg]
            ax.plot(px, [g["render_pair"]["median_s"] * 1e3 for g in tg], "o-", label="render pair (in process)")
            ax.plot(px, [g["track_pair"]["median_s"] * 1e3 for g in tg], "s-", label="track pair, window tracker (in process)")
            if all("track_pair_full" in g for g in tg):
                ax.plot(px, [g["track_pair_full"]["median_s"] * 1e3 for g in tg], "d--",
                        label="track pair, whole image (in process)")
        for camera, marker in (("render", "^-"), ("synthetic", "v-")):
            g = [(g[0]["spec"], [frame_cpu_ms(r) for r in g]) for _, g in groups(pg) if g[0]["spec"]["camera"] == camera]
            if g:
                ax.plot([spec["width"] * spec["height"] / 1e6 for spec, _ in g],
                        [float(np.median(v)) for _, v in g], marker, label=f"graph CPU per frame ({camera} camera)")
        ax.set_xlabel("pixels per image [million]")
        ax.set_ylabel("per stereo frame [ms]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        paths.append(plotting.save(fig, directory / f"{prefix}growth.png", dpi=90).name)
    return paths
