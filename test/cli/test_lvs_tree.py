"""The `lvs` argparse tree: every command listed with its help, every command's --help, unknown
commands and arguments as argparse errors, and a command's own module only imported for it."""
import pathlib
import subprocess
import sys

import pytest

from lvs_ros.cli import main as lvs

LEAVES = [(name,) for name, (_, sub) in lvs.COMMANDS.items() if not isinstance(sub, dict)] + \
         [(name, leaf) for name, (_, sub) in lvs.COMMANDS.items() if isinstance(sub, dict) for leaf in sub]


def test_lvs_help_lists_every_command_with_its_help(capsys):
    with pytest.raises(SystemExit) as exc:
        lvs.main(["--help"])
    out = capsys.readouterr().out
    assert exc.value.code == 0
    for name, (first, second) in lvs.COMMANDS.items():
        help_line = first if isinstance(second, dict) else second
        assert name in out and help_line[:40] in out


@pytest.mark.parametrize("words", LEAVES, ids=" ".join)
def test_every_command_has_its_own_help(words, capsys):
    with pytest.raises(SystemExit) as exc:
        lvs.main([*words, "--help"])
    out = capsys.readouterr().out
    assert exc.value.code == 0 and out.startswith(f"usage: lvs {' '.join(words)}")


def test_the_whole_tree_builds_without_conflicts():
    parser = lvs.build_parser()
    args = parser.parse_args(["demo", "--j3", "30", "--start=-6,30,70"])
    assert args.module == "lvs_ros.cli.demo" and args.j3 == 30.0 and args.start == (-6.0, 30.0, 70.0)


@pytest.mark.parametrize("argv, message", [
    (["frobnicate"], "invalid choice: 'frobnicate'"),
    (["bag", "frobnicate"], "invalid choice: 'frobnicate'"),
    (["bag"], "the following arguments are required: COMMAND"),
    (["demo", "--no-such-option"], "lvs demo: error: unrecognized arguments: --no-such-option"),
    (["demo", "--ros-args", "-p", "a:=1"], "lvs demo: error: unrecognized arguments: --ros-args"),
])
def test_unknown_commands_and_arguments_are_argparse_errors(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        lvs.main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2 and message in err
    if "choice" in message:
        assert "info" in err if argv[0] == "bag" else "demo" in err     # the choices


def test_no_command_prints_the_help_and_fails(capsys):
    assert lvs.main([]) == 2
    assert "commands" in capsys.readouterr().err


def test_negative_lists_after_a_space_reach_the_command(monkeypatch):
    from lvs_ros.cli import sweep
    seen = {}
    monkeypatch.setattr(sweep, "run_sweep", lambda args, command: seen.update(j3=args.j3, command=command) or 0)
    assert lvs.main(["sweep", "--quick", "--j3", "-5", "10"]) == 0
    assert seen == {"j3": [-5.0, 10.0], "command": "lvs sweep --quick --j3 -5 10"}


def test_ros_args_go_to_the_recorder_and_player_only(monkeypatch):
    from lvs_ros.bag import recorder
    seen = {}
    monkeypatch.setattr(recorder, "record", lambda options, ros_args, use_sim_time: seen.update(
        output=options.output, ros_args=ros_args, sim=use_sim_time) or 0)
    assert lvs.main(["bag", "record", "-o", "B", "/t", "--use-sim-time", "--ros-args", "-r", "__ns:=/x"]) == 0
    assert seen == {"output": "B", "ros_args": ["--ros-args", "-r", "__ns:=/x"], "sim": True}


def test_bench_tracking_hands_its_arguments_to_its_own_parser(monkeypatch):
    from lvs_ros.bench import tracking_scenes
    seen = {}
    monkeypatch.setattr(tracking_scenes, "main", lambda argv: seen.setdefault("argv", argv) and 0)
    assert lvs.main(["bench", "tracking", "--poses", "2", "--json", "x.json"]) == 0
    assert seen["argv"] == ["--poses", "2", "--json", "x.json"]


def test_help_imports_no_command_module_and_no_logging():
    code = ("import sys; from lvs_ros.cli import main\n"
            "try:\n    main.main(['--help'])\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in sys.modules if m.startswith('lvs_ros.') and m != 'lvs_ros.cli.main'"
            " and m != 'lvs_ros.cli'), 'numpy' in sys.modules, 'logging' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip().splitlines()[-1] == "[] False False", out.stderr


def _talker(tmp_path):
    import shutil
    src = pathlib.Path(__file__).resolve().parents[1] / "data" / "rosbag2" / "talker"
    return shutil.copytree(src, tmp_path / "talker")


@pytest.mark.parametrize("flags, logged", [([], True), (["-q"], False), (["-v"], True)],
                         ids=["default", "quiet", "verbose"])
def test_results_on_stdout_diagnostics_through_logging_on_stderr(tmp_path, capsys, flags, logged):
    bag = _talker(tmp_path)
    assert lvs.main([*flags, "bag", "reindex", str(bag)]) == 0
    out, err = capsys.readouterr()
    assert out == "" and ("wrote" in err) == logged
    assert lvs.main(["bag", "info", str(bag), *flags]) == 0          # -q/-v after the command too
    out, err = capsys.readouterr()
    assert "Messages:" in out and "CRCs match" in out
    # -v: the parsed arguments as a debug message; otherwise nothing on stderr
    assert ("summary_only=False" in err) if flags == ["-v"] else err == ""


def test_errors_are_shown_even_when_quiet(tmp_path, capsys):
    assert lvs.main(["-q", "bag", "info", str(tmp_path / "none")]) == 1
    out, err = capsys.readouterr()
    assert out == "" and "lvs bag info: error:" in err and "does not exist" in err
