"""A rosbag2-layout bag writer: DIR/metadata.yaml (version 9) and DIR/DIR_0.mcap (ros2 profile).

Messages are stored as the serialized CDR bytes they came in; nothing here needs rclpy.
Crash safety: MCAP chunks are small (chunk_size, 1 MiB by default) and each chunk goes to the
file in one unbuffered write as soon as it is full or flush() is called, so a process killed
with SIGKILL leaves a file that is readable up to its last complete chunk; metadata.yaml is
written when the bag is opened and when a topic is added, and rewritten at close().

The MCAP records are the mcap library's (mcap.writer); only the rosbag2 layout around them is
written here. rosbags' rosbag2 Writer (pinned, used by the tests to read bags back) does not
write the same bag, so the recorder does not use it:
- it keeps the chunk in progress in memory and writes metadata.yaml only at close(), so a killed
  recording leaves nothing readable (test/bag/test_writer.py shows both);
- it writes every message with publish_time = log_time and sequence 0 (the recorder stores the
  publisher's send time and sequence);
- its chunks carry no CRC (lvs bag info checks them), and it offers zstd but not lz4;
- it names the file DIR/DIR.mcap, not rosbag2's DIR/DIR_0.mcap, writes ros_distro "rosbags",
  and leaves out the channels' topic_type_hash that Jazzy's rosbag2 writes.
"""
from __future__ import annotations

import os
import pathlib
import time

from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, Writer

from lvs_ros.bag.format import (METADATA_FILE, METADATA_VERSION, PROFILE, ROS_DISTRO,
                                SERIALIZATION_FORMAT, STORAGE_ID, BagError, dump_yaml,
                                full_type_name, message_definition, normalize_qos,
                                qos_profiles_yaml, type_description_hash, write_text_atomic)

COMPRESSION = {"none": CompressionType.NONE, "zstd": CompressionType.ZSTD,
               "lz4": CompressionType.LZ4}
DEFAULT_CHUNK_SIZE = 1 << 20


class _UnbufferedFile:
    """A file the MCAP writer can use whose every write() reaches the OS at once.

    (mcap.writer wraps raw files in a BufferedWriter; this is not a RawIOBase on purpose.)"""

    def __init__(self, path: pathlib.Path):
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._pos = 0

    def write(self, data) -> int:
        view = memoryview(data)
        while view:
            n = os.write(self._fd, view)
            view = view[n:]
            self._pos += n
        return len(data)

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        pass

    def fsync(self) -> None:
        os.fsync(self._fd)

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


class _Topic:
    def __init__(self, name, type_name, serialization_format, qos, type_hash, channel_id):
        self.name = name
        self.type = type_name
        self.serialization_format = serialization_format
        self.offered_qos_profiles = qos
        self.type_hash = type_hash
        self.channel_id = channel_id
        self.count = 0


