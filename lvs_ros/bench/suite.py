"""The `lvs bench` suite (lvs_ros/cli/bench.py parses its arguments; the sections are described
in its --help): the graph runs and offline timings of each section, bench.json, report.md and
the figures, and the single run of `lvs bench --quick --json`."""
from __future__ import annotations

import dataclasses
import json
import logging
import pathlib
import time

log = logging.getLogger(__name__)

SECTIONS = ("pipeline", "levers", "growth", "control", "fit")


def pipeline_specs(args):
    from .pipeline import PipelineSpec
    if args.quick:
        return [PipelineSpec(320, 240, 30.0, args.seconds, warmup=args.warmup)]
    return [PipelineSpec(w, h, rate, args.seconds, warmup=args.warmup)
            for (w, h) in ((320, 240), (640, 480)) for rate in (30.0, 60.0)]


def lever_specs(args):
    """(name, spec) of the transport-only and the whole-pipeline lever runs."""
    from .pipeline import PipelineSpec
    W, H, rate, s, wu = 640, 480, 60.0, args.seconds, args.warmup
    if args.quick:
        return ([("SHM 16 MB segment + UDPv4 127.0.0.1 (XML)",
                  PipelineSpec(W, H, rate, s, "synthetic", "shm16_udp", warmup=wu, mode="transport"))], [])
    def t(transport, **kw):
        return PipelineSpec(W, H, rate, s, "synthetic", transport, warmup=wu, mode="transport", **kw)
    transport_only = [
        ("Fast DDS defaults (UDPv4 + SHM, 512 KB segment)", t("fastdds_defaults")),
        ("FASTDDS_BUILTIN_TRANSPORTS=SHM (512 KB segment)", t("shm")),
        ("UDPv4 on 127.0.0.1 only, no SHM (XML)", t("udp_loopback")),
        ("RMW_FASTRTPS_PUBLICATION_MODE=ASYNCHRONOUS", t("async")),
        ("Fast DDS defaults, best-effort reader", t("fastdds_defaults", probe_reliability="best_effort")),
        ("SHM 16 MB segment + UDPv4 127.0.0.1 (XML)", t("shm16_udp")),
        ("SHM only, 16 MB segment, 4 MB messages (XML)", t("shm16_nofrag")),
        ("SHM 16 MB + UDP (XML), best-effort reader", t("shm16_udp", probe_reliability="best_effort")),
        ("SHM 16 MB + UDP (XML), reader depth 10", t("shm16_udp", probe_depth=10)),
    ]
    def p(camera, transport, **kw):
        return PipelineSpec(W, H, rate, s, camera, transport, warmup=wu, **kw)
    # the executor of every row is named: events is the default (docs/bench.md section 10)
    events, spin = (("LVS_EXECUTOR", "events"),), (("LVS_EXECUTOR", "single_threaded"),)
    pipeline = [
        ("rendered, Fast DDS defaults (the starting point)", p("render", "fastdds_defaults", extra_env=spin)),
        ("rendered, SHM 16 MB + UDP (XML)", p("render", "shm16_udp", extra_env=spin)),
        ("pre-rendered, Fast DDS defaults", p("synthetic", "fastdds_defaults", extra_env=spin)),
        ("pre-rendered, SHM 16 MB + UDP (XML)", p("synthetic", "shm16_udp", extra_env=spin)),
        ("pre-rendered, SHM 16 MB + UDP (XML), events executor", p("synthetic", "shm16_udp", extra_env=events)),
        ("rendered, SHM 16 MB + UDP (XML), events executor", p("render", "shm16_udp", extra_env=events)),
    ]
    return transport_only, pipeline


def growth_specs(args):
    from .offline import GROWTH_SIZES
    from .pipeline import PipelineSpec
    if args.quick:
        return []
    return [PipelineSpec(w, h, 30.0, args.growth_seconds, camera, "shm16_udp", warmup=args.warmup)
            for camera in ("render", "synthetic") for (w, h) in GROWTH_SIZES]


def rerender(args) -> int:
    """--rerender: report.md (and --figures) again from --out's bench.json, nothing measured."""
    from . import report
    out = pathlib.Path(args.out)
    if not (out / "bench.json").is_file():
        log.error(f"lvs bench: error: no {out / 'bench.json'} to render (measure first: lvs bench --out {out})")
        return 1
    doc = json.loads((out / "bench.json").read_text())
    if args.figures:
        doc["meta"]["figures"] = report.plot(doc, pathlib.Path(args.figures))
    (out / "report.md").write_text(report.render_markdown(doc))
    log.info(f"lvs bench: wrote {out / 'report.md'} from {out / 'bench.json'}")
    return 0


class PipelineRuns:
    """Graph runs of the bench (bench.pipeline.run_pipeline) with their files under `work`,
    each printed in one line as it ends, counting the failed ones."""

    def __init__(self, work: pathlib.Path, repeat: int, scene: tuple = (), params: tuple = ()):
        self.work, self.repeat, self.failures, self.scene, self.params = work, repeat, 0, scene, params

    def run(self, spec, lever=None, repeat=0) -> dict:
        from .pipeline import one_line, run_pipeline
        r = run_pipeline(dataclasses.replace(spec, scene=self.scene, params=self.params), self.work)
        if lever:
            r["lever"] = lever
        r["repeat"] = repeat
        self.failures += not r.get("ok")
        print("  " + one_line(r), flush=True)
        return r

    def each(self, named) -> list[dict]:
        """Every (name, spec) `repeat` times, round robin, so that load changes spread over all."""
        return [self.run(spec, name, k) for k in range(self.repeat) for name, spec in named]


