"""Read a rosbag2 MCAP bag: a bag directory (metadata.yaml + .mcap files) or a bare .mcap file.

- A file that was closed properly (summary and footer present) is read through its indexes
  in log-time order with the mcap library, chunk CRCs checked.
- A file that was not (a recording that crashed or is still running, or a cut copy) is read
  front to back, record by record, and as much as is intact is returned: every complete
  chunk, and the complete messages at the start of a chunk that was cut off. After the last
  readable message the iteration raises BagError saying where and why the file stops.
- metadata.yaml is used when it agrees with the files; when it is missing or stale (a file
  is missing, not finished, or holds another message count) the same figures are computed
  from the files instead; reindex() writes them back, like `ros2 bag reindex`, and with
  repair=True first rewrites unfinished files as finished ones (for tools that need a
  summary).
"""
from __future__ import annotations

import dataclasses
import io
import os
import pathlib
import re
import struct
import sys
import zlib

import yaml
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import MAGIC_SIZE
from mcap.writer import LIBRARY_IDENTIFIER, Writer

from lvs_ros.bag.format import (METADATA_FILE, METADATA_VERSION, PROFILE, ROS_DISTRO,
                                STORAGE_ID, BagError, dump_yaml, parse_qos_profiles,
                                write_text_atomic)
from lvs_ros.bag.writer import COMPRESSION

CHUNK_CRC_END = 28      # bytes of a chunk record up to the end of its uncompressed CRC

MCAP_MAGIC = b"\x89MCAP0\r\n"
_FOOTER_RECORD_SIZE = 1 + 8 + 8 + 8 + 4


@dataclasses.dataclass
class TopicInfo:
    name: str
    type: str
    serialization_format: str
    offered_qos_profiles: list
    type_description_hash: str = ""
    message_count: int = 0


@dataclasses.dataclass
class FileInfo:
    path: pathlib.Path
    size: int
    complete: bool                  # summary and footer present (closed properly)
    message_count: int = 0
    start_ns: int | None = None
    end_ns: int | None = None
    chunk_compression: tuple = ()   # compressions used by its chunks, e.g. ("zstd",)
    problem: str | None = None      # why it is not fully readable, if it is not


@dataclasses.dataclass
class BagInfo:
    path: pathlib.Path
    files: list
    storage_identifier: str
    version: int | None
    ros_distro: str
    start_ns: int | None
    end_ns: int | None
    message_count: int
    topics: list
    compression_format: str
    compression_mode: str
    custom_data: dict
    from_metadata: bool             # figures from metadata.yaml (else from the files)
    notes: list                     # why metadata.yaml was not used, damaged files, ...

    @property
    def duration_ns(self) -> int:
        return 0 if self.start_ns is None else self.end_ns - self.start_ns

    @property
    def size(self) -> int:
        return sum(f.size for f in self.files)


@dataclasses.dataclass
class BagMessage:
    topic: str
    type: str
    serialization_format: str
    data: bytes
    log_time: int
    publish_time: int
    sequence: int = 0


# ------------------------------------------------------------------------------ one file

class _Chan:
    """A channel as this reader needs it."""

    def __init__(self, channel: Channel, schemas: dict):
        schema = schemas.get(channel.schema_id)
        self.topic = channel.topic
        self.type = schema.name if schema is not None else ""
        self.encoding = channel.message_encoding
        self.qos_text = channel.metadata.get("offered_qos_profiles", "")
        self.type_hash = channel.metadata.get("topic_type_hash", "")


class _Cut(Exception):
    """Inside a chunk: data ends in the middle of a record."""


def _inner_records(data: bytes):
    """Schema/Channel/Message records of a chunk's uncompressed content; _Cut at a partial
    record."""
    pos, n = 0, len(data)
    while pos < n:
        if n - pos < 9:
            raise _Cut()
        opcode, length = struct.unpack_from("<BQ", data, pos)
        body_start = pos + 9
        if body_start + length > n:
            raise _Cut()
        body = data[body_start:body_start + length]
        pos = body_start + length
        rec = _parse(opcode, body, length)
        if rec is not None:
            yield rec


