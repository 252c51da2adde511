"""The bag writer's output, read back by the independent rosbags library and the mcap library."""
from __future__ import annotations

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from lvs_ros.bag.format import BagError, message_definition, type_description_hash
from lvs_ros.bag.writer import BagWriter

QOS = {"history": "keep_last", "depth": 7, "reliability": "best_effort",
       "durability": "transient_local", "deadline": {"sec": 9223372036, "nsec": 854775807},
       "lifespan": {"sec": 10, "nsec": 0}, "liveliness": "automatic",
       "liveliness_lease_duration": {"sec": 9223372036, "nsec": 854775807},
       "avoid_ros_namespace_conventions": False}


def _messages():
    """(topic, type, rclpy message) of three types, several each, with every array filled
    (rclpy.serialization pads a message whose last sequence is empty with junk bytes, which
    rosbags rejects; messages that come over DDS do not have them)."""
    from lvs_interfaces.msg import StereoFeatures
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    out = []
    for i in range(5):
        out.append(("/chatter", "std_msgs/msg/String", String(data=f"hello {i}")))
        js = JointState(name=["j0", "j1", "j2"], position=[0.1 * i, 0.2, -0.3],
                        velocity=[1.0, 2.0, float(i)], effort=[0.0, 0.5, 1.5])
        js.header.stamp.sec, js.header.stamp.nanosec, js.header.frame_id = 100 + i, 7, "base"
        out.append(("/joint_states", "sensor_msgs/msg/JointState", js))
    for i in range(3):
        f = StereoFeatures(tip=[1.0 + i, 2.0, 3.0, 4.0], tip_found=[True, i != 1],
                           tip_area=[10.0, 11.0], target=[5.0, 6.0, 7.0, 8.0 + i],
                           target_found=[False, True], target_area=[12.0, 13.0])
        f.header.frame_id = "left"
        out.append(("/lvs/features", "lvs_interfaces/msg/StereoFeatures", f))
    return out


def _write(path, compression="none"):
    msgs = _messages()
    with BagWriter(path, compression=compression) as w:
        for topic, type_name, _ in msgs:
            if not w.has_topic(topic):
                w.add_topic(topic, type_name, [QOS])
        for i, (topic, _, m) in enumerate(msgs):
            w.write(topic, serialize_message(m), 1_000_000_000 + i * 1000, 5 + i)
    return msgs


@pytest.mark.parametrize("compression", ["none", "zstd"])
def test_rosbags_reads_back_topics_counts_and_values(tmp_path, compression):
    bag = tmp_path / "bag"
    msgs = _write(bag, compression)
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert set(conns) == {"/chatter", "/joint_states", "/lvs/features"}
        assert {t: c.msgcount for t, c in conns.items()} == \
            {"/chatter": 5, "/joint_states": 5, "/lvs/features": 3}
        assert reader.message_count == 13
        for c in conns.values():
            assert c.digest == type_description_hash(c.msgtype) != ""
            assert c.ext.serialization_format == "cdr"
            (q,) = c.ext.offered_qos_profiles
            assert (q.depth, q.reliability.name, q.durability.name) == \
                (7, "BEST_EFFORT", "TRANSIENT_LOCAL")
            assert (q.lifespan.sec, q.lifespan.nsec) == (10, 0)
        # lvs_interfaces is not in rosbags' store: take its types from the bag's schema.
        feat = conns["/lvs/features"]
        store.register(get_types_from_msg(feat.msgdef.data, feat.msgtype))
        got = [(c.topic, store.deserialize_cdr(raw, c.msgtype), t)
               for c, t, raw in reader.messages()]
    assert [g[0] for g in got] == [m[0] for m in msgs]
    assert [g[2] for g in got] == [1_000_000_000 + i * 1000 for i in range(len(msgs))]
    for (topic, _, want), (_, have, _) in zip(msgs, got):
        if topic == "/chatter":
            assert have.data == want.data
        elif topic == "/joint_states":
            assert list(have.name) == list(want.name)
            for field in ("position", "velocity", "effort"):
                np.testing.assert_array_equal(getattr(have, field), getattr(want, field))
            assert (have.header.stamp.sec, have.header.stamp.nanosec,
                    have.header.frame_id) == (want.header.stamp.sec, 7, "base")
        else:
            for field in ("tip", "tip_area", "target", "target_area"):
                np.testing.assert_array_equal(getattr(have, field), getattr(want, field))
            assert list(have.tip_found) == list(want.tip_found)
            assert have.header.frame_id == "left"


