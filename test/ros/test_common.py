"""ros.common.CameraInfoReader: a raw CameraInfo's stamp from every message, its check and
intrinsics computed again only when its bytes change; ros.common.run: a signal stops a node
cleanly, wherever it lands."""
import math
import os
import signal
import struct
import subprocess
import sys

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


# ---------- run(): Ctrl-C and SIGTERM ----------
BUSY_NODE = r"""
import sys, time
from rclpy.node import Node
from lvs_ros.ros import common

class Busy(Node):
    '''A node whose one callback is always at work, in Python and in a C call, as
    stereo_camera's rendering is: a signal lands inside it.'''
    def __init__(self):
        super().__init__("busy")
        self.create_timer(0.001, self.work)
        self.calls = 0

    def work(self):
        self.calls += 1
        if self.calls == 3:
            print("working", flush=True)
        t = time.monotonic()
        while time.monotonic() - t < 0.05:
            sum(range(1000))
        time.sleep(0.02)

    def destroy_node(self):
        common.closing_logger(self).info(f"stopped after {self.calls} calls")
        return super().destroy_node()

sys.exit(common.run(Busy, executor=sys.argv[1]))
"""


@pytest.mark.parametrize("executor", ["events", "single_threaded"])
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_inside_a_callback_stops_the_node_cleanly_without_a_traceback(executor, signum):
    proc = subprocess.Popen([sys.executable, "-c", BUSY_NODE, executor], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        assert proc.stdout.readline().strip() == "working"
        proc.send_signal(signum)
        out, _ = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 0, out
    assert "Traceback" not in out and "FATAL" not in out and "Error occurred" not in out, out
    assert "stopped after" in out, out
