"""cdr: sensor_msgs/Image read from and written to its CDR bytes, checked against rclpy's
own serialization (the reference), and refused with a clear error when the bytes are not one."""
import array
import struct

import numpy as np
import pytest

from lvs_ros.ros import cdr


def _message(pixels, encoding, frame_id, sec=7, nanosec=123456789):
    from sensor_msgs.msg import Image
    h, w = pixels.shape[:2]
    msg = Image(height=h, width=w, encoding=encoding, is_bigendian=0, step=pixels.strides[0])
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
    msg.header.frame_id = frame_id
    msg.data = array.array("B", pixels.tobytes())
    return msg


CASES = [(fid, enc, shape) for fid in ("", "l", "left_camera_optical", "abcdefg")
         for enc, shape in (("rgb8", (3, 5, 3)), ("bgr8", (1, 1, 3)), ("mono8", (7, 2)),
                            ("rgb8", (48, 64, 3)))]


@pytest.mark.parametrize("frame_id,encoding,shape", CASES)
def test_round_trip_against_rclpy(frame_id, encoding, shape):
    """Every frame_id length (the alignment after it) and odd image sizes (the padding after
    the data): decode reads rclpy's bytes field for field, and rclpy reads encode's bytes as
    the same message. The bytes themselves may differ only in padding, which rclpy leaves
    uninitialised."""
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import Image
    pixels = np.random.default_rng(len(frame_id) + shape[0]).integers(0, 256, shape, dtype=np.uint8)
    msg = _message(pixels, encoding, frame_id, sec=-3 if shape[0] == 1 else 7)
    reference = serialize_message(msg)
    view = cdr.decode(reference)
    assert (view.stamp_sec, view.stamp_nanosec, view.frame_id) == (msg.header.stamp.sec, 123456789, frame_id)
    assert (view.height, view.width, view.encoding, view.is_bigendian, view.step) == \
        (msg.height, msg.width, encoding, 0, msg.step)
    assert bytes(view.data) == pixels.tobytes()
    ours = cdr.encode(msg.header.stamp.sec, 123456789, frame_id, pixels, encoding)
    assert len(ours) == len(reference)
    assert deserialize_message(ours, Image) == msg


def test_data_is_a_view_not_a_copy():
    raw = cdr.encode(1, 2, "l", np.zeros((4, 4, 3), np.uint8))
    view = cdr.decode(raw)
    assert isinstance(view.data, memoryview) and view.data.obj is raw


def test_big_endian_encapsulation_is_read():
    """A big-endian writer (encapsulation 00 00) is read with the byte order it names."""
    pixels = np.arange(6, dtype=np.uint8).reshape(1, 2, 3)
    le = cdr.encode(5, 6, "cam", pixels)
    # re-pack the little-endian fields big endian: the layout (offsets) is the same
    be = bytearray(le)
    be[1] = 0
    for offset, fmt in ((4, "i"), (8, "I"), (12, "I"), (20, "I"), (24, "I"), (28, "I"), (40, "I"), (44, "I")):
        (value,) = struct.unpack_from("<" + fmt, le, offset)
        struct.pack_into(">" + fmt, be, offset, value)
    view = cdr.decode(bytes(be))
    assert (view.stamp_sec, view.stamp_nanosec, view.frame_id, view.height, view.width, view.step) == \
        (5, 6, "cam", 1, 2, 6)
    assert bytes(view.data) == pixels.tobytes()


def test_every_truncation_is_a_clear_error():
    """Cut after any byte, the buffer is refused with a ValueError naming what is missing;
    never an IndexError, a struct.error or a wrong image."""
    raw = cdr.encode(1, 2, "left", np.ones((2, 3, 3), np.uint8))
    for n in range(len(raw)):
        with pytest.raises(ValueError, match="CDR message"):
            cdr.decode(raw[:n])


@pytest.mark.parametrize("change,message", [
    (lambda b: b"\x01\x01" + b[2:], "encapsulation"),
    (lambda b: b[:4] + b"\xff\xff\xff\x7f" * 2 + b[12:], None),   # the stamp may be any value
    (lambda b: b[:12] + struct.pack("<I", 10 ** 6) + b[16:], "truncated"),   # frame_id length
    (lambda b: b[:16] + b"lef\x01" + b[20:], "NUL"),
    (lambda b: b[:16] + b"\xff\xfe\xfd\x00" + b[20:], "UTF-8"),
    (lambda b: b + b"\0" * 4, "after the Image data"),
])
def test_malformed_buffers(change, message):
    raw = change(cdr.encode(1, 2, "lef", np.ones((2, 3, 3), np.uint8)))
    if message is None:
        assert cdr.decode(raw).frame_id == "lef"
        return
    with pytest.raises(ValueError, match=message):
        cdr.decode(raw)


def test_encode_refuses_what_is_no_image():
    for bad in (np.zeros((0, 4, 3), np.uint8), np.zeros(5, np.uint8), np.zeros((2, 2, 2, 2), np.uint8)):
        with pytest.raises(ValueError):
            cdr.encode(0, 0, "", bad)


def test_header_of_other_messages():
    """read_header reads the Header of any message that begins with one (CameraInfo here), and
    `end` is where the field after it begins."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import CameraInfo
    for frame_id, sec in (("left_camera_optical", 3), ("left_camera_optical", 4), ("a" * 27, 5)):
        info = CameraInfo(width=640, height=480, k=[500.0, 0, 320, 0, 500, 240, 0, 0, 1])
        info.header.frame_id, info.header.stamp.sec, info.header.stamp.nanosec = frame_id, sec, 9
        raw = serialize_message(info)
        h = cdr.read_header(raw)
        assert (h.stamp_sec, h.stamp_nanosec, h.frame_id) == (sec, 9, frame_id)
        assert h.end == 4 + 8 + 4 + len(frame_id) + 1
        assert struct.unpack_from("<I", raw, h.end + (-(h.end - 4) % 4))[0] == 480   # height
    with pytest.raises(ValueError, match="truncated"):
        cdr.read_header(raw[:20])
