"""`lvs launch GRAPH`: every node of config/GRAPH_graph.yaml as its own process.

  lvs launch sim [--realtime] [--gaze] [--executor single_threaded] [--log-dir DIR] [-p NODE.PARAM:=VALUE ...]
                 [--background PATH|skimage:NAME] [--distractors PRESET|FILE] [--camera-effects PRESET|FILE]

By default the simulated graph runs on simulated time in lockstep at real-time speed
(hoap1_bridge's pybullet.real_time_factor); --realtime runs it on the wall clock instead.
--gaze adds the graph's active gaze (the active_gaze node drives the cameras).
--executor chooses the rclpy executor of every node (LVS_EXECUTOR in their environment;
default: this environment's LVS_EXECUTOR, else events; single_threaded is rclpy.spin). -p takes the
node's name, then the parameter's ROS name, dotted for a backend's parameter:
-p hoap1_bridge.pybullet.real_time_factor:=0.0.
"""
from __future__ import annotations

import argparse
import logging
import pathlib
import time

import yaml

from ..process import EXECUTORS
from . import scene_args
from .main import standalone

log = logging.getLogger(__name__)


def parse_overrides(items) -> dict[str, dict]:
    """{node: {parameter: value}} of NODE.PARAM:=VALUE items; PARAM is everything after the
    node's name (pybullet.clock), VALUE parsed as YAML."""
    out: dict[str, dict] = {}
    for item in items or []:
        try:
            key, value = item.split(":=", 1)
            node, param = key.split(".", 1)
        except ValueError:
            raise SystemExit(f"-p takes NODE.PARAM:=VALUE, got {item!r}") from None
        out.setdefault(node, {})[param] = yaml.safe_load(value)
    return out


def add_param_argument(ap: argparse.ArgumentParser, example: str) -> None:
    """The -p NODE.PARAM:=VALUE option of lvs launch, lvs demo and lvs sweep (parse_overrides
    reads it)."""
    ap.add_argument("-p", "--param", action="append", metavar="NODE.PARAM:=VALUE",
                    help=f"a node parameter for every node start, e.g. {example} (VALUE is YAML)")


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.description, ap.formatter_class = __doc__, argparse.RawDescriptionHelpFormatter
    ap.add_argument("graph", help="graph name: sim")
    ap.add_argument("--log-dir", help="per-node logs (default log/launch/<graph>-<time>)")
    add_param_argument(ap, "hoap1_bridge.pybullet.real_time_factor:=0.0")
    ap.add_argument("--realtime", action="store_true",
                    help="wall clock instead of the lockstep simulated clock")
    ap.add_argument("--gaze", action="store_true",
                    help="active gaze: the active_gaze node keeps the tip and the target in both images")
    ap.add_argument("--executor", choices=EXECUTORS,
                    help="the rclpy executor of every node (events: rclpy's experimental "
                         "EventsExecutor, less CPU per callback; docs/bench.md)")
    scene_args.add_arguments(ap)


def run(args) -> int:
    from ..launcher import LaunchError, run_graph
    overrides = scene_args.add_to_overrides(parse_overrides(args.param), args, args.parser)
    log_dir = pathlib.Path(args.log_dir or f"log/launch/{args.graph}-{time.strftime('%Y%m%d-%H%M%S')}")
    try:
        return run_graph(args.graph, log_dir, overrides, realtime=args.realtime,
                         executor=args.executor, gaze=args.gaze)
    except LaunchError as exc:
        log.error(f"lvs launch: {exc}")
        return 2


def main(argv=None) -> int:
    return standalone(add_arguments, run, "lvs launch", argv)