class BagWriter:
    """Write a bag directory. add_topic() each topic once, then write() its messages.

    `path` must not exist yet (or be an empty directory). `compression` is the MCAP chunk
    compression ("none", "zstd" or "lz4"); like rosbag2's storage presets it is not bag-level
    compression, so metadata.yaml keeps compression_format/mode empty.
    """

    def __init__(self, path, compression: str | None = None,
                 chunk_size: int = DEFAULT_CHUNK_SIZE, custom_data: dict | None = None):
        self.path = pathlib.Path(path)
        if self.path.exists() and (not self.path.is_dir() or any(self.path.iterdir())):
            raise BagError(f"{self.path} already exists; choose a new output directory")
        comp = (compression or "none").lower()
        if comp not in COMPRESSION:
            raise BagError(f"unknown compression {compression!r}; use one of "
                           f"{', '.join(COMPRESSION)}")
        self.compression = comp
        self.path.mkdir(parents=True, exist_ok=True)
        self.file_name = f"{self.path.name}_0.mcap"
        self.custom_data = dict(custom_data or {})
        self._file = _UnbufferedFile(self.path / self.file_name)
        self._mcap = Writer(self._file, chunk_size=chunk_size, compression=COMPRESSION[comp])
        self._mcap.start(profile=PROFILE, library=f"lvs_ros bag writer; {LIBRARY_IDENTIFIER}")
        self._topics: dict[str, _Topic] = {}
        self._schemas: dict[str, int] = {}
        self._start_ns: int | None = None
        self._end_ns: int | None = None
        self._dirty = False
        self._last_flush = time.monotonic()
        self._closed = False
        self._write_metadata()

    # -------------------------------------------------------------------------- topics

    def add_topic(self, name: str, type_name: str, offered_qos_profiles=(),
                  serialization_format: str = SERIALIZATION_FORMAT,
                  type_hash: str | None = None, definition: tuple[str, str] | None = None):
        """Register a topic. The schema is the installed message definition (with its
        dependencies) unless `definition` = (encoding, text) is given; the type hash is the
        installed one unless given."""
        self._check_open()
        if name in self._topics:
            raise BagError(f"topic {name} is already in the bag")
        type_name = full_type_name(type_name)
        if type_name not in self._schemas:
            encoding, text = definition if definition is not None else \
                message_definition(type_name)
            self._schemas[type_name] = self._mcap.register_schema(
                name=type_name, encoding=encoding, data=text.encode())
        qos = [normalize_qos(p) for p in offered_qos_profiles]
        if type_hash is None:
            type_hash = type_description_hash(type_name)
        metadata = {"offered_qos_profiles": qos_profiles_yaml(qos), "topic_type_hash": type_hash}
        channel_id = self._mcap.register_channel(
            topic=name, message_encoding=serialization_format,
            schema_id=self._schemas[type_name], metadata=metadata)
        self._topics[name] = _Topic(name, type_name, serialization_format, qos, type_hash,
                                    channel_id)
        self._write_metadata()

    def has_topic(self, name: str) -> bool:
        return name in self._topics

    # ------------------------------------------------------------------------ messages

    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None, sequence: int = 0) -> None:
        """Append one serialized message. log_time is the receive time (ns since epoch)."""
        self._check_open()
        t = self._topics.get(topic)
        if t is None:
            raise BagError(f"topic {topic} was not added to the bag")
        self._mcap.add_message(channel_id=t.channel_id, log_time=int(log_time_ns),
                               data=bytes(data), sequence=int(sequence) & 0xFFFFFFFF,
                               publish_time=int(log_time_ns if publish_time_ns is None
                                                else publish_time_ns))
        t.count += 1
        self._start_ns = log_time_ns if self._start_ns is None else min(self._start_ns,
                                                                         log_time_ns)
        self._end_ns = log_time_ns if self._end_ns is None else max(self._end_ns, log_time_ns)
        self._dirty = True

    def flush(self) -> None:
        """Close the chunk in progress and write it out (readable after a crash)."""
        if self._closed or not self._dirty:
            return
        self._mcap.flush()
        self._dirty = False
        self._last_flush = time.monotonic()

    def seconds_since_flush(self) -> float:
        return time.monotonic() - self._last_flush

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self._topics.values())

    def close(self) -> None:
        """Finish the MCAP file (summary, indexes, footer) and rewrite metadata.yaml."""
        if self._closed:
            return
        self._mcap.flush()
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": dump_yaml(
            self.metadata()["rosbag2_bagfile_information"])})
        self._mcap.finish()
        self._file.fsync()
        self._file.close()
        self._closed = True
        self._write_metadata()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ------------------------------------------------------------------------ metadata

    def metadata(self) -> dict:
        start = self._start_ns or 0
        duration = (self._end_ns - self._start_ns) if self._start_ns is not None else 0
        count = self.message_count
        topics = [{"topic_metadata": {"name": t.name, "type": t.type,
                                      "serialization_format": t.serialization_format,
                                      "offered_qos_profiles": t.offered_qos_profiles,
                                      "type_description_hash": t.type_hash},
                   "message_count": t.count} for t in self._topics.values()]
        return {"rosbag2_bagfile_information": {
            "version": METADATA_VERSION,
            "storage_identifier": STORAGE_ID,
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": topics,
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.file_name],
            "files": [{"path": self.file_name,
                       "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration},
                       "message_count": count}],
            "custom_data": self.custom_data or None,
            "ros_distro": ROS_DISTRO,
        }}

    def _write_metadata(self) -> None:
        write_text_atomic(self.path / METADATA_FILE, dump_yaml(self.metadata()))

    def _check_open(self) -> None:
        if self._closed:
            raise BagError(f"bag {self.path} is closed")
