"""The `lvs` command. Subcommands:

  lvs fit       offline least-squares fits (3-DOF beside the paper, 4-DOF R(j3) table; --from-bag)
  lvs launch    start the node graph (lvs launch sim)
  lvs demo      servo the tip onto the target in simulation and report
  lvs explore   move the simulated leg through the region and record a bag (for lvs fit --from-bag)
  lvs record    record topics into a rosbag2-layout MCAP bag
  lvs play      replay a bag onto live topics
  lvs bench     pipeline, control-law, fit and growth benchmarks with a report
  lvs sweep     robustness sweep: LVS, IBVS and PBVS under calibration errors
  lvs calibrate stereo calibration from chessboard views (folders, videos, a bag, live, --sim)
  lvs bag info  describe a bag (lvs bag reindex: rebuild metadata / repair a killed recording)
"""
from __future__ import annotations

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

COMMANDS = {
    "fit": "lvs_ros.cli.fit",
    "launch": "lvs_ros.cli.launch",
    "demo": "lvs_ros.cli.demo",
    "explore": "lvs_ros.cli.explore",
    "record": "lvs_ros.bag.recorder",
    "play": "lvs_ros.bag.player",
    "sweep": "lvs_ros.cli.sweep",
    "bench": "lvs_ros.cli.bench",
    "calibrate": "lvs_ros.cli.calibrate",
    "bag": None,
}
BAG_COMMANDS = {"info": "lvs_ros.bag.info", "record": "lvs_ros.bag.recorder", "play": "lvs_ros.bag.player",
                "reindex": ("lvs_ros.bag.reader", "reindex_main")}


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv else 2
    command, rest = argv[0], join_negative_lists(argv[1:])
    if command == "bag":
        if not rest or rest[0] not in BAG_COMMANDS:
            print("usage: lvs bag {info,record,play,reindex} ...", file=sys.stderr)
            return 2
        module, rest = BAG_COMMANDS[rest[0]], rest[1:]
    elif command in COMMANDS:
        module = COMMANDS[command]
    else:
        print(f"lvs: unknown command {command!r}\n{__doc__}", file=sys.stderr)
        return 2
    module, function = module if isinstance(module, tuple) else (module, "main")
    try:
        return int(getattr(importlib.import_module(module), function)(rest) or 0)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