def _parse(opcode: int, body: bytes, length: int):
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == Opcode.SCHEMA:
        return Schema.read(stream)
    if opcode == Opcode.CHANNEL:
        return Channel.read(stream)
    if opcode == Opcode.MESSAGE:
        if length < 22:
            raise McapError("message record too short")
        return Message.read(stream, length)
    return None


def _decompress(compression: str, data: bytes, size: int | None, partial: bool) -> bytes:
    if compression == "":
        return data
    if compression == "zstd":
        import zstandard
        if partial:
            return zstandard.ZstdDecompressor().decompressobj().decompress(data)
        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size or 0)
    if compression == "lz4":
        import lz4.frame
        if partial:
            return lz4.frame.LZ4FrameDecompressor().decompress(data)
        return lz4.frame.decompress(data)
    raise McapError(f"unsupported chunk compression {compression!r}")


class McapFile:
    """One .mcap file of a bag."""

    def __init__(self, path: pathlib.Path):
        self.path = pathlib.Path(path)
        try:
            self.size = self.path.stat().st_size
            with open(self.path, "rb") as f:
                head = f.read(MAGIC_SIZE)
                f.seek(max(0, self.size - MAGIC_SIZE))
                tail = f.read(MAGIC_SIZE)
        except OSError as exc:
            raise BagError(f"cannot read {self.path}: {exc.strerror}") from None
        if head != MCAP_MAGIC:
            raise BagError(f"{self.path} is not an MCAP file")
        self.summary = None         # the summary section, if it has a usable one
        self.complete = False       # ends with a footer: it was closed properly
        if tail == MCAP_MAGIC and self.size >= 2 * MAGIC_SIZE + _FOOTER_RECORD_SIZE:
            try:
                with open(self.path, "rb") as f:
                    self.summary = SeekingReader(f).get_summary()
                self.complete = True
            except Exception:   # a damaged end is handled as "not finished"
                self.summary = None

    # -- facts without reading the messages

    def file_info(self) -> tuple[FileInfo, dict]:
        """(FileInfo, {topic: TopicInfo}) from the summary, or from a full scan if the file
        was not finished."""
        if self.summary is not None and self.summary.statistics is not None:
            s = self.summary
            st = s.statistics
            chans = {cid: _Chan(c, s.schemas) for cid, c in s.channels.items()}
            topics: dict[str, TopicInfo] = {}
            for cid, ch in chans.items():
                _add_topic(topics, ch, st.channel_message_counts.get(cid, 0))
            info = FileInfo(self.path, self.size, True, st.message_count,
                            st.message_start_time if st.message_count else None,
                            st.message_end_time if st.message_count else None,
                            tuple(sorted({ci.compression or "none"
                                          for ci in s.chunk_indexes})))
            return info, topics
        return self._scan()

    def _scan(self) -> tuple[FileInfo, dict]:
        topics: dict[str, TopicInfo] = {}
        info = FileInfo(self.path, self.size, self.complete)
        comps = set()
        chans: dict[int, _Chan] = {}
        it = self._records(chans, comps)
        try:
            for msg in it:
                ch = chans[msg.channel_id]
                _add_topic(topics, ch, 1)
                info.message_count += 1
                info.start_ns = msg.log_time if info.start_ns is None else min(info.start_ns,
                                                                               msg.log_time)
                info.end_ns = msg.log_time if info.end_ns is None else max(info.end_ns,
                                                                           msg.log_time)
        except BagError as exc:
            info.problem = str(exc)
        for ch in chans.values():
            _add_topic(topics, ch, 0)
        info.chunk_compression = tuple(sorted(comps))
        return info, topics

    # -- messages

    def messages(self, topics=None, start_ns=None):
        """(channel, Message) in log-time order (closed files) or file order, chunk by chunk
        sorted (others); BagError after the last readable one if the file is damaged."""
        if self.summary is not None:
            yield from self._indexed(topics, start_ns)
        else:
            chans: dict[int, _Chan] = {}
            for msg in self._records(chans, set()):
                ch = chans[msg.channel_id]
                if topics is not None and ch.topic not in topics:
                    continue
                if start_ns is not None and msg.log_time < start_ns:
                    continue
                yield ch, msg

    def _indexed(self, topics, start_ns):
        count = 0
        chans: dict[int, _Chan] = {}
        try:
            with open(self.path, "rb") as f:
                reader = SeekingReader(f, validate_crcs=True)
                for schema, channel, msg in reader.iter_messages(
                        topics=topics, start_time=start_ns, log_time_order=True):
                    ch = chans.get(channel.id)
                    if ch is None:
                        ch = chans[channel.id] = _Chan(channel, reader.get_summary().schemas)
                    count += 1
                    yield ch, msg
        except Exception as exc:   # McapError, CRC, zstd, struct errors and the like
            raise BagError(f"{self.path}: unreadable after {count} messages "
                           f"({type(exc).__name__}: {exc})") from None

    def _records(self, chans: dict, comps: set, raw: dict | None = None):
        """Messages in file order (each chunk sorted by log time), tracking channels (and,
        if `raw` is given, the Schema and Channel records by (type, id)); for files without
        a usable summary. Raises BagError where the readable part ends."""
        schemas: dict[int, Schema] = {}
        count = 0

        def take(rec):
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
                if raw is not None:
                    raw[("schema", rec.id)] = rec
            elif isinstance(rec, Channel):
                chans[rec.id] = _Chan(rec, schemas)
                if raw is not None:
                    raw[("channel", rec.id)] = rec
            elif isinstance(rec, Message):
                if rec.channel_id not in chans:
                    raise McapError(f"message on unknown channel {rec.channel_id}")
                return rec
            return None

        def where(offset):
            return f"{self.path}: readable up to byte {offset} of {self.size} " \
                   f"({count} messages)"

        with open(self.path, "rb") as f:
            f.seek(MAGIC_SIZE)
            while True:
                offset = f.tell()
                head = f.read(9)
                if not head:
                    raise BagError(f"{where(offset)}; it ends without a footer, so the "
                                   "recording was not closed (killed or still running)")
                if len(head) < 9:
                    raise BagError(f"{where(offset)}; the file is cut inside a record")
                opcode, length = struct.unpack("<BQ", head)
                body = f.read(min(length, self.size))
                cut = len(body) < length
                if opcode == Opcode.FOOTER:
                    return
                if opcode == Opcode.DATA_END:
                    continue
                if opcode == Opcode.CHUNK:
                    try:
                        msgs, why = self._chunk(body, cut, take, comps)
                    except (McapError, ValueError, struct.error, UnicodeDecodeError) as exc:
                        what = "is cut off" if cut else "is corrupt"
                        raise BagError(f"{where(offset)}; chunk at byte {offset} {what} "
                                       f"({exc})") from None
                    for m in msgs:
                        count += 1
                        yield m
                    if why:
                        raise BagError(f"{where(offset)}; chunk at byte {offset} {why}")
                    continue
                if cut:
                    raise BagError(f"{where(offset)}; the file is cut (or corrupt) inside a "
                                   "record")
                try:
                    rec = take(_parse(opcode, body, length))
                except (McapError, ValueError, struct.error, UnicodeDecodeError) as exc:
                    raise BagError(f"{where(offset)}; record at byte {offset} is corrupt "
                                   f"({exc})") from None
                if rec is not None:
                    count += 1
                    yield rec

    def verify(self) -> tuple[int, int, int]:
        """Read every record of the file in file order, decompressing every chunk and checking
        its CRC: (messages, chunks, chunks without a CRC) read (MCAP's CRC 0: not computed by
        the writer, so not checked); BagError naming the first corrupt chunk (its byte offset)
        or where the readable part ends."""
        comps: set = set()
        chunks = without_crc = 0
        count = 0
        with open(self.path, "rb") as f:      # the chunk count, from the records' headers
            f.seek(MAGIC_SIZE)
            while True:
                head = f.read(9)
                if len(head) < 9:
                    break
                opcode, length = struct.unpack("<BQ", head)
                if opcode in (Opcode.FOOTER, Opcode.DATA_END):
                    break
                if opcode == Opcode.CHUNK and length >= CHUNK_CRC_END:
                    chunks += 1
                    # message start and end time, uncompressed size (u64 each), uncompressed CRC (u32)
                    crc = f.read(CHUNK_CRC_END)[CHUNK_CRC_END - 4:]
                    without_crc += crc == bytes(4)
                    f.seek(length - CHUNK_CRC_END, 1)
                else:
                    chunks += opcode == Opcode.CHUNK
                    f.seek(length, 1)
        for rec in self._records({}, comps):
            count += isinstance(rec, Message)
        return count, chunks, without_crc

    def repair(self) -> tuple[int, str | None]:
        """Rewrite a file that was not closed properly as a finished MCAP file holding its
        readable messages (the original is kept as <name>.orig); (messages kept, problem)."""
        if self.complete:
            return 0, None
        scan, _ = self._scan()
        comp = "zstd" if "zstd" in scan.chunk_compression else "none"
        tmp = self.path.with_name(f".{self.path.name}.repair")
        raw: dict = {}
        ids: dict = {}
        count, problem = 0, None
        with open(tmp, "wb") as out:
            w = Writer(out, compression=COMPRESSION[comp])
            w.start(profile=PROFILE, library=f"lvs_ros bag repair; {LIBRARY_IDENTIFIER}")
            try:
                for msg in self._records({}, set(), raw):
                    if msg.channel_id not in ids:
                        ch = raw[("channel", msg.channel_id)]
                        sid = 0
                        if ch.schema_id:
                            sc = raw[("schema", ch.schema_id)]
                            sid = ids.get(("schema", sc.id)) or w.register_schema(
                                sc.name, sc.encoding, sc.data)
                            ids[("schema", sc.id)] = sid
                        ids[msg.channel_id] = w.register_channel(
                            ch.topic, ch.message_encoding, sid, ch.metadata)
                    w.add_message(ids[msg.channel_id], msg.log_time, msg.data,
                                  msg.publish_time, msg.sequence)
                    count += 1
            except BagError as exc:
                problem = str(exc)
            w.finish()
        os.replace(self.path, self.path.with_name(self.path.name + ".orig"))
        os.replace(tmp, self.path)
        return count, problem

    @staticmethod
    def _chunk(body: bytes, cut: bool, take, comps: set):
        """(messages of the chunk sorted by log time, problem or None)."""
        chunk = Chunk.read(ReadDataStream(io.BytesIO(body)))
        comps.add(chunk.compression or "none")
        why = None
        try:
            data = _decompress(chunk.compression, chunk.data, chunk.uncompressed_size, cut)
        except McapError:
            raise
        except Exception as exc:   # zstd/lz4 errors
            if not cut:
                raise McapError(f"cannot decompress: {exc}") from None
            data, why = b"", f"is cut off and cannot be decompressed ({exc})"
        if not cut and chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
            raise McapError("CRC mismatch")
        msgs = []
        try:
            for rec in _inner_records(data):
                m = take(rec)
                if m is not None:
                    msgs.append(m)
        except _Cut:
            if not cut:
                raise McapError("a record overruns the chunk") from None
        if cut and why is None:
            why = f"is cut off; its first {len(msgs)} messages were readable"
        msgs.sort(key=lambda m: m.log_time)
        return msgs, why


