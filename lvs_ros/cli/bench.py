"""`lvs bench`: what the pipeline and the control law cost on this machine. A benchmark with a
report of its own, not a timed test: it measures and writes, it does not pass or fail on time.

Sections (--sections, all by default):

  pipeline   the node graph (every node a process, leg held still by the paused controller)
             at 320x240 and 640x480, 30 and 60 Hz, --seconds each: frames published and
             answered by a command, loss, latency from the image stamp to the command at a
             monitor node (p50, p99), CPU per node
  levers     transport work at 640x480 @ 60 Hz: Fast DDS transports (environment and XML
             profiles, loopback / shared memory only), a best-effort reader, the publication
             mode, the events executor, rendering against pre-rendered frames; camera -> one
             reader alone, and the whole pipeline
  growth     per-frame cost of rendering, tracking and messages in one process, and of the
             whole pipeline, at 320x240, 640x480, 960x720 and 1280x960
  control    one control step of LVS against IBVS and PBVS (core.baselines), timeit
  fit        the 3-DOF fit (paper preset) and the 4-DOF R(j3) table (hoap1)

Writes bench.json and report.md into --out (default out/bench); with --figures also the PNG
figures there (bench_latency.png, bench_growth.png). Use a ROS_DOMAIN_ID of your own: the
pipeline runs start the whole graph. --quick: a few seconds per run and small settings (the
smoke test's).

--quick --json PATH: instead, one run of the real node graph under the defaults (Fast DDS as
the graph gets it, no transport setting of the benchmark's own) with pre-rendered 640x480
frames at 60 Hz for 20 s, written to PATH as {"frames_published", "frames_lost", "latency_ms":
{"p50", "p99"}, "cpu_percent": {node: value}} (and the run's settings under "run"); --width,
--height, --rate, --seconds, --warmup and --camera change the run. --tracker frozen: blob_tracker
tracks each camera's first image only and answers every later frame with those points
(bench.frozen_tracker): what the graph costs around the tracking.

--background, --distractors, --camera-effects (cli.scene_args, docs/scenes.md): the scene every
pipeline run's stereo_camera renders (a synthetic camera renders it once, effects included).
-p NODE.PARAM:=VALUE (as lvs demo and lvs launch take it): a node parameter of every pipeline
run, set after the bench's own (e.g. -p blob_tracker.robust:=true, the same as --tracker robust).

`lvs bench tracking --background B --poses N --json F [--images DIR]`: the tracker on rendered
poses in front of a photograph against the true image points (bench.tracking_scenes; its own
--help).

`lvs bench tracker-cost --background B [--reference DIR]`: what the window and the robust
tracker (and another checkout's robust tracker) cost per stereo pair, side by side on the same
rendered frames (bench.tracker_cost; its own --help)."""
from __future__ import annotations

import argparse
import shlex
import sys

from ..bench.suite import SECTIONS, quick_json, rerender, run_bench
from . import scene_args
from .launch import parse_overrides
from .main import standalone


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.description, ap.formatter_class = __doc__, argparse.RawDescriptionHelpFormatter
    commands = ap.add_subparsers(title="commands", metavar="COMMAND", dest="bench_command")
    # its arguments are bench.tracking_scenes' own parser's (lvs bench tracking --help)
    tracking = commands.add_parser("tracking", add_help=False,
                                   help="the tracker on rendered poses in front of a photograph (its own --help)")
    tracking.set_defaults(run=run_tracking, passthrough=True)
    cost = commands.add_parser("tracker-cost", add_help=False,
                               help="the trackers' cost per stereo pair, side by side (its own --help)")
    cost.set_defaults(run=run_tracker_cost, passthrough=True)
    ap.add_argument("--out", default="out/bench", help="directory for bench.json and report.md")
    ap.add_argument("--seconds", type=float, default=None,
                    help="measuring window of every pipeline run [s] (default 30; --quick: 3)")
    ap.add_argument("--growth-seconds", type=float, default=15.0,
                    help="window of the pipeline growth runs [s]")
    ap.add_argument("--warmup", type=float, default=None, help="after the graph is up [s] (default 2; --quick: 1)")
    ap.add_argument("--quick", action="store_true", help="a few seconds per run, small settings")
    ap.add_argument("--sections", default=",".join(SECTIONS),
                    help=f"comma-separated subset of {','.join(SECTIONS)}")
    ap.add_argument("--repeat", type=int, default=1,
                    help="run every pipeline and lever spec this many times, round robin (the report "
                         "gives median (min-max) over the repeats; the growth runs run once)")
    ap.add_argument("--figures", help="also write the PNG figures into this directory")
    ap.add_argument("--json", metavar="PATH",
                    help="with --quick: one run under the defaults, its summary written to PATH (see above)")
    ap.add_argument("--width", type=int, default=None, help="--quick --json: image width [px] (default 640)")
    ap.add_argument("--height", type=int, default=None, help="--quick --json: image height [px] (default 480)")
    ap.add_argument("--rate", type=float, default=None, help="--quick --json: camera rate [Hz] (default 60)")
    ap.add_argument("--camera", choices=("synthetic", "render"), default="synthetic",
                    help="--quick --json: pre-rendered frames (synthetic) or PyBullet rendering (render)")
    ap.add_argument("--tracker", choices=("track", "robust", "frozen"), default="track",
                    help="--quick --json: blob_tracker (track), blob_tracker with robust: true (robust) or "
                         "blob_tracker without the tracking (frozen)")
    ap.add_argument("-p", "--param", action="append", metavar="NODE.PARAM:=VALUE",
                    help="a node parameter of every pipeline run, e.g. blob_tracker.robust:=true")
    ap.add_argument("--rerender", action="store_true",
                    help="measure nothing: write report.md (and --figures) again from --out's bench.json")
    scene_args.add_arguments(ap)


def run_tracking(args) -> int:
    from ..bench import tracking_scenes
    return tracking_scenes.main(args.extra)


def run_tracker_cost(args) -> int:
    from ..bench import tracker_cost
    return tracker_cost.main(args.extra)


def run(args) -> int:
    ap = args.parser
    args.scene = tuple(scene_args.stereo_parameters(args, ap).items())
    args.params = tuple((node, name, value) for node, values in parse_overrides(args.param).items()
                        for name, value in values.items())
    if args.rerender:
        return rerender(args)
    if args.json and not args.quick:
        ap.error("--json PATH goes with --quick (the full bench writes bench.json into --out)")
    if not args.json and any(v is not None for v in (args.width, args.height, args.rate)):
        ap.error("--width, --height and --rate go with --quick --json")
    if args.json:
        return quick_json(args)
    if args.seconds is None:
        args.seconds = 3.0 if args.quick else 30.0
    if args.warmup is None:
        args.warmup = 1.0 if args.quick else 2.0
    sections = [s.strip() for s in args.sections.split(",") if s.strip()]
    unknown = [s for s in sections if s not in SECTIONS]
    if unknown:
        ap.error(f"unknown sections {unknown} (choose from {', '.join(SECTIONS)})")
    command = "lvs bench " + " ".join(shlex.quote(a) for a in args.argv)
    return run_bench(args, sections, command)


def main(argv=None) -> int:
    return standalone(add_arguments, run, "lvs bench", argv)


if __name__ == "__main__":
    sys.exit(main())
