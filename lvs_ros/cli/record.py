"""`lvs record` (also `lvs bag record`): the arguments of the bag recorder (lvs_ros.bag.recorder).

  lvs record -o DIR [TOPIC ...] [--all] [--compression zstd] [--duration S] [--ros-args ...]
"""
from __future__ import annotations

import argparse
import sys
import time

from .main import standalone


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..bag.writer import COMPRESSION, DEFAULT_CHUNK_SIZE
    parser.description = "Record topics into a rosbag2 (MCAP) bag directory."
    parser.add_argument("topics", nargs="*", help="topics to record")
    parser.add_argument("-o", "--output", help="bag directory to create (default "
                        "rosbag2_YYYY_MM_DD-HH_MM_SS)")
    parser.add_argument("-a", "--all", action="store_true", help="record every topic")
    parser.add_argument("--include-hidden-topics", action="store_true",
                        help="with --all, also topics with a part starting with '_'")
    parser.add_argument("--compression", choices=sorted(COMPRESSION), default="none",
                        help="MCAP chunk compression")
    parser.add_argument("--duration", type=float, metavar="S", help="stop after S seconds")
    parser.add_argument("--flush-interval", type=float, default=1.0, metavar="S",
                        help="write the chunk in progress at least every S seconds")
    parser.add_argument("--chunk-size", type=int, default=DEFAULT_CHUNK_SIZE, metavar="BYTES",
                        help="MCAP chunk size")
    parser.add_argument("--use-sim-time", action="store_true",
                        help="stamp messages with the simulated time on /clock (as ros2 bag "
                             "record --use-sim-time): the bag's time is then the graph's time")


def options(args):
    """The recorder's RecordOptions of parsed arguments; argument errors through args.parser."""
    from ..bag.recorder import RecordOptions
    parser = args.parser
    if not args.topics and not args.all:
        parser.error("give topics to record, or --all")
    if args.duration is not None and args.duration <= 0:
        parser.error("--duration must be > 0")
    if args.flush_interval <= 0:
        parser.error("--flush-interval must be > 0")
    output = args.output or time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S")
    return RecordOptions(output, args.topics, args.all, args.include_hidden_topics, args.compression,
                         args.duration, args.flush_interval, chunk_size=args.chunk_size)


def run(args) -> int:
    from ..bag.recorder import record
    return record(options(args), args.ros_args, use_sim_time=args.use_sim_time)


def main(argv=None) -> int:
    """`python -m lvs_ros.bag.recorder` and tests: `lvs record` on its own."""
    return standalone(add_arguments, run, "lvs record", argv, takes_ros_args=True)


if __name__ == "__main__":
    sys.exit(main())