def _add_topic(topics: dict, ch: _Chan, count: int) -> None:
    t = topics.get(ch.topic)
    if t is None:
        try:
            qos = parse_qos_profiles(ch.qos_text)
        except BagError:
            qos = []
        t = topics[ch.topic] = TopicInfo(ch.topic, ch.type, ch.encoding, qos, ch.type_hash)
    t.message_count += count


# ------------------------------------------------------------------------------ the bag

def _natural_key(p: pathlib.Path):
    return [int(s) if s.isdigit() else s for s in re.split(r"(\d+)", p.name)]


class BagReader:
    """A bag directory or a bare .mcap file."""

    def __init__(self, path):
        self.path = pathlib.Path(path)
        if not self.path.exists():
            raise BagError(f"{self.path} does not exist")
        if self.path.is_file() and self.path.name == METADATA_FILE:
            self.path = self.path.parent
        self.metadata: dict | None = None       # rosbag2_bagfile_information, if usable
        self.notes: list[str] = []
        if self.path.is_dir():
            self.directory = self.path
            self.metadata = self._load_metadata()
            if self.metadata is not None:
                names = self.metadata.get("relative_file_paths") or []
                paths = [self.directory / n for n in names]
                missing = [p.name for p in paths if not p.exists()]
                if missing or not paths:
                    self._stale(f"files listed there are missing ({', '.join(missing)})"
                                if missing else "it lists no files")
                    paths = None
            else:
                paths = None
            if paths is None:
                paths = sorted(self.directory.glob("*.mcap"), key=_natural_key)
            if not paths:
                others = sorted(p.name for p in self.directory.iterdir()
                                if p.suffix in (".db3", ".zstd", ".mcap"))
                raise BagError(f"{self.path}: no .mcap file in the bag" +
                               (f" (found {', '.join(others)})" if others else ""))
        else:
            self.directory = self.path.parent
            if self.path.suffix != ".mcap":
                raise BagError(f"{self.path}: not a bag directory or an .mcap file")
            paths = [self.path]
        self.files = [McapFile(p) for p in paths]
        self._info: BagInfo | None = None
        if self.metadata is not None:
            self._check_fresh()

    # -- metadata.yaml

    def _stale(self, why: str) -> None:
        self.notes.append(f"metadata.yaml not used: {why}; figures are from the files")
        self.metadata = None

    def _load_metadata(self) -> dict | None:
        p = self.directory / METADATA_FILE
        if not p.exists():
            self.notes.append("metadata.yaml is missing; figures are from the files")
            return None
        try:
            doc = yaml.safe_load(p.read_text())
            meta = doc["rosbag2_bagfile_information"]
            if not isinstance(meta, dict):
                raise TypeError("not a mapping")
        except (OSError, yaml.YAMLError, KeyError, TypeError) as exc:
            self.notes.append(f"metadata.yaml not used: unreadable ({exc}); figures are "
                              "from the files")
            return None
        storage = meta.get("storage_identifier", "")
        if storage != STORAGE_ID:
            raise BagError(f"{self.path}: storage '{storage}' is not supported (only "
                           f"'{STORAGE_ID}')")
        mode = meta.get("compression_mode") or ""
        if mode:
            raise BagError(f"{self.path}: rosbag2 {mode.lower()} compression "
                           f"('{meta.get('compression_format')}') is not supported; "
                           "use MCAP chunk compression")
        return meta

    def _check_fresh(self) -> None:
        meta = self.metadata
        unfinished = [f.path.name for f in self.files if not f.complete]
        if unfinished:
            return self._stale(f"{', '.join(unfinished)} was not closed properly")
        stats = [f.summary.statistics if f.summary is not None else None for f in self.files]
        counted = sum(s.message_count for s in stats if s is not None)
        if all(s is not None for s in stats) and counted != int(meta.get("message_count", -1)):
            return self._stale(f"it says {meta.get('message_count')} messages, the files "
                               f"hold {counted}")
        return None

    # -- what is in it

    def info(self) -> BagInfo:
        if self._info is None:
            self._info = self._from_metadata() if self.metadata is not None else \
                self._from_files()
        return self._info

    def topics(self) -> list[TopicInfo]:
        return self.info().topics

    def _file_infos(self) -> tuple[list, dict]:
        infos, merged = [], {}
        for f in self.files:
            fi, topics = f.file_info()
            infos.append(fi)
            for name, t in topics.items():
                m = merged.get(name)
                if m is None:
                    merged[name] = t
                else:
                    m.message_count += t.message_count
        return infos, merged

    def _from_files(self) -> BagInfo:
        infos, topics = self._file_infos()
        starts = [f.start_ns for f in infos if f.start_ns is not None]
        ends = [f.end_ns for f in infos if f.end_ns is not None]
        notes = list(self.notes) + [f.problem for f in infos if f.problem]
        return BagInfo(self.path, infos, STORAGE_ID, None, "", min(starts, default=None),
                       max(ends, default=None), sum(f.message_count for f in infos),
                       list(topics.values()), "", "", {}, False, notes)

    def _from_metadata(self) -> BagInfo:
        m = self.metadata
        infos, file_topics = self._file_infos()
        topics = []
        for entry in m.get("topics_with_message_count") or []:
            tm = entry.get("topic_metadata", {})
            try:
                qos = parse_qos_profiles(tm.get("offered_qos_profiles"))
            except BagError:
                qos = []
            name = tm.get("name", "")
            if not qos and name in file_topics:
                qos = file_topics[name].offered_qos_profiles
            topics.append(TopicInfo(name, tm.get("type", ""),
                                    tm.get("serialization_format", ""), qos,
                                    tm.get("type_description_hash", "") or "",
                                    int(entry.get("message_count", 0))))
        start = int(m.get("starting_time", {}).get("nanoseconds_since_epoch", 0))
        duration = int(m.get("duration", {}).get("nanoseconds", 0))
        count = int(m.get("message_count", 0))
        return BagInfo(self.path, infos, m.get("storage_identifier", STORAGE_ID),
                       m.get("version"), m.get("ros_distro", "") or "",
                       start if count else None, start + duration if count else None, count,
                       topics, m.get("compression_format", "") or "",
                       m.get("compression_mode", "") or "", m.get("custom_data") or {},
                       True, list(self.notes))

    def messages(self, topics=None, start_ns: int | None = None):
        """BagMessage of every readable message (of `topics`, from `start_ns` on), file by
        file; BagError after the last readable one if a file is damaged."""
        wanted = None if topics is None else set(topics)
        for f in self.files:
            for ch, msg in f.messages(wanted, start_ns):
                yield BagMessage(ch.topic, ch.type, ch.encoding, msg.data, msg.log_time,
                                 msg.publish_time, msg.sequence)

    # -- reindex

    def verify(self) -> tuple[int, int, int]:
        """McapFile.verify of every file: (messages, chunks, chunks without a CRC) in all;
        BagError at the first corrupt chunk."""
        messages = chunks = without_crc = 0
        for f in self.files:
            m, c, w = f.verify()
            messages, chunks, without_crc = messages + m, chunks + c, without_crc + w
        return messages, chunks, without_crc

    def computed_metadata(self) -> dict:
        """rosbag2_bagfile_information (version 9) computed from the files."""
        info = self._from_files()
        files = []
        for f in info.files:
            start = f.start_ns or 0
            files.append({"path": f.path.name,
                          "starting_time": {"nanoseconds_since_epoch": start},
                          "duration": {"nanoseconds": (f.end_ns - start) if f.end_ns else 0},
                          "message_count": f.message_count})
        start = info.start_ns or 0
        return {"rosbag2_bagfile_information": {
            "version": METADATA_VERSION,
            "storage_identifier": STORAGE_ID,
            "duration": {"nanoseconds": info.duration_ns},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": info.message_count,
            "topics_with_message_count": [
                {"topic_metadata": {"name": t.name, "type": t.type,
                                    "serialization_format": t.serialization_format,
                                    "offered_qos_profiles": t.offered_qos_profiles,
                                    "type_description_hash": t.type_description_hash},
                 "message_count": t.message_count} for t in info.topics],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [f.path.name for f in info.files],
            "files": files,
            "custom_data": None,
            "ros_distro": ROS_DISTRO,
        }}


def reindex(path, repair: bool = False) -> pathlib.Path:
    """Rewrite DIR/metadata.yaml from the bag's .mcap files; returns its path. With
    `repair`, first rewrite each file that was not closed properly (a killed recording) as
    a finished one holding its readable messages, so that other tools can open it too."""
    path = pathlib.Path(path)
    if not path.is_dir():
        raise BagError(f"{path}: reindex needs a bag directory")
    reader = BagReader(path)
    if repair and not all(f.complete for f in reader.files):
        for f in reader.files:
            f.repair()
        reader = BagReader(path)
    reader.metadata = None
    out = path / METADATA_FILE
    try:
        write_text_atomic(out, dump_yaml(reader.computed_metadata()))
    except OSError as exc:
        raise BagError(f"cannot write {out}: {exc.strerror}") from None
    return out


if __name__ == "__main__":
    from lvs_ros.cli.bag_reindex import main
    sys.exit(main())
