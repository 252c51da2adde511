"""`lvs play` (also `lvs bag play`): the arguments of the bag player (lvs_ros.bag.player, whose
docstring says how it plays).

  lvs play PATH [--rate F] [--loop] [--topics ...] [--start-offset S] [--wait-for-subscribers S]
           [--clock [HZ]] [--pace-on TOPIC [--pace-source ...] [--pace-timeout S]] [--ros-args ...]
"""
from __future__ import annotations

import argparse
import sys

from .main import standalone


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..bag.player import DEFAULT_CLOCK_HZ, IMAGE_TYPE
    parser.description = "Replay a bag onto live topics with its original timing."
    parser.add_argument("path", help="bag directory or .mcap file")
    parser.add_argument("--rate", type=float, default=1.0, help="playback speed factor")
    parser.add_argument("--loop", action="store_true", help="play again and again")
    parser.add_argument("--topics", nargs="+", metavar="TOPIC", help="play only these topics")
    parser.add_argument("--start-offset", type=float, default=0.0, metavar="S",
                        help="start S seconds into the bag")
    parser.add_argument("--wait-for-subscribers", type=float, default=0.0, metavar="S",
                        help="before playing, wait up to S seconds for every topic to have "
                             "a subscriber")
    parser.add_argument("--clock", type=float, nargs="?", const=DEFAULT_CLOCK_HZ, default=None,
                        metavar="HZ", help="publish the playback time on /clock at HZ "
                        f"(default {DEFAULT_CLOCK_HZ:g}), for nodes with use_sim_time:=true")
    parser.add_argument("--pace-on", metavar="TOPIC",
                        help="after each frame, wait for a message on TOPIC with the frame's "
                             "header stamp (the playback time stands still meanwhile)")
    parser.add_argument("--pace-source", nargs="+", metavar="TOPIC",
                        help="with --pace-on: the played topics that make up a frame "
                             f"(default: every played {IMAGE_TYPE} topic)")
    parser.add_argument("--pace-timeout", type=float, default=5.0, metavar="S",
                        help="with --pace-on: wall seconds to wait for one answer (default 5)")


def options(args):
    """The player's PlayOptions of parsed arguments; argument errors through args.parser."""
    from ..bag.player import PlayOptions
    if args.clock is not None and not args.clock > 0:
        args.parser.error("--clock must be a positive rate [Hz]")
    if args.pace_source and not args.pace_on:
        args.parser.error("--pace-source needs --pace-on")
    return PlayOptions(args.path, args.rate, args.loop, args.topics, args.start_offset,
                       args.wait_for_subscribers, args.clock or 0.0, args.pace_on, args.pace_source,
                       args.pace_timeout)


def parse_args(argv):
    """PlayOptions of an `lvs play` argument list (without --ros-args)."""
    parser = argparse.ArgumentParser(prog="lvs play")
    add_arguments(parser)
    args = parser.parse_args(argv)
    args.parser = parser
    return options(args)


def run(args) -> int:
    from ..bag.player import play
    return play(options(args), args.ros_args)


def main(argv=None) -> int:
    """`python -m lvs_ros.bag.player` and tests: `lvs play` on its own."""
    return standalone(add_arguments, run, "lvs play", argv, takes_ros_args=True)


if __name__ == "__main__":
    sys.exit(main())
