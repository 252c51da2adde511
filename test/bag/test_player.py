"""`lvs play` (python -m lvs_ros.bag.player) replaying rosbag2's own bags onto live topics."""
from __future__ import annotations

import os
import pathlib
import subprocess
import sys

from rclpy.qos import QoSProfile, ReliabilityPolicy

import lvs_ros
from lvs_ros.bag.format import BagError
from lvs_ros.bag.reader import BagReader
from lvs_ros.bag.writer import BagWriter
from ros_helpers import readable_messages, spin_until

ROSBAG2 = pathlib.Path(__file__).resolve().parents[1] / "data" / "rosbag2"
SUB_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def _env():
    """The subprocess imports the same lvs_ros as this test (source tree or install)."""
    env = os.environ.copy()
    here = str(pathlib.Path(lvs_ros.__file__).resolve().parents[1])
    env["PYTHONPATH"] = here + os.pathsep + env.get("PYTHONPATH", "")
    return env


def play(*args) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "lvs_ros.bag.player", *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=_env())


def finish(p: subprocess.Popen, timeout=30.0):
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
        raise AssertionError(f"player did not end:\n{out}\n{err}") from None
    assert "Traceback" not in err, err
    return p.returncode, out, err


def test_talker_plays_to_a_subscriber(ros_node):
    from std_msgs.msg import String
    got = []
    ros_node.create_subscription(String, "/topic", lambda m: got.append(m.data), SUB_QOS)
    p = play(ROSBAG2 / "talker", "--topics", "/topic", "--rate", "5",
             "--wait-for-subscribers", "20")
    assert spin_until(ros_node, lambda: len(got) >= 10, timeout=30), got
    rc, out, err = finish(p)
    assert rc == 0, err
    assert got == [f"Hello, world! {i}" for i in range(10)]
    assert "published 10 messages" in err      # the summary is a log line (stderr)


def test_cdr_test_plays_with_its_fields_intact(ros_node):
    from test_msgs.msg import Arrays, BasicTypes
    basic, arrays = [], []
    ros_node.create_subscription(BasicTypes, "/test_topic", basic.append, SUB_QOS)
    ros_node.create_subscription(Arrays, "/array_topic", arrays.append, SUB_QOS)
    p = play(ROSBAG2 / "cdr_test", "--wait-for-subscribers", "20")
    assert spin_until(ros_node, lambda: len(basic) >= 3 and len(arrays) >= 4, timeout=30)
    rc, out, err = finish(p)
    assert rc == 0, err
    assert (len(basic), len(arrays)) == (3, 4)
    for m in basic:
        assert m.int32_value == 123
        assert (m.bool_value, m.float64_value, m.uint64_value, m.int8_value) == \
            (False, 0.0, 0, 0)
    for m in arrays:
        assert list(m.string_values) == ["Complex Hello1", "Complex Hello2", "Complex Hello3"]
        assert list(m.bool_values) == [True, False, True]
        assert list(m.int64_values_default) == [0, 2**63 - 1, -2**63]
        assert list(m.uint64_values_default) == [0, 1, 2**64 - 1]
        assert list(m.string_values_default) == ["", "max value", "min value"]
        assert [d.int32_value for d in m.defaults_values] == [-30000] * 3


def test_wrong_serialization_format_is_refused_by_name():
    rc, out, err = finish(play(ROSBAG2 / "wrong_rmw_test"))
    assert rc != 0
    assert "serialization format 'wrong_format'" in err
    assert "published" not in out + err


