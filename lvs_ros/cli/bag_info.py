"""`lvs bag info PATH`: files, size, duration, start/end, topics and counts of a bag, and every
chunk read and its CRC checked (the first corrupt one is named, exit status 1)."""
from __future__ import annotations

import argparse
import logging
import sys

from .main import standalone

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = __doc__
    parser.add_argument("path", help="bag directory or .mcap file")
    parser.add_argument("--summary-only", action="store_true",
                        help="read the summary only, not every chunk (fast; a corrupt chunk goes unseen)")


def run(args) -> int:
    from ..bag.format import BagError
    from ..bag.info import format_info
    from ..bag.reader import BagReader
    try:
        reader = BagReader(args.path)
        print(format_info(reader.info()))
        if not args.summary_only:
            messages, chunks, without_crc = reader.verify()
            crcs = "CRCs match" if not without_crc else \
                f"CRCs match in {chunks - without_crc}; {without_crc} chunks carry no CRC (not checked)"
            print(f"{'Verified:':<19}{chunks} chunks, {messages} messages read, {crcs}")
    except BagError as exc:
        log.error(f"lvs bag info: error: {exc}")
        return 1
    return 0


def main(argv=None) -> int:
    """`python -m lvs_ros.bag.info` and tests: `lvs bag info` on its own."""
    return standalone(add_arguments, run, "lvs bag info", argv)


if __name__ == "__main__":
    sys.exit(main())
