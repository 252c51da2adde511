"""Reading bags written by rosbag2 itself, damaged copies, stale metadata; `lvs bag info`."""
from __future__ import annotations

import pathlib

import pytest
import yaml
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import Reader

from lvs_ros.cli import bag_info
from lvs_ros.bag.format import BagError
from lvs_ros.bag.reader import BagReader, reindex
from lvs_ros.cli.bag_reindex import main as reindex_main
from lvs_ros.bag.writer import BagWriter

ROSBAG2 = pathlib.Path(__file__).resolve().parents[1] / "data" / "rosbag2"


def _copy(name: str, dst: pathlib.Path) -> pathlib.Path:
    """A writable copy of a shared (read-only) bag."""
    out = dst / name
    out.mkdir()
    for f in (ROSBAG2 / name).iterdir():
        (out / f.name).write_bytes(f.read_bytes())
    return out


def _cut(path: pathlib.Path, fraction: float) -> None:
    data = path.read_bytes()
    path.write_bytes(data[:int(len(data) * fraction)])


def _read_all(reader):
    out = []
    try:
        for m in reader.messages():
            out.append(m)
    except BagError as exc:
        return out, str(exc)
    return out, None


def test_reads_the_rosbag2_bags():
    talker = BagReader(ROSBAG2 / "talker").info()
    assert talker.from_metadata and talker.version == 4 and talker.message_count == 20
    assert {t.name: (t.type, t.message_count) for t in talker.topics} == {
        "/topic": ("std_msgs/msg/String", 10), "/rosout": ("rcl_interfaces/msg/Log", 10),
        "/parameter_events": ("rcl_interfaces/msg/ParameterEvent", 0)}
    rosout = next(t for t in talker.topics if t.name == "/rosout")
    assert rosout.offered_qos_profiles[0]["durability"] == "transient_local"
    assert rosout.offered_qos_profiles[0]["lifespan"] == {"sec": 10, "nsec": 0}
    assert talker.files[0].chunk_compression == ("zstd",)

    cdr = BagReader(ROSBAG2 / "cdr_test")
    msgs, err = _read_all(cdr)
    assert err is None
    assert [m.topic for m in msgs].count("/test_topic") == 3
    assert [m.topic for m in msgs].count("/array_topic") == 4
    assert [m.log_time for m in msgs] == sorted(m.log_time for m in msgs)
    assert cdr.info().version == 7

    wrong = BagReader(ROSBAG2 / "wrong_rmw_test").info()
    assert {t.serialization_format for t in wrong.topics} == {"wrong_format"}


def test_a_bare_mcap_file_is_read_from_its_summary():
    info = BagReader(ROSBAG2 / "cdr_test" / "cdr_test_0.mcap").info()
    assert not info.from_metadata
    assert info.message_count == 7
    assert {t.name: t.message_count for t in info.topics} == {"/test_topic": 3,
                                                              "/array_topic": 4}


@pytest.mark.parametrize("name,file", [("cdr_test", "cdr_test_0.mcap"),
                                       ("talker", "talker.mcap")])
def test_a_cut_copy_yields_its_intact_part_then_a_clear_error(tmp_path, name, file):
    full, _ = _read_all(BagReader(ROSBAG2 / name))
    bag = _copy(name, tmp_path)
    _cut(bag / file, 0.5)
    reader = BagReader(bag)
    assert any("not closed properly" in n for n in reader.notes)
    msgs, err = _read_all(reader)
    assert err is not None and "readable up to byte" in err and file in err
    assert 0 < len(msgs) <= len(full)
    # what it yields is the start of the recording, byte for byte
    by_order = sorted(full, key=lambda m: (m.log_time, m.topic))
    got = sorted(msgs, key=lambda m: (m.log_time, m.topic))
    assert [(m.topic, m.data) for m in got] == [(m.topic, m.data) for m in by_order[:len(got)]]
    assert reader.info().message_count == len(msgs)


def test_garbage_is_not_an_mcap_file(tmp_path):
    (tmp_path / "x.mcap").write_bytes(b"hello world, not a bag at all")
    with pytest.raises(BagError, match="not an MCAP file"):
        BagReader(tmp_path / "x.mcap")
    with pytest.raises(BagError, match="does not exist"):
        BagReader(tmp_path / "nothing")


def _small_bag(path, n=4):
    from std_msgs.msg import String
    w = BagWriter(path)
    w.add_topic("/a", "std_msgs/msg/String")
    for i in range(n):
        w.write("/a", serialize_message(String(data=f"m{i}")), 10 + i)
    w.close()


