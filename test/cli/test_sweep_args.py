"""`lvs sweep`'s default output folders: a graph sweep and the model's sweep of the same pairs
do not overwrite each other."""
import pytest

from lvs_ros.cli import sweep


@pytest.mark.parametrize("argv, out", [
    (["--methods", "lvs"], "out/sweep"),
    (["--graph"], "out/sweep_graph"),
    (["--graph", "--out", "elsewhere"], "elsewhere"),
])
def test_each_mode_has_its_own_default_out(monkeypatch, argv, out):
    seen = {}
    monkeypatch.setattr(sweep, "run_sweep", lambda args, command: seen.setdefault("out", args.out) and 0)
    sweep.main(argv)
    assert seen["out"] == out
