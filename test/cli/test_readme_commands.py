"""Every `lvs ...` command line of the README's and docs' code blocks (indented four spaces)
parses in the `lvs` tree: no option of theirs has been renamed or lost."""
import pathlib
import re
import shlex

import pytest

from lvs_ros.cli import main as lvs

PLACEHOLDER = re.compile(r"^[A-Z][A-Z_]*$")
ROOT = pathlib.Path(__file__).resolve().parents[2]


def command_lines():
    """(file:line, argv) of every full `lvs` command in an indented code block (without a
    comment or a remark in brackets); synopses with [optional] parts or ... are left out."""
    for path in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        lines = path.read_text().splitlines()
        k = 0
        while k < len(lines):
            line, where = lines[k], f"{path.name}:{k + 1}"
            while line.rstrip().endswith("\\") and k + 1 < len(lines):
                k += 1
                line = line.rstrip()[:-1] + " " + lines[k].strip()
            k += 1
            if not line.startswith("    lvs ") or "[" in line or "..." in line:
                continue
            for part in line.split("#")[0].split("(")[0].split("&&"):
                argv = shlex.split(part)
                if argv and argv[0] == "lvs":
                    # a placeholder (BAG, MS) stands for a value: a number parses as any of them
                    yield where, [PLACEHOLDER.sub("1", a) for a in argv[1:]]


COMMANDS = list(command_lines())


def test_the_readme_has_commands():
    assert sum(where.startswith("README") for where, _ in COMMANDS) >= 15


@pytest.mark.parametrize("where, argv", COMMANDS, ids=[w for w, _ in COMMANDS])
def test_documented_command_parses(where, argv):
    argv = lvs.join_negative_lists(argv)
    own, _ = lvs.split_ros_args(argv)
    parser = lvs.build_parser(own)
    args, extra = parser.parse_known_args(own)
    assert hasattr(args, "run"), where
    assert not extra or getattr(args, "passthrough", False), f"{where}: unknown {extra}"