def test_missing_or_stale_metadata_is_recomputed_and_reindex_rewrites_it(tmp_path):
    bag = tmp_path / "bag"
    _small_bag(bag)
    meta = bag / "metadata.yaml"
    good = yaml.safe_load(meta.read_text())

    meta.unlink()
    reader = BagReader(bag)
    assert any("missing" in n for n in reader.notes)
    assert reader.info().message_count == 4 and not reader.info().from_metadata

    stale = yaml.safe_load(yaml.safe_dump(good))
    stale["rosbag2_bagfile_information"]["message_count"] = 1
    meta.write_text(yaml.safe_dump(stale))
    reader = BagReader(bag)
    assert any("the files hold 4" in n for n in reader.notes)
    assert reader.info().message_count == 4

    assert reindex_main([str(bag)]) == 0
    fresh = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
    assert fresh["version"] == 9 and fresh["message_count"] == 4
    assert fresh["topics_with_message_count"][0]["message_count"] == 4
    assert fresh["topics_with_message_count"][0]["topic_metadata"]["type_description_hash"] \
        == good["rosbag2_bagfile_information"]["topics_with_message_count"][0][
            "topic_metadata"]["type_description_hash"]
    assert BagReader(bag).info().from_metadata
    with Reader(bag) as r:
        assert r.message_count == 4


def test_reindex_of_a_cut_recording(tmp_path):
    bag = tmp_path / "bag"
    _small_bag(bag, n=3)
    mcap = bag / "bag_0.mcap"
    data = mcap.read_bytes()
    mcap.write_bytes(data[:len(data) - 200])   # the footer and part of the summary go
    reindex(bag)
    info = BagReader(bag).info()
    assert not info.from_metadata          # the file is still unfinished
    assert info.message_count == 3


def test_info_of_talker(capsys):
    assert bag_info.main([str(ROSBAG2 / "talker")]) == 0
    out = capsys.readouterr().out
    assert "Files:             talker.mcap" in out
    assert "Storage id:        mcap" in out
    assert "Messages:          20" in out
    assert "Duration:          4.531096768s" in out
    assert "(1585866235.112411371)" in out and "(1585866239.643508139)" in out
    assert "Topic: /topic | Type: std_msgs/msg/String | Count: 10 | " \
           "Serialization Format: cdr" in out
    assert "Topic: /rosout | Type: rcl_interfaces/msg/Log | Count: 10 | " \
           "Serialization Format: cdr" in out
    assert "Chunk compression: zstd" in out


def test_info_of_a_missing_bag_is_a_clear_error(tmp_path, capsys):
    assert bag_info.main([str(tmp_path / "nope")]) == 1
    err = capsys.readouterr().err
    assert "does not exist" in err and "Traceback" not in err


def test_info_of_an_unsupported_storage(tmp_path, capsys):
    bag = _copy("cdr_test", tmp_path)
    meta = bag / "metadata.yaml"
    meta.write_text(meta.read_text().replace("storage_identifier: mcap",
                                             "storage_identifier: sqlite3"))
    assert bag_info.main([str(bag)]) == 1
    assert "storage 'sqlite3' is not supported" in capsys.readouterr().err


def test_info_reads_every_chunk_and_names_the_first_corrupt_one(tmp_path, capsys):
    """64 corrupted bytes inside a chunk: the summary still reads, `lvs bag info` does not call
    the bag fine (exit 1, the chunk's byte offset named); --summary-only reads the summary."""
    import shutil
    import struct
    bag = tmp_path / "talker"
    shutil.copytree(ROSBAG2 / "talker", bag)
    mcap = next(bag.glob("*.mcap"))
    data = bytearray(mcap.read_bytes())
    offset = 8
    while data[offset] != 0x06:        # the first chunk record
        offset += 9 + struct.unpack_from("<Q", data, offset + 1)[0]
    length = struct.unpack_from("<Q", data, offset + 1)[0]
    middle = offset + 9 + length // 2
    data[middle:middle + 64] = bytes(b ^ 0xFF for b in data[middle:middle + 64])
    mcap.write_bytes(bytes(data))
    assert bag_info.main([str(bag), "--summary-only"]) == 0
    capsys.readouterr()
    assert bag_info.main([str(bag)]) == 1
    err = capsys.readouterr().err
    assert f"chunk at byte {offset} is corrupt" in err, err
    assert bag_info.main([str(ROSBAG2 / "talker")]) == 0
    assert "CRCs match" in capsys.readouterr().out