def test_metadata_yaml_is_version_9_as_jazzy_writes_it(tmp_path):
    bag = tmp_path / "bag"
    _write(bag)
    doc = yaml.safe_load((bag / "metadata.yaml").read_text())
    info = doc["rosbag2_bagfile_information"]
    assert info["version"] == 9
    assert info["storage_identifier"] == "mcap"
    assert info["ros_distro"] == "jazzy"
    assert info["relative_file_paths"] == ["bag_0.mcap"]
    assert info["message_count"] == 13
    assert info["starting_time"]["nanoseconds_since_epoch"] == 1_000_000_000
    assert info["duration"]["nanoseconds"] == 12_000
    assert info["files"] == [{"path": "bag_0.mcap",
                              "starting_time": {"nanoseconds_since_epoch": 1_000_000_000},
                              "duration": {"nanoseconds": 12_000}, "message_count": 13}]
    assert info["compression_format"] == "" and info["compression_mode"] == ""
    assert info["custom_data"] is None
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    js = topics["/joint_states"]
    assert js["message_count"] == 5
    assert js["topic_metadata"]["type"] == "sensor_msgs/msg/JointState"
    assert js["topic_metadata"]["serialization_format"] == "cdr"
    assert js["topic_metadata"]["offered_qos_profiles"] == [QOS]
    assert js["topic_metadata"]["type_description_hash"].startswith("RIHS01_")


def test_mcap_profile_schemas_and_channels(tmp_path):
    bag = tmp_path / "bag"
    _write(bag, "zstd")
    with open(bag / "bag_0.mcap", "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert {ci.compression for ci in summary.chunk_indexes} == {"zstd"}
        schemas = {s.name: s for s in summary.schemas.values()}
        for ch in summary.channels.values():
            assert ch.message_encoding == "cdr"
            schema = summary.schemas[ch.schema_id]
            assert schema.encoding == "ros2msg"
            assert schema.data.decode() == message_definition(schema.name)[1]
            assert yaml.safe_load(ch.metadata["offered_qos_profiles"]) == [QOS]
            assert ch.metadata["topic_type_hash"] == type_description_hash(schema.name)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert yaml.safe_load(meta["rosbag2"]["serialized_metadata"])["message_count"] == 13
    text = schemas["sensor_msgs/msg/JointState"].data.decode()
    sep = "\n" + "=" * 80 + "\n"
    assert text.startswith("# This is a message that holds data")
    assert text.count(sep + "MSG: std_msgs/Header\n") == 1
    assert text.count(sep + "MSG: builtin_interfaces/Time\n") == 1
    assert text.index("MSG: std_msgs/Header") < text.index("MSG: builtin_interfaces/Time")
    feats = schemas["lvs_interfaces/msg/StereoFeatures"].data.decode()
    assert "float64[4] tip" in feats and sep + "MSG: std_msgs/Header\n" in feats


def test_an_existing_output_is_refused(tmp_path):
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "x").write_text("")
    with pytest.raises(BagError, match="already exists"):
        BagWriter(tmp_path / "bag")
    with pytest.raises(BagError, match="unknown compression"):
        BagWriter(tmp_path / "other", compression="bz2")


