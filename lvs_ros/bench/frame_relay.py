"""A relay between the camera and the tracker that loses and delays stereo frames on purpose
(fault injection, docs/reliability.md).

  python -m lvs_ros.bench.frame_relay [--drop 0.2] [--seed 1] [--jitter-periods 0] [--rate 30]
                                      [--input stereo] [--output lvs/relayed]
                                      [--ros-args ...]

Subscribes <input>/{left,right}/image_raw and republishes on <output>/{left,right}/image_raw
(start blob_tracker with `-r stereo/left/image_raw:=lvs/relayed/left/image_raw`, the same for
right). A frame is the pair of images with one stamp: both are dropped or both pass, decided
by a seeded draw on the stamp (so the same frames drop whatever the arrival order), with
probability `drop`. With jitter, each passed frame is held back a random 0..jitter_periods
camera periods of wall time (uniform; both images by the same amount), so frames can arrive
late and out of order: meant for the wall-clock graph (lvs launch sim --realtime). Counts go
to the log every 10 s and at exit.
"""
from __future__ import annotations

import argparse
import random
import sys
import time


def dropped(seed: int, stamp_ns: int, probability: float) -> bool:
    """Whether the frame stamped stamp_ns is dropped: a draw seeded by (seed, stamp)."""
    return probability > 0 and random.Random(f"{seed}:{stamp_ns}").random() < probability


def delay_s(seed: int, stamp_ns: int, jitter_periods: float, rate_hz: float) -> float:
    """Wall delay [s] of the frame stamped stamp_ns: uniform in [0, jitter_periods / rate_hz]."""
    if jitter_periods <= 0:
        return 0.0
    return random.Random(f"jitter:{seed}:{stamp_ns}").uniform(0.0, jitter_periods / rate_hz)


def main(argv=None) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from sensor_msgs.msg import Image
    from ..ros import common

    argv = sys.argv[1:] if argv is None else argv
    ros_args = argv[argv.index("--ros-args"):] if "--ros-args" in argv else []
    ours = argv[:argv.index("--ros-args")] if "--ros-args" in argv else argv
    ap = argparse.ArgumentParser(prog="python -m lvs_ros.bench.frame_relay", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--drop", type=float, default=0.2, help="probability that a frame is dropped")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jitter-periods", type=float, default=0.0,
                    help="delay each frame by 0..this many camera periods (wall clock)")
    ap.add_argument("--rate", type=float, default=30.0, help="camera frame rate [Hz] (for the jitter)")
    ap.add_argument("--input", default="stereo", help="namespace of the camera's images")
    ap.add_argument("--output", default="lvs/relayed", help="namespace the tracker reads")
    args = ap.parse_args(ours)
    if not (0.0 <= args.drop <= 1.0 and args.jitter_periods >= 0 and args.rate > 0):
        ap.error("need 0 <= drop <= 1, jitter-periods >= 0, rate > 0")

    rclpy.init(args=["frame_relay", *ros_args])
    node = rclpy.create_node("frame_relay")
    counts = {"in": 0, "dropped": 0, "out": 0}
    pubs = {side: node.create_publisher(Image, f"{args.output}/{side}/image_raw", common.IMAGE_QOS)
            for side in ("left", "right")}
    timers = set()

    def send(side, msg, timer=None):
        if timer is not None:
            timer.cancel()
            node.destroy_timer(timer)
            timers.discard(timer)
        pubs[side].publish(msg)
        counts["out"] += 1

    def on_image(side, msg):
        counts["in"] += 1
        stamp = common.stamp_to_ns(msg.header.stamp)
        if dropped(args.seed, stamp, args.drop):
            counts["dropped"] += 1
            return
        delay = delay_s(args.seed, stamp, args.jitter_periods, args.rate)
        if delay <= 0:
            send(side, msg)
            return
        holder = []
        timer = node.create_timer(delay, lambda: send(side, msg, holder[0]))
        holder.append(timer)
        timers.add(timer)

    for side in ("left", "right"):
        node.create_subscription(Image, f"{args.input}/{side}/image_raw",
                                 lambda m, s=side: on_image(s, m), common.IMAGE_QOS)
    last_report = [time.monotonic()]

    def report():
        node.get_logger().info(f"images in {counts['in']}, dropped {counts['dropped']}, "
                               f"out {counts['out']} (drop {args.drop:g}, seed {args.seed}, "
                               f"jitter {args.jitter_periods:g} periods)")

    def tick():
        if time.monotonic() - last_report[0] >= 10.0:
            last_report[0] = time.monotonic()
            report()

    node.create_timer(1.0, tick)
    report()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        report()
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
