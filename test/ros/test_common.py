"""ros.common.CameraInfoReader: a raw CameraInfo's stamp from every message, its check and
intrinsics computed again only when its bytes change."""
import math
import struct

import pytest


def _raw(sec, fx=500.0, frame_id="left_camera_optical"):
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import CameraInfo
    info = CameraInfo(width=640, height=480, distortion_model="plumb_bob", d=[0.0] * 5,
                      k=[fx, 0.0, 320.0, 0.0, fx, 240.0, 0.0, 0.0, 1.0])
    info.header.frame_id, info.header.stamp.sec, info.header.stamp.nanosec = frame_id, sec, 5
    return serialize_message(info)


def test_reader_follows_every_stamp_and_every_change(monkeypatch):
    from lvs_ros.ros import common, validation
    calls = []
    check = validation.camera_info
    monkeypatch.setattr(validation, "camera_info", lambda m: calls.append(m) or check(m))
    reader = common.CameraInfoReader()
    first = _raw(1)
    stamp, ok, K = reader.read(first)
    assert (stamp.sec, stamp.nanosec) == (1, 5) and ok and K.fx == 500.0 and (K.width, K.height) == (640, 480)
    for sec in (2, 3):   # the same message with a new stamp, as a camera sends it
        again = bytearray(first)
        struct.pack_into("<i", again, 4, sec)
        stamp, ok, K2 = reader.read(bytes(again))
        assert stamp.sec == sec and ok and K2 is K
    assert len(calls) == 1
    stamp, ok, K3 = reader.read(_raw(4, fx=600.0))      # a new calibration is read
    assert stamp.sec == 4 and ok and K3.fx == 600.0 and len(calls) == 2
    stamp, ok, K4 = reader.read(_raw(5, fx=math.nan))   # a bad one is refused, with its reason
    assert stamp.sec == 5 and not ok and K4 is None and "K" in ok.reason


def test_reader_refuses_bytes_without_a_header():
    from lvs_ros.ros import common
    with pytest.raises(ValueError):
        common.CameraInfoReader().read(_raw(1)[:14])
