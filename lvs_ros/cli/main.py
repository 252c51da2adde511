"""The `lvs` command: one argparse tree, a subcommand per job (`lvs --help` lists them, `lvs
COMMAND --help` gives a command's options). -v/--verbose and -q/--quiet set how much of the
diagnostics and progress (logging, on stderr) is shown; results go to stdout.

Each command is a module of lvs_ros.cli with `add_arguments(parser)` and `run(args)`; the tree
below names the modules and their one-line help, and imports only the module of the command
given, so that `lvs --help` and a command's start-up do not pay for the others' imports.
"""
from __future__ import annotations

import argparse
import importlib
import re
import sys

# "-6,30,70": a comma-separated list that starts with a minus. argparse takes it for an option
# ("expected one argument") when it follows its option after a space; joined as --opt=-6,30,70.
NEGATIVE_LIST = re.compile(r"^-\d*\.?\d+([eE][-+]?\d+)?(,[-+]?\d*\.?\d+([eE][-+]?\d+)?)+$")


def join_negative_lists(argv: list[str]) -> list[str]:
    out: list[str] = []
    for arg in argv:
        if out and out[-1].startswith("--") \
                and "=" not in out[-1] and NEGATIVE_LIST.match(arg):
            out[-1] = f"{out[-1]}={arg}"
        else:
            out.append(arg)
    return out


# name: (module, one-line help), or name: (help, {subcommands}) for a group of commands
COMMANDS = {
    "fit": ("lvs_ros.cli.fit", "offline least-squares fits (3-DOF beside the paper, 4-DOF R(j3) table; --from-bag)"),
    "launch": ("lvs_ros.cli.launch", "start the node graph (lvs launch sim)"),
    "demo": ("lvs_ros.cli.demo", "servo the tip onto the target in simulation and report"),
    "explore": ("lvs_ros.cli.explore",
                "move the simulated leg through the region and record a bag (for lvs fit --from-bag)"),
    "record": ("lvs_ros.cli.record", "record topics into a rosbag2-layout MCAP bag"),
    "play": ("lvs_ros.cli.play", "replay a bag onto live topics"),
    "bench": ("lvs_ros.cli.bench", "pipeline, control-law, fit and growth benchmarks with a report"),
    "sweep": ("lvs_ros.cli.sweep", "robustness sweep: LVS, IBVS and PBVS under calibration errors"),
    "calibrate": ("lvs_ros.cli.calibrate",
                  "stereo calibration from chessboard views (folders, videos, a bag, live, --sim)"),
    "bag": ("bags: describe one, record, replay, rebuild metadata.yaml", {
        "info": ("lvs_ros.cli.bag_info", "describe a bag and check every chunk"),
        "record": ("lvs_ros.cli.record", "record topics into a rosbag2-layout MCAP bag (as lvs record)"),
        "play": ("lvs_ros.cli.play", "replay a bag onto live topics (as lvs play)"),
        "reindex": ("lvs_ros.cli.bag_reindex", "rebuild metadata.yaml (--repair: a killed recording)"),
    }),
}
# the commands that pass `--ros-args ...` (everything from it on) to their rclpy node
ROS_ARGS_COMMANDS = ("lvs_ros.cli.record", "lvs_ros.cli.play")


def add_verbosity(parser: argparse.ArgumentParser, default=0) -> None:
    """-v/--verbose and -q/--quiet (before or after the command: the subcommands' default is
    argparse.SUPPRESS, so that they do not undo the value given before)."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("-v", "--verbose", dest="verbosity", action="store_const", const=1, default=default,
                       help="also the debug messages")
    group.add_argument("-q", "--quiet", dest="verbosity", action="store_const", const=-1, default=default,
                       help="only warnings and errors (no progress)")


def _first_word(argv: list[str]) -> str | None:
    """The first argument that is not an option: the command (global options take no value)."""
    return next((a for a in argv if not a.startswith("-")), None)


def _add_commands(subparsers, tree: dict, argv: list[str] | None) -> None:
    """A subparser per command of `tree`; the one `argv` names (every one when argv is None)
    gets its arguments from its module, the others only their help line."""
    word = None if argv is None else _first_word(argv)
    for name, (first, second) in tree.items():
        if isinstance(second, dict):
            sub = subparsers.add_parser(name, help=first, description=f"`lvs {name} COMMAND`: {first}")
            if argv is None or name == word:
                rest = None if argv is None else argv[argv.index(name) + 1:]
                group = sub.add_subparsers(title="commands", metavar="COMMAND", dest=f"{name}_command",
                                           required=True)
                _add_commands(group, second, rest)
            continue
        sub = subparsers.add_parser(name, help=second)
        if argv is None or name == word:
            module = importlib.import_module(first)
            module.add_arguments(sub)
            add_verbosity(sub, default=argparse.SUPPRESS)
            sub.set_defaults(run=module.run, parser=sub, module=first,
                             argv=[] if argv is None else argv[argv.index(name) + 1:])


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The `lvs` tree; with argv, only the command it names is given its arguments (the rest
    list their names and help), without, every command."""
    parser = argparse.ArgumentParser(
        prog="lvs", description="Linear visual servoing of a humanoid leg on ROS 2: the commands.",
        epilog="`lvs COMMAND --help` gives a command's options, e.g. `lvs demo --help`, `lvs bag info --help`.")
    add_verbosity(parser)
    commands = parser.add_subparsers(title="commands", metavar="COMMAND", dest="command")
    _add_commands(commands, COMMANDS, argv)
    return parser


def standalone(add_arguments, run, prog: str, argv=None, takes_ros_args: bool = False) -> int:
    """One command's parser on its own (`lvs_ros.cli.X.main(argv)`, as the tree parses it);
    takes_ros_args: `--ros-args ...` goes to args.ros_args."""
    argv = join_negative_lists(list(sys.argv[1:] if argv is None else argv))
    parser = argparse.ArgumentParser(prog=prog)
    add_arguments(parser)
    add_verbosity(parser)
    parser.set_defaults(parser=parser, argv=split_ros_args(argv)[0])
    args = parse(parser, argv, lambda args: takes_ros_args)
    from .logs import configure_logging
    configure_logging(args.verbosity)
    return int(run(args) or 0)


def split_ros_args(argv: list[str]) -> tuple[list[str], list[str]]:
    """(own arguments, `--ros-args ...`) of a command line."""
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        return argv[:i], argv[i:]
    return argv, []


def parse(parser: argparse.ArgumentParser, argv: list[str], takes_ros_args) -> argparse.Namespace:
    """argv parsed; `--ros-args ...` in args.ros_args where takes_ros_args(args), arguments a
    passthrough command (args.passthrough) hands on in args.extra, anything else unknown an
    error of the command's parser."""
    own, ros_args = split_ros_args(argv)
    args, extra = parser.parse_known_args(own)
    if not takes_ros_args(args):
        extra, ros_args = extra + ros_args, []
    if extra and not getattr(args, "passthrough", False):
        getattr(args, "parser", parser).error(f"unrecognized arguments: {' '.join(extra)}")
    args.ros_args, args.extra = ros_args, extra
    return args


def main(argv=None) -> int:
    argv = join_negative_lists(list(sys.argv[1:] if argv is None else argv))
    parser = build_parser(split_ros_args(argv)[0])
    args = parse(parser, argv, lambda args: getattr(args, "module", None) in ROS_ARGS_COMMANDS)
    if not hasattr(args, "run"):
        parser.print_help(sys.stderr)
        return 2
    from .logs import configure_logging, log_arguments
    configure_logging(args.verbosity)
    log_arguments(args)
    try:
        return int(args.run(args) or 0)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
