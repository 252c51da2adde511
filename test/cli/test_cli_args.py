"""The `lvs` command line: negative comma lists after a space are values, not options."""
from lvs_ros.cli.main import join_negative_lists


def test_negative_triples_after_a_space_become_values():
    argv = ["--start", "-6,30,70", "--target", "10,45,85", "--target-xyz", "-0.1,2e-3,-3",
            "--j3", "-5", "-p", "a:=1"]
    assert join_negative_lists(argv) == ["--start=-6,30,70", "--target", "10,45,85",
                                         "--target-xyz=-0.1,2e-3,-3", "--j3", "-5", "-p", "a:=1"]


def test_demo_parser_takes_them():
    import argparse
    from lvs_ros.cli.demo import triple
    ap = argparse.ArgumentParser()
    ap.add_argument("--start", type=triple)
    args = ap.parse_args(join_negative_lists(["--start", "-6,30,70"]))
    assert args.start == (-6.0, 30.0, 70.0)