def test_anyreader_the_projects_reader_and_lvs_bag_info_read_it(tmp_path, capsys):
    from rosbags.highlevel import AnyReader

    from lvs_ros.bag.reader import BagReader
    from lvs_ros.cli import bag_info
    bag = tmp_path / "bag"
    msgs = _write(bag, "zstd")
    store = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([bag], default_typestore=store) as reader:
        assert {c.topic: c.msgcount for c in reader.connections} == \
            {"/chatter": 5, "/joint_states": 5, "/lvs/features": 3}
        chatter = [reader.deserialize(raw, c.msgtype).data
                   for c, _, raw in reader.messages() if c.topic == "/chatter"]
    assert chatter == [m.data for t, _, m in msgs if t == "/chatter"]
    info = BagReader(bag).info()
    assert info.from_metadata and info.message_count == 13 and info.files[0].complete
    assert bag_info.main([str(bag)]) == 0
    out = capsys.readouterr().out
    assert "Messages:          13" in out and "CRCs match" in out
    # what the recorder keeps that rosbags' writer does not: the publisher's send time and
    # the sequence number beside the receive time
    with open(bag / "bag_0.mcap", "rb") as f:
        stored = [m for _, _, m in make_reader(f).iter_messages(log_time_order=True)]
    assert [m.publish_time for m in stored] == [5 + i for i in range(13)]


# rosbags' rosbag2 Writer (pinned) keeps the chunk in progress in memory and writes
# metadata.yaml only at close(): a recording killed before close leaves nothing readable.
ROSBAGS_WRITER = """
import sys
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
store = get_typestore(Stores.ROS2_JAZZY)
w = Writer(sys.argv[1], version=9, storage_plugin=StoragePlugin.MCAP)
w.open()
c = w.add_connection("/chatter", "std_msgs/msg/String", typestore=store)
String = store.types["std_msgs/msg/String"]
for i in range(50):
    w.write(c, 1_000_000_000 + i, store.serialize_cdr(String(data=f"hello {i}"), "std_msgs/msg/String"))
print("written", flush=True)
sys.stdin.read()
"""
OUR_WRITER = """
import sys
from rclpy.serialization import serialize_message
from std_msgs.msg import String
from lvs_ros.bag.writer import BagWriter
w = BagWriter(sys.argv[1])
w.add_topic("/chatter", "std_msgs/msg/String")
for i in range(50):
    w.write("/chatter", serialize_message(String(data=f"hello {i}")), 1_000_000_000 + i)
w.flush()
print("written", flush=True)
sys.stdin.read()
"""


@pytest.mark.parametrize("writer, readable", [(ROSBAGS_WRITER, 0), (OUR_WRITER, 50)], ids=["rosbags", "ours"])
def test_why_the_recorder_has_its_own_writer_a_killed_recording(tmp_path, writer, readable):
    import signal
    import subprocess
    import sys

    from lvs_ros.bag.reader import BagReader
    bag = tmp_path / "bag"
    p = subprocess.Popen([sys.executable, "-c", writer, str(bag)], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "written"
    finally:
        p.send_signal(signal.SIGKILL)
        p.communicate(timeout=30)
    if readable == 0:
        assert not (bag / "metadata.yaml").exists() and (bag / "bag.mcap").stat().st_size == 0
        with pytest.raises(BagError):
            BagReader(bag).info()
    else:
        got = []
        with pytest.raises(BagError, match="recording was not closed"):
            got.extend(BagReader(bag).messages())
        assert len(got) == readable


def test_bag_info_says_when_chunks_carry_no_crc(tmp_path, capsys):
    """rosbags' writer leaves the chunk CRC 0 (not computed): lvs bag info reads the bag but
    does not claim to have checked it."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    from lvs_ros.cli import bag_info
    store = get_typestore(Stores.ROS2_JAZZY)
    String = store.types["std_msgs/msg/String"]
    with Writer(tmp_path / "rb", version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c = w.add_connection("/chatter", "std_msgs/msg/String", typestore=store)
        for i in range(3):
            w.write(c, 1_000_000_000 + i, store.serialize_cdr(String(data=f"hello {i}"), "std_msgs/msg/String"))
    assert bag_info.main([str(tmp_path / "rb")]) == 0
    out = capsys.readouterr().out
    assert "1 chunks, 3 messages read, CRCs match in 0; 1 chunks carry no CRC (not checked)" in out
    _write(tmp_path / "ours")
    assert bag_info.main([str(tmp_path / "ours")]) == 0
    assert "messages read, CRCs match\n" in capsys.readouterr().out
