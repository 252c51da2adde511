"""`lvs bag info PATH`: what a bag holds, laid out like `ros2 bag info`, after reading every
chunk of it (CRC and decompression; --summary-only: the summary alone, as ros2 bag info)."""
from __future__ import annotations

import sys
import time

from lvs_ros.bag.reader import BagInfo, BagReader


def human_size(n: int) -> str:
    size = float(n)
    for unit in ("B", "KiB", "MiB", "GiB"):
        if size < 1024 or unit == "GiB":
            return f"{size:.0f} {unit}" if unit == "B" else f"{size:.1f} {unit}"
        size /= 1024
    return f"{n} B"


def human_time(ns: int) -> str:
    """'Apr  2 2020 22:23:55.112411371 (1585866235.112411371)', local time."""
    sec, frac = divmod(ns, 1_000_000_000)
    stamp = time.strftime("%b %e %Y %H:%M:%S", time.localtime(sec))
    return f"{stamp}.{frac:09d} ({sec}.{frac:09d})"


def format_info(info: BagInfo) -> str:
    label = 19
    lines = []

    def row(name, value):
        lines.append(f"{name + ':':<{label}}{value}")

    files = [f.path.name for f in info.files]
    row("Files", files[0])
    lines += [" " * label + f for f in files[1:]]
    row("Bag size", human_size(info.size))
    row("Storage id", info.storage_identifier)
    if info.version is not None:
        row("Metadata version", info.version)
    if info.ros_distro:
        row("ROS Distro", info.ros_distro)
    row("Duration", f"{info.duration_ns / 1e9:.9f}s")
    if info.start_ns is not None:
        row("Start", human_time(info.start_ns))
        row("End", human_time(info.end_ns))
    row("Messages", info.message_count)
    comp = info.compression_format or "none"
    if info.compression_mode:
        comp += f" ({info.compression_mode})"
    chunk = sorted({c for f in info.files for c in f.chunk_compression})
    row("Compression", comp)
    row("Chunk compression", ", ".join(chunk) if chunk else "none")
    topics = [f"Topic: {t.name} | Type: {t.type} | Count: {t.message_count} | "
              f"Serialization Format: {t.serialization_format}" for t in info.topics]
    row("Topic information", topics[0] if topics else "")
    lines += [" " * label + t for t in topics[1:]]
    if info.custom_data:
        row("Custom data", ", ".join(f"{k}={v}" for k, v in info.custom_data.items()))
    for note in info.notes:
        row("Note", note)
    return "\n".join(lines)


def bag_info(path) -> BagInfo:
    return BagReader(path).info()


if __name__ == "__main__":
    from lvs_ros.cli.bag_info import main
    sys.exit(main())
