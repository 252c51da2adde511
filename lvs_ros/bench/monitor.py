"""The pipeline benchmark's monitor: a node of its own, in a process of its own, that watches
the graph for one measuring window and writes what it saw as JSON.

Every stereo frame has one stamp (stereo_camera takes it before rendering); blob_tracker,
binocular_space and lvs_controller carry it through StereoFeatures, BinocularState and the
command JointState. The monitor subscribes to the small messages only (left CameraInfo,
features, binocular state, commands, status; both images too with --probe-images or
--mode transport, where only the camera runs and a frame is answered by both its images), with
their DDS MessageInfo: source_timestamp (when the publisher wrote the message) and
received_timestamp (when the monitor's DDS reader got it), both on the system clock like the
stamps. A command whose stamp is the stamp of a published frame answers that frame; one whose
stamp is no frame's comes from the controller's watchdog. The camera's and the tracker's own
frame counts (node_totals) are those of their first /diagnostics after the window.

Window: after the first frames seen at every stage, camera to command (the graph is up for the
monitor: each of its readers has matched its writer), --warmup seconds, then
--seconds of frames by their stamps, then --drain seconds to collect the answers still in
flight. CPU of the graph's processes (--pids) and of the machine is read over the window.

    python -m lvs_ros.bench.monitor --seconds 30 --pids stereo_camera:1234,... --out m.json
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

from .procstat import CpuWindow

TOPIC_KEYS = ("info", "image", "right_image", "features", "binocular", "command")
# The nodes' own frame counts (their /diagnostics, ros.common.publish_counts): node -> key.
FRAME_COUNTS = {"stereo_camera": "frames_published", "blob_tracker": "frames_tracked"}


def percentiles(values_ms) -> dict:
    v = np.asarray([x for x in values_ms if math.isfinite(x)], float)
    if v.size == 0:
        return {"n": 0, "p50": None, "p90": None, "p99": None, "max": None, "mean": None}
    return {"n": int(v.size), "p50": float(np.percentile(v, 50)), "p90": float(np.percentile(v, 90)),
            "p99": float(np.percentile(v, 99)), "max": float(v.max()), "mean": float(v.mean())}


class MessageTimes:
    """The monitor node's subscriptions; every message is kept by stamp [ns] with its times."""

    def __init__(self, node, probe_images: bool, image_qos=None):
        from lvs_interfaces.msg import BinocularState, ServoStatus, StereoFeatures
        from sensor_msgs.msg import CameraInfo, Image, JointState
        from ..ros import common
        self.seen = {k: {} for k in TOPIC_KEYS}   # key -> stamp_ns -> (source, received, callback) ns
        self.found = {}                            # stamp_ns -> tip and target found in both images
        self.status = {"n": 0, "finite_error": 0, "states": {}}
        subs = [("info", CameraInfo, common.LEFT_INFO, common.CAMERA_INFO_QOS),
                ("features", StereoFeatures, common.FEATURES, common.STREAM_QOS),
                ("binocular", BinocularState, common.BINOCULAR, common.STREAM_QOS),
                ("command", JointState, common.COMMAND, common.STREAM_QOS)]
        if probe_images:
            qos = image_qos or common.IMAGE_QOS
            subs += [("image", Image, common.LEFT_IMAGE, qos), ("right_image", Image, common.RIGHT_IMAGE, qos)]
        for key, kind, topic, qos in subs:
            node.create_subscription(kind, topic, lambda m, i, k=key: self.add(k, m, i), qos)
        node.create_subscription(ServoStatus, common.STATUS, self.on_status, common.STREAM_QOS)
        from diagnostic_msgs.msg import DiagnosticArray
        self.counts = {}                           # node -> (stamp_ns, {key: int}), the newest
        node.create_subscription(DiagnosticArray, common.DIAGNOSTICS, self.on_diagnostics, common.STREAM_QOS)

    def on_diagnostics(self, msg) -> None:
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        for status in msg.status:
            name, _, what = status.name.partition(": ")
            if what == "counts":
                self.counts[name] = (stamp, {kv.key: int(kv.value) for kv in status.values})

    def node_totals(self, names, after_ns: int) -> dict | None:
        """{node: its frame count (FRAME_COUNTS)} from diagnostics stamped at or after
        after_ns, for each of `names`; None while one of them has not reported since."""
        fresh = {n: self.counts[n][1].get(FRAME_COUNTS[n]) for n in names
                 if n in self.counts and self.counts[n][0] >= after_ns}
        return fresh if len(fresh) == len(names) else None

    def add(self, key, msg, info) -> None:
        now = time.time_ns()
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        times = (info["source_timestamp"], info["received_timestamp"], now)
        self.seen[key][stamp] = times
        if key == "features":
            self.found[stamp] = bool(all(msg.tip_found) and all(msg.target_found))

    def on_status(self, msg) -> None:
        s = self.status
        s["n"] += 1
        s["finite_error"] += bool(math.isfinite(msg.error_norm))
        s["states"][msg.state_name] = s["states"].get(msg.state_name, 0) + 1

    def answered(self) -> int:
        """Frames the monitor saw at every stage: CameraInfo, features, binocular state and the
        command. The graph is up for the monitor only when each of its readers has matched its
        writer; under load Fast DDS discovered blob_tracker's features writer 1.4 s after the
        commands were flowing, and 35 of 70 frames of a window lacked their features."""
        seen = self.seen
        return sum(1 for s in seen["command"] if s in seen["info"] and s in seen["features"] and s in seen["binocular"])


