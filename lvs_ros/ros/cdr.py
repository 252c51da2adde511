"""ROS messages on the wire: the std_msgs/Header that begins a message, and sensor_msgs/Image
whole, read from and written to their CDR bytes without rclpy's conversion.

rclpy turns a received Image into a Python message in three copies of its pixels (CDR into the
C struct, the struct into a bytes object, that into an array.array), and a published one in as
many. At 640x480 and 60 Hz that was a third of blob_tracker's CPU (py-spy, docs/bench.md
section 11). A raw subscription (`create_subscription(..., raw=True)`) hands over the CDR bytes
instead, and `Publisher.publish(bytes)` sends them as they are, so the pixels are copied once on
each side. Subscribers that take the message the usual way see the same Image.

The layout (XCDR1, the encoding Fast DDS writes for ROS 2 messages): a 4-byte encapsulation
header (0x00 0x01: little endian, 0x00 0x00: big endian), then the fields in order, each
primitive aligned to its size counted from the end of that header:
    std_msgs/Header  int32 sec, uint32 nanosec, string frame_id
    uint32 height, uint32 width, string encoding, uint8 is_bigendian, uint32 step,
    uint8[] data
A string is a uint32 length that counts its NUL, then its bytes and the NUL; a sequence is a
uint32 count, then its elements. Nothing here imports rclpy: the bag code can use it too.
"""
from __future__ import annotations

import dataclasses
import struct

import numpy as np

_ENDIAN = {1: "<", 0: ">"}   # byte 1 of the encapsulation header -> struct prefix
_HEADER = 4                  # encapsulation header; alignment counts from its end


@dataclasses.dataclass(frozen=True)
class ImageView:
    """A decoded Image: the fields of sensor_msgs/Image by their names (so code written for the
    message reads this too), `data` a read-only view into the received bytes (no copy)."""
    stamp_sec: int
    stamp_nanosec: int
    frame_id: str
    height: int
    width: int
    encoding: str
    is_bigendian: int
    step: int
    data: memoryview


class _Reader:
    """Bounds-checked reads of CDR fields; every failure is a ValueError that says which field
    and where."""

    def __init__(self, raw):
        self.raw = memoryview(raw).cast("B")
        if len(self.raw) < _HEADER + 8:
            raise ValueError(f"not a CDR message with a header: {len(self.raw)} bytes")
        if self.raw[0] != 0 or self.raw[1] not in _ENDIAN:
            raise ValueError(f"not a CDR message: encapsulation {bytes(self.raw[:2]).hex()} "
                             f"(00 01 little or 00 00 big endian plain CDR)")
        self.prefix = _ENDIAN[self.raw[1]]
        self.at = _HEADER

    def _align(self, size: int) -> None:
        self.at += -(self.at - _HEADER) % size

    def _need(self, n: int, what: str) -> None:
        if self.at + n > len(self.raw):
            raise ValueError(f"truncated CDR message: {what} needs {n} bytes at offset {self.at}, "
                             f"{len(self.raw) - self.at} left of {len(self.raw)}")

    def number(self, fmt: str, what: str) -> int:
        size = struct.calcsize(fmt)
        self._align(size)
        self._need(size, what)
        (value,) = struct.unpack_from(self.prefix + fmt, self.raw, self.at)
        self.at += size
        return value

    def sequence(self, what: str) -> memoryview:
        n = self.number("I", f"the length of {what}")
        self._need(n, what)
        out = self.raw[self.at:self.at + n]
        self.at += n
        return out

    def string(self, what: str) -> str:
        chars = self.sequence(what)
        if len(chars) == 0 or chars[-1] != 0:
            raise ValueError(f"malformed CDR message: {what} is not NUL-terminated")
        try:
            return bytes(chars[:-1]).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ValueError(f"malformed CDR message: {what} is not UTF-8 ({exc})") from None


@dataclasses.dataclass(frozen=True)
class HeaderView:
    """The std_msgs/Header at the start of a message, and the offset of the next field."""
    stamp_sec: int
    stamp_nanosec: int
    frame_id: str
    end: int


def _header(r: _Reader) -> HeaderView:
    sec = r.number("i", "header.stamp.sec")
    nanosec = r.number("I", "header.stamp.nanosec")
    frame_id = r.string("header.frame_id")
    return HeaderView(sec, nanosec, frame_id, r.at)


def read_header(raw) -> HeaderView:
    """The Header of a message whose first field is a std_msgs/Header (CameraInfo, Image,
    JointState, ...), read from its CDR bytes; `end` is where the rest of the message starts.
    Two messages of the same content whose headers end at the same offset (modulo 8: the
    alignment of the fields after it) have the same bytes after `end`, padding aside, which a
    writer may leave as it was in memory. ValueError for bytes that cannot hold a header."""
    return _header(_Reader(raw))


def decode(raw) -> ImageView:
    """The Image in `raw` (bytes of one serialized sensor_msgs/Image). Raises ValueError,
    naming the field, for a buffer that is not one: a wrong encapsulation, a truncated field,
    a string without its NUL, or more than 3 bytes after the data (CDR pads a message to 4
    bytes at most). Checks of the image itself (sizes against data) are the caller's."""
    r = _Reader(raw)
    h = _header(r)
    height = r.number("I", "height")
    width = r.number("I", "width")
    encoding = r.string("encoding")
    is_bigendian = r.number("B", "is_bigendian")
    step = r.number("I", "step")
    data = r.sequence("data")
    if len(r.raw) - r.at > 3:
        raise ValueError(f"malformed CDR message: {len(r.raw) - r.at} bytes after the Image data")
    return ImageView(h.stamp_sec, h.stamp_nanosec, h.frame_id, height, width, encoding, is_bigendian, step, data)


def _string(s: str) -> tuple[bytes, bytes]:
    b = s.encode("utf-8") + b"\0"
    return struct.pack("<I", len(b)), b


def encode(stamp_sec: int, stamp_nanosec: int, frame_id: str, pixels: np.ndarray,
           encoding: str = "rgb8") -> bytes:
    """The CDR bytes (little endian) of the Image of an HxWxC uint8 array, step = W x C, as
    rclpy.serialization.serialize_message writes them. The pixels are copied once, into the
    result."""
    pixels = np.ascontiguousarray(pixels, dtype=np.uint8)
    if pixels.ndim not in (2, 3) or pixels.size == 0:
        raise ValueError(f"pixels must be a non-empty HxW or HxWxC array, got shape {pixels.shape}")
    height, width = pixels.shape[:2]
    step = pixels.strides[0]
    parts = [b"\x00\x01\x00\x00", struct.pack("<iI", stamp_sec, stamp_nanosec), *_string(frame_id)]
    parts.append(b"\0" * (-sum(map(len, parts[1:])) % 4))
    parts += [struct.pack("<II", height, width), *_string(encoding), b"\0"]   # is_bigendian 0
    parts.append(b"\0" * (-sum(map(len, parts[1:])) % 4))
    parts += [struct.pack("<II", step, pixels.nbytes), memoryview(pixels).cast("B")]
    return b"".join(parts)