def offline_sections(doc: dict, sections: list[str], quick: bool) -> None:
    """The in-process sections: the control law's step, the fits, tracking and rendering per frame."""
    from . import offline
    if "control" in sections:
        log.info("control law ...")
        doc["control"] = offline.control_cost(number=200 if quick else 2000, repeat=3 if quick else 7)
        ratios = doc["control"]["ratio_to_lvs"]
        print(f"  LVS {doc['control']['methods']['lvs']['median_s'] * 1e6:.1f} us per step; IBVS x{ratios['ibvs']:.1f}, "
              f"PBVS x{ratios['pbvs']:.1f} (camera poses recomputed: x{ratios['ibvs_cold']:.1f}, "
              f"x{ratios['pbvs_cold']:.1f})", flush=True)
    if "fit" in sections:
        log.info("fits ...")
        doc["fit"] = offline.fit_cost(repeat_3dof=1 if quick else 3, repeat_4dof=1, quick=quick)
        print(f"  3-DOF {doc['fit']['fit_3dof']['median_s']:.2f} s, 4-DOF table {doc['fit']['fit_4dof']['median_s']:.2f} s",
              flush=True)
    if "growth" in sections:
        log.info("tracking and rendering per frame ...")
        sizes = offline.GROWTH_SIZES[:1] if quick else offline.GROWTH_SIZES
        doc["tracking_growth"] = offline.growth(sizes, repeat=2 if quick else 5,
                                                render_repeat=2 if quick else 5)
        for g in doc["tracking_growth"]:
            print(f"  {g['width']}x{g['height']}: render pair {g['render_pair']['median_s'] * 1e3:.1f} ms, "
                  f"track pair {g['track_pair']['median_s'] * 1e3:.2f} ms", flush=True)


def graph_sections(doc: dict, sections: list[str], args, runs: PipelineRuns) -> None:
    """The sections that run the node graph: the pipeline, the transport levers, its growth."""
    if "pipeline" in sections:
        log.info("pipeline ...")
        doc["pipeline"] = runs.each([(None, s) for s in pipeline_specs(args)])
    if "levers" in sections:
        log.info("transport levers ...")
        transport_only, pipeline = lever_specs(args)
        doc["levers"] = {"transport_only": runs.each(transport_only), "pipeline": runs.each(pipeline)}
    if "growth" in sections:
        specs = growth_specs(args)
        if specs:
            log.info("pipeline growth ...")
            doc["pipeline_growth"] = [runs.run(s) for s in specs]


def run_bench(args, sections: list[str], command: str) -> int:
    """The full bench: the chosen sections, then bench.json, report.md and the figures in --out;
    exit status 1 if a graph run failed."""
    from . import procstat, report
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.monotonic()
    doc = {"meta": {"command": command.strip(), "machine": procstat.machine_info(), "sections": sections,
                    "seconds": args.seconds, "quick": args.quick, "repeat": args.repeat}}
    log.info(f"lvs bench: ROS_DOMAIN_ID={doc['meta']['machine']['ros_domain_id']}, load "
             f"{doc['meta']['machine']['loadavg_start']}, sections {', '.join(sections)}")
    runs = PipelineRuns(out / "runs", args.repeat, args.scene, args.params)
    offline_sections(doc, sections, args.quick)
    graph_sections(doc, sections, args, runs)

    doc["meta"]["duration_s"] = time.monotonic() - started
    doc["meta"]["loadavg_end"] = procstat.loadavg()
    doc["meta"]["failed_runs"] = runs.failures
    if args.figures:
        doc["meta"]["figures"] = report.plot(doc, pathlib.Path(args.figures))
    (out / "bench.json").write_text(json.dumps(doc, indent=1))
    (out / "report.md").write_text(report.render_markdown(doc))
    log.info(f"lvs bench: wrote {out / 'bench.json'} and {out / 'report.md'}"
             + (f" and {', '.join(doc['meta']['figures'])} in {args.figures}" if args.figures else "")
             + f" ({doc['meta']['duration_s'] / 60:.1f} min, {runs.failures} failed runs)")
    return 1 if runs.failures else 0


def quick_json(args) -> int:
    """`lvs bench --quick --json PATH`: one pipeline run (bench.pipeline.quick_spec), its
    summary (quick_summary) written to PATH; the run's files go under --out/runs."""
    from . import procstat
    from .pipeline import QUICK, one_line, quick_spec, quick_summary, run_pipeline
    def pick(v, key):
        return QUICK[key] if v is None else v
    spec = quick_spec(pick(args.width, "width"), pick(args.height, "height"), pick(args.rate, "rate_hz"),
                      pick(args.seconds, "seconds"), 2.0 if args.warmup is None else args.warmup, args.camera,
                      args.tracker)
    if spec.width <= 0 or spec.height <= 0 or spec.rate_hz <= 0 or spec.seconds <= 0:
        raise SystemExit(f"lvs bench: width, height, rate and seconds must be > 0 ({spec.label}, {spec.seconds} s)")
    log.info(f"lvs bench --quick --json: ROS_DOMAIN_ID={procstat.machine_info()['ros_domain_id']}, load "
             f"{procstat.loadavg()}, {spec.label} for {spec.seconds:g} s")
    result = run_pipeline(dataclasses.replace(spec, scene=args.scene, params=args.params),
                          pathlib.Path(args.out) / "runs")
    print("  " + one_line(result), flush=True)
    summary = quick_summary(result)
    path = pathlib.Path(args.json)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(summary, indent=1) + "\n")
    log.info(f"lvs bench: wrote {path}")
    return 0 if summary["run"]["ok"] else 1
