"""`lvs bag reindex DIR`: regenerate metadata.yaml from the .mcap files (--repair: first rewrite
the files of a recording that was not closed properly)."""
from __future__ import annotations

import argparse
import logging
import sys

from .main import standalone

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = __doc__
    parser.add_argument("path", help="bag directory")
    parser.add_argument("--repair", action="store_true",
                        help="also rewrite .mcap files that were not closed properly (the "
                             "originals are kept as .mcap.orig)")


def run(args) -> int:
    from ..bag.format import BagError
    from ..bag.reader import reindex
    try:
        out = reindex(args.path, repair=args.repair)
    except BagError as exc:
        log.error(f"lvs bag reindex: error: {exc}")
        return 1
    log.info(f"wrote {out}")
    return 0


def main(argv=None) -> int:
    """`python -m lvs_ros.bag.reader` and tests: `lvs bag reindex` on its own."""
    return standalone(add_arguments, run, "lvs bag reindex", argv)


if __name__ == "__main__":
    sys.exit(main())
