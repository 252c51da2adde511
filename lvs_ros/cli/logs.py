"""The `lvs` commands' logging: diagnostics and progress of every lvs_ros module
(logging.getLogger(__name__)) on stderr, results printed to stdout. Imported once the command
line is parsed, so that `lvs --help` does not pay for the logging module."""
from __future__ import annotations

import logging
import sys


class _StderrHandler(logging.StreamHandler):
    """A handler on the sys.stderr of the moment (a redirect, pytest's capture), not on the one
    of the time it was made."""

    def __init__(self):
        super().__init__(sys.stderr)

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):
        pass


def configure_logging(verbosity: int = 0) -> None:
    """The diagnostics and progress of every lvs_ros module (logging.getLogger(__name__)) on
    stderr, as bare messages: INFO and above by default, WARNING and above with -q (verbosity
    < 0), DEBUG with -v (> 0). Results (tables, JSON, report lines) are printed to stdout."""
    logger = logging.getLogger("lvs_ros")
    for handler in [h for h in logger.handlers if isinstance(h, _StderrHandler)]:
        logger.removeHandler(handler)
    handler = _StderrHandler()
    handler.setFormatter(logging.Formatter("%(message)s"))
    logger.addHandler(handler)
    logger.setLevel(logging.WARNING if verbosity < 0 else logging.DEBUG if verbosity > 0 else logging.INFO)


def log_arguments(args) -> None:
    """-v: the parsed arguments of the command, as one debug message."""
    logging.getLogger("lvs_ros.cli").debug(
        f"{args.parser.prog}: " + ", ".join(f"{k}={v!r}" for k, v in sorted(vars(args).items())
                                           if k not in ("parser", "run", "module")))