# The stages of summarise()'s latency_ms that a frame passes, in order: the camera's CameraInfo,
# the tracker's features, binocular_space's state, the controller's command (source
# timestamps) and the command's arrival at the monitor.
STAGES = ("camera_out", "features_out", "binocular_out", "command_out", "command_received")


def summarise(rec: MessageTimes, t0_ns: int, t1_ns: int, rate_hz: float, mode: str = "pipeline") -> dict:
    """Counts and latencies of the frames stamped in [t0, t1). mode transport: the frames are
    answered when both images reached the monitor (there is no tracker)."""
    stamps = set(rec.seen["info"])
    if mode == "transport":   # a frame is published when any of its messages arrived
        stamps |= set(rec.seen["image"]) | set(rec.seen["right_image"])
    frames = sorted(s for s in stamps if t0_ns <= s < t1_ns)
    seconds = (t1_ns - t0_ns) * 1e-9
    out = {"window_s": seconds, "rate_hz": rate_hz, "expected": int(round(rate_hz * seconds)),
           "published": len(frames)}
    for key in ("image", "right_image", "features", "binocular", "command"):
        out[key if key != "command" else "commanded"] = sum(1 for s in frames if s in rec.seen[key])
    out["both_images"] = sum(1 for s in frames if s in rec.seen["image"] and s in rec.seen["right_image"])
    out["mode"] = mode
    answered = out["both_images"] if mode == "transport" else out["commanded"]
    out["lost"] = out["published"] - answered
    out["loss"] = out["lost"] / out["published"] if out["published"] else None
    out["both_found"] = sum(1 for s in frames if rec.found.get(s))
    # Commands stamped with no frame's stamp: the controller's watchdog (inputs late).
    out["watchdog_commands"] = sum(1 for s in rec.seen["command"]
                                   if t0_ns <= s < t1_ns and s not in rec.seen["info"])
    if len(frames) > 1:
        gaps = np.diff(np.asarray(frames, float)) * 1e-6
        out["frame_interval_ms"] = percentiles(gaps)
        out["published_rate_hz"] = (len(frames) - 1) / ((frames[-1] - frames[0]) * 1e-9)

    def ms(a, b):
        return (a - b) * 1e-6
    # Latency from the frame's stamp to each stage, frames that got a command only.
    stages = {
        "camera_out": [ms(rec.seen["info"][s][0], s) for s in frames if s in rec.seen["command"]],
        "features_out": [ms(rec.seen["features"][s][0], s) for s in frames
                         if s in rec.seen["command"] and s in rec.seen["features"]],
        "binocular_out": [ms(rec.seen["binocular"][s][0], s) for s in frames
                          if s in rec.seen["command"] and s in rec.seen["binocular"]],
        "command_out": [ms(rec.seen["command"][s][0], s) for s in frames if s in rec.seen["command"]],
        "command_received": [ms(rec.seen["command"][s][1], s) for s in frames if s in rec.seen["command"]],
        "command_callback": [ms(rec.seen["command"][s][2], s) for s in frames if s in rec.seen["command"]],
    }
    if rec.seen["image"]:
        both = [s for s in frames if s in rec.seen["image"] and s in rec.seen["right_image"]]
        L, R = rec.seen["image"], rec.seen["right_image"]
        stages["image_out"] = [ms(L[s][0], s) for s in both]
        stages["image_received"] = [ms(L[s][1], s) for s in both]
        stages["image_transport"] = [ms(L[s][1], L[s][0]) for s in both]
        stages["pair_received"] = [ms(max(L[s][1], R[s][1]), s) for s in both]
        stages["pair_callback"] = [ms(max(L[s][2], R[s][2]), s) for s in both]
    out["latency_ms"] = {k: percentiles(v) for k, v in stages.items()}
    headline = "pair_callback" if mode == "transport" else "command_received"
    out["headline"] = headline
    out["latency_samples_ms"] = [round(v, 3) for v in stages.get(headline, [])]
    out["command_transport_ms"] = percentiles(
        [ms(rec.seen["command"][s][1], rec.seen["command"][s][0]) for s in frames if s in rec.seen["command"]])
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lvs_ros.bench.monitor", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=30.0, help="measuring window [s]")
    ap.add_argument("--warmup", type=float, default=2.0, help="after the graph is up [s]")
    ap.add_argument("--drain", type=float, default=0.5, help="after the window, for answers in flight [s]")
    ap.add_argument("--startup-timeout", type=float, default=60.0)
    ap.add_argument("--rate", type=float, default=30.0, help="nominal camera rate [Hz]")
    ap.add_argument("--pids", default="", help="name:pid,... of the graph's processes")
    ap.add_argument("--probe-images", action="store_true",
                    help="subscribe to the left image too (one more image reader: adds load)")
    ap.add_argument("--mode", choices=("pipeline", "transport"), default="pipeline",
                    help="transport: only the camera runs; frames are answered by both images "
                         "reaching the monitor (implies --probe-images)")
    ap.add_argument("--image-reliability", choices=("reliable", "best_effort"), default="reliable",
                    help="QoS of the monitor's image readers")
    ap.add_argument("--image-depth", type=int, default=0, help="their depth (0: common.IMAGE_QOS's)")
    ap.add_argument("--out", required=True, help="JSON file to write")
    args = ap.parse_args(argv)

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    pids = {}
    for item in filter(None, args.pids.split(",")):
        name, pid = item.rsplit(":", 1)
        pids[name] = int(pid)
    pids["monitor"] = os.getpid()
    rclpy.init()
    node = rclpy.create_node("lvs_bench_monitor")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    image_qos = None
    if args.image_reliability != "reliable" or args.image_depth > 0:
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from ..ros import common
        image_qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=args.image_depth or common.IMAGE_QOS.depth,
            reliability=ReliabilityPolicy.BEST_EFFORT if args.image_reliability == "best_effort"
            else ReliabilityPolicy.RELIABLE)
    transport = args.mode == "transport"
    rec = MessageTimes(node, args.probe_images or transport, image_qos)
    ready = (lambda: sum(1 for s in rec.seen["right_image"] if s in rec.seen["image"]) >= 5) if transport \
        else (lambda: rec.answered() >= 5)
    result = {"ok": False}
    try:
        def spin_until(deadline: float, predicate=lambda: False) -> bool:
            while time.monotonic() < deadline:
                if predicate():
                    return True
                executor.spin_once(timeout_sec=0.05)
            return predicate()

        start = time.monotonic()
        if not spin_until(start + args.startup_timeout, ready):
            awaited = "image pairs" if transport else "frames seen at every stage"
            result["error"] = (f"no {awaited} within {args.startup_timeout:g} s "
                               f"(frames {len(rec.seen['info'])}, features {len(rec.seen['features'])}, "
                               f"binocular {len(rec.seen['binocular'])}, commands {len(rec.seen['command'])}, "
                               f"at every stage {rec.answered()})")
        else:
            result["startup_s"] = time.monotonic() - start
            spin_until(time.monotonic() + args.warmup)
            cpu = CpuWindow(pids)
            cpu.start()
            t0 = time.time_ns()
            spin_until(time.monotonic() + args.seconds)
            t1 = time.time_ns()
            result["cpu"] = cpu.stop()
            spin_until(time.monotonic() + args.drain)
            result.update(summarise(rec, t0, t1, args.rate, args.mode))
            # the counting nodes' first diagnostics after the window: each count covers every
            # frame stamped in it (a node's timer and its frames share one thread); failing
            # those within three periods, the newest count each node sent
            from ..ros.common import DIAGNOSTICS_PERIOD
            counting = [n for n in FRAME_COUNTS if n in pids]
            spin_until(time.monotonic() + 3 * DIAGNOSTICS_PERIOD, lambda: rec.node_totals(counting, t1) is not None)
            totals = rec.node_totals(counting, t1)
            result["node_totals"] = totals if totals is not None else \
                {n: rec.counts.get(n, (0, {}))[1].get(FRAME_COUNTS[n]) for n in counting}
            result["status"] = rec.status   # ServoStatus counts over the whole run, not the window
            result["ok"] = True
    except KeyboardInterrupt:
        result["error"] = "interrupted"
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
        with open(args.out, "w") as f:
            json.dump(result, f)
    return 0 if result["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