def test_a_cut_copy_plays_its_readable_part_then_fails_clearly(ros_node, tmp_path):
    from test_msgs.msg import Arrays, BasicTypes
    bag = tmp_path / "cdr_test"
    bag.mkdir()
    for f in (ROSBAG2 / "cdr_test").iterdir():
        (bag / f.name).write_bytes(f.read_bytes())
    data = (bag / "cdr_test_0.mcap").read_bytes()
    (bag / "cdr_test_0.mcap").write_bytes(data[:len(data) // 2])
    readable = readable_messages(bag)
    assert 0 < readable < 7
    got = []
    ros_node.create_subscription(BasicTypes, "/test_topic", got.append, SUB_QOS)
    ros_node.create_subscription(Arrays, "/array_topic", got.append, SUB_QOS)
    p = play(bag, "--wait-for-subscribers", "20")
    assert spin_until(ros_node, lambda: len(got) >= readable, timeout=30)
    rc, out, err = finish(p)
    spin_until(ros_node, lambda: False, timeout=0.2)   # nothing more may come
    assert rc == 1
    assert "readable up to byte" in err and "cdr_test_0.mcap" in err
    assert len(got) == readable
    assert f"published {readable} messages" in err


def test_an_unknown_message_type_is_named(tmp_path):
    bag = tmp_path / "bag"
    with BagWriter(bag) as w:
        w.add_topic("/x", "nonexistent_msgs/msg/Foo", definition=("ros2msg", "int32 x\n"),
                    type_hash="")
        w.write("/x", b"\x00\x01\x00\x00\x01\x00\x00\x00", 1)
    rc, out, err = finish(play(bag))
    assert rc == 1
    assert "nonexistent_msgs/msg/Foo is not installed" in err


def test_clock_option_parses_like_ros2_bag_play():
    from lvs_ros.cli.play import parse_args
    assert parse_args(["b"]).clock == 0.0
    assert parse_args(["b", "--clock"]).clock == 40.0
    assert parse_args(["b", "--clock", "250"]).clock == 250.0
    for bad in ("0", "-5"):
        try:
            parse_args(["b", "--clock", bad])
        except SystemExit as exc:
            assert exc.code == 2
        else:
            raise AssertionError(f"--clock {bad} accepted")


def test_clock_publishes_the_bag_time_for_use_sim_time_nodes(ros_node, tmp_path):
    """With --clock the player is the time source: a use_sim_time node's clock follows the
    bag's log time (here in 2001, far from the wall clock), advancing, never before its start."""
    from rclpy.parameter import Parameter
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String
    t0 = 1_000_000_000 * 10**9                    # 2001-09-09, ns
    bag = tmp_path / "bag"
    with BagWriter(bag) as w:
        w.add_topic("/chatter", "std_msgs/msg/String")
        for k in range(6):
            w.write("/chatter", serialize_message(String(data=f"m{k}")), t0 + k * 200_000_000)
    end = t0 + 1_000_000_000
    ros_node.set_parameters([Parameter("use_sim_time", value=True)])
    clocks, got = [], []
    ros_node.create_subscription(
        Clock, "/clock", lambda m: clocks.append(m.clock.sec * 10**9 + m.clock.nanosec),
        QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT))
    ros_node.create_subscription(String, "/chatter", lambda m: got.append(m.data), SUB_QOS)
    p = play(bag, "--clock", "50", "--wait-for-subscribers", "20")
    assert spin_until(ros_node, lambda: len(got) >= 6, timeout=30), got
    rc, out, err = finish(p)
    assert rc == 0, err
    assert "/clock at 50 Hz" in err
    assert got == [f"m{k}" for k in range(6)]
    assert len(set(clocks)) >= 2, clocks
    assert clocks == sorted(clocks)
    assert all(t0 <= c < end + 10 * 10**9 for c in clocks), (clocks, t0)
    now = ros_node.get_clock().now().nanoseconds
    assert t0 <= now < end + 10 * 10**9
    assert ros_node.get_clock().ros_time_is_active


def test_without_clock_there_is_no_clock_publisher(ros_node, tmp_path):
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    bag = tmp_path / "bag"
    with BagWriter(bag) as w:
        w.add_topic("/chatter", "std_msgs/msg/String")
        for k in range(3):
            w.write("/chatter", serialize_message(String(data=f"m{k}")), 10**18 + k * 10**8)
    got, clock_publishers = [], []
    ros_node.create_subscription(String, "/chatter", lambda m: (
        got.append(m.data), clock_publishers.append(ros_node.count_publishers("/clock"))),
        SUB_QOS)
    p = play(bag, "--wait-for-subscribers", "20")
    assert spin_until(ros_node, lambda: len(got) >= 3, timeout=30), got
    rc, out, err = finish(p)
    assert rc == 0, err
    assert clock_publishers == [0, 0, 0]


def test_pace_options_are_checked_before_anything_plays(tmp_path):
    """--pace-on needs frames with a header stamp: sensor_msgs images by default, or the named
    --pace-source topics, which must be played; test/graph/test_replay.py plays paced."""
    import pytest
    from lvs_ros.bag.player import prepare
    from lvs_ros.cli.play import parse_args
    with pytest.raises(SystemExit):
        parse_args(["b", "--pace-source", "/x"])          # --pace-source without --pace-on
    bag = ROSBAG2 / "talker"
    topics = [t.name for t in BagReader(bag).info().topics]
    with pytest.raises(BagError, match="no sensor_msgs/msg/Image topic"):
        prepare(parse_args([str(bag), "--pace-on", "/answer"]))
    with pytest.raises(BagError, match="is not played"):
        prepare(parse_args([str(bag), "--topics", topics[0], "--pace-on", "/answer",
                            "--pace-source", "/elsewhere"]))
    with pytest.raises(BagError, match="has no header stamp"):      # std_msgs/String
        prepare(parse_args([str(bag), "--pace-on", "/answer", "--pace-source", topics[0]]))
    with pytest.raises(BagError, match="--pace-timeout"):
        prepare(parse_args([str(bag), "--pace-on", "/answer", "--pace-timeout", "0"]))
