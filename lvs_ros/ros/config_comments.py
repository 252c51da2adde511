"""Write each config/<node>.yaml key's `#:` comment from the node's schema (ros/schemas.py):
its type, unit, range and whether it may change at run time, so that the files say what the
nodes enforce. `--check` only lists the lines that are out of date (exit 1 if any).

    python -m lvs_ros.ros.config_comments [--check] [CONFIG_DIR]
"""
from __future__ import annotations

import argparse
import pathlib
import sys

from .parameters import stale_schema_lines, with_schema_lines
from .schemas import SCHEMAS

CONFIG = pathlib.Path(__file__).resolve().parents[2] / "config"


def node_files(config: pathlib.Path) -> list[pathlib.Path]:
    """The parameter files of config/ that belong to a node of SCHEMAS (<node>.yaml)."""
    return [config / f"{node}.yaml" for node in SCHEMAS if (config / f"{node}.yaml").exists()]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lvs_ros.ros.config_comments", description=__doc__.split("\n\n")[0])
    ap.add_argument("config", nargs="?", type=pathlib.Path, default=CONFIG,
                    help=f"the folder of <node>.yaml files (default: {CONFIG})")
    ap.add_argument("--check", action="store_true", help="list the out-of-date lines, change nothing")
    args = ap.parse_args(argv)
    stale = []
    for path in node_files(args.config):
        schema = SCHEMAS[path.stem]
        if args.check:
            stale += stale_schema_lines(path, schema)
            continue
        text = path.read_text()
        new = with_schema_lines(text, schema)
        if new != text:
            path.write_text(new)
            print(f"rewrote {path}")
    for line in stale:
        print(line)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
