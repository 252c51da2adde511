"""`lvs record` (python -m lvs_ros.bag.recorder): topics that appear after it started, a clean
finish on SIGINT/SIGTERM, and a readable file after SIGKILL."""
from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys

import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

import lvs_ros
from lvs_ros.bag.format import BagError, type_description_hash
from lvs_ros.bag.reader import BagReader, reindex
from ros_helpers import readable_messages, spin_until

N = 20
CHATTER = "/lvs_bag_test/chatter"
JOINTS = "/lvs_bag_test/joints"


def _env():
    env = os.environ.copy()
    here = str(pathlib.Path(lvs_ros.__file__).resolve().parents[1])
    env["PYTHONPATH"] = here + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _record_some(ros_node, bag, *extra):
    """Start the recorder, then the publishers (so it must find them by re-polling), publish
    N messages on each and wait until the recorder has flushed them all to the file."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    p = subprocess.Popen([sys.executable, "-m", "lvs_ros.bag.recorder", "-o", str(bag),
                          CHATTER, JOINTS, "--flush-interval", "0.2", *extra],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    chatter = ros_node.create_publisher(String, CHATTER, qos)
    joints = ros_node.create_publisher(JointState, JOINTS, qos)
    assert spin_until(ros_node, lambda: chatter.get_subscription_count() > 0 and
                      joints.get_subscription_count() > 0, timeout=30), _stop(p)
    for i in range(N):
        chatter.publish(String(data=f"msg {i}"))
        joints.publish(JointState(name=["j0", "j1"], position=[float(i), -1.0],
                                  velocity=[0.5, 0.25], effort=[1.0, 2.0]))
    assert spin_until(ros_node, lambda: readable_messages(bag) >= 2 * N, timeout=30), _stop(p)
    return p


def _stop(p, sig=signal.SIGINT):
    if p.poll() is None:
        p.send_signal(sig)
    try:
        out, err = p.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
    return p.returncode, out, err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_closes_the_bag_properly(ros_node, tmp_path, sig):
    bag = tmp_path / "bag"
    p = _record_some(ros_node, bag, "--compression", "zstd")
    rc, out, err = _stop(p, sig)
    assert rc == 0, err
    assert "Traceback" not in err
    assert f"wrote {2 * N} messages on 2 topics" in err     # the summary is a log line (stderr)

    info = BagReader(bag).info()
    assert info.from_metadata and not info.notes and info.files[0].complete
    assert {t.name: t.message_count for t in info.topics} == {CHATTER: N, JOINTS: N}
    for t in info.topics:
        assert t.type_description_hash == type_description_hash(t.type)
        (offer,) = t.offered_qos_profiles
        assert (offer["reliability"], offer["durability"]) == ("reliable", "volatile")

    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as r:
        assert {c.topic: c.msgcount for c in r.connections} == {CHATTER: N, JOINTS: N}
        chat, pos = [], []
        for c, _, raw in r.messages():
            m = store.deserialize_cdr(raw, c.msgtype)
            if c.topic == CHATTER:
                chat.append(m.data)
            else:
                pos.append(m.position[0])
                np.testing.assert_array_equal(m.velocity, [0.5, 0.25])
    assert chat == [f"msg {i}" for i in range(N)]
    assert pos == [float(i) for i in range(N)]


def test_sigkill_leaves_a_readable_bag(ros_node, tmp_path):
    bag = tmp_path / "bag"
    p = _record_some(ros_node, bag)
    p.kill()
    p.communicate(timeout=20)
    assert p.returncode == -signal.SIGKILL

    reader = BagReader(bag)
    assert any("not closed properly" in n for n in reader.notes)
    msgs = []
    with pytest.raises(BagError, match="ends without a footer"):
        for m in reader.messages():
            msgs.append(m)
    assert len(msgs) == 2 * N > 0
    info = reader.info()
    assert {t.name: t.message_count for t in info.topics} == {CHATTER: N, JOINTS: N}

    reindex(bag)     # metadata.yaml now matches what is readable
    assert BagReader(bag).info().message_count == 2 * N
    # tools that need the MCAP summary (rosbags) can read it once it is repaired
    reindex(bag, repair=True)
    assert (bag / "bag_0.mcap.orig").exists()
    assert BagReader(bag).info().from_metadata
    with Reader(bag) as r:
        assert {c.topic: c.msgcount for c in r.connections} == {CHATTER: N, JOINTS: N}
        assert sum(1 for _ in r.messages()) == 2 * N


def test_duration_ends_the_recording_with_a_valid_empty_bag(tmp_path):
    bag = tmp_path / "empty"
    p = subprocess.run([sys.executable, "-m", "lvs_ros.bag.recorder", "-o", str(bag),
                        "/lvs_bag_test/nobody", "--duration", "0.5"],
                       capture_output=True, text=True, env=_env(), timeout=30)
    assert p.returncode == 0, p.stderr
    assert "wrote 0 messages on 0 topics" in p.stderr
    info = BagReader(bag).info()
    assert info.from_metadata and info.message_count == 0 and info.files[0].complete
    with Reader(bag) as r:
        assert r.message_count == 0


def test_nothing_to_record_is_a_usage_error(tmp_path):
    p = subprocess.run([sys.executable, "-m", "lvs_ros.bag.recorder", "-o",
                        str(tmp_path / "x")], capture_output=True, text=True, env=_env(),
                       timeout=30)
    assert p.returncode == 2 and "give topics to record, or --all" in p.stderr
