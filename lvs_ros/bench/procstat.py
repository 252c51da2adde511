"""Process and machine readings for the benchmarks (psutil): CPU time of a process and of the
machine, resident memory, load, machine facts. No ROS import."""
from __future__ import annotations

import datetime
import os
import platform

import psutil


def process_cpu_s(pid: int | str = "self") -> float | None:
    """user + system CPU time of a process (all its threads, not its children) [s]; None when
    it is gone."""
    try:
        times = psutil.Process(os.getpid() if pid == "self" else int(pid)).cpu_times()
    except (psutil.NoSuchProcess, psutil.AccessDenied):
        return None
    return times.user + times.system


def rss_kb(pid: int) -> int | None:
    """Resident set size of a process [kB]; None when it is gone."""
    try:
        return psutil.Process(int(pid)).memory_info().rss // 1024
    except (psutil.NoSuchProcess, psutil.AccessDenied):
        return None


def machine_cpu_s() -> tuple[float, float]:
    """(busy, total) CPU time of all cores since boot [s]. busy excludes idle and iowait; total
    is user to steal (guest time is already counted in user)."""
    t = psutil.cpu_times()
    idle = t.idle + getattr(t, "iowait", 0.0)
    total = sum(getattr(t, f, 0.0) for f in ("user", "nice", "system", "idle", "iowait", "irq", "softirq", "steal"))
    return total - idle, total


def loadavg() -> list[float]:
    return list(psutil.getloadavg())


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (psutil does not give it)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine_info() -> dict:
    import numpy
    info = {
        "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "nproc": os.cpu_count(),
        "cpu_model": cpu_model(),
        "kernel": platform.release(),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "loadavg_start": loadavg(),
        "ros_domain_id": os.environ.get("ROS_DOMAIN_ID", "0"),
        "discovery_range": os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", ""),
        "rmw": os.environ.get("RMW_IMPLEMENTATION", ""),
    }
    try:
        import cv2
        info["opencv"] = cv2.__version__
    except ImportError:  # pragma: no cover
        pass
    try:
        from importlib.metadata import version
        info["pybullet"] = version("pybullet")
        info["fastdds"] = version("ros-fastrtps")
    except Exception:  # pragma: no cover
        pass
    return info


class CpuWindow:
    """CPU time of some processes and of the machine over a window: start(), then stop()."""

    def __init__(self, pids: dict[str, int]):
        self.pids = dict(pids)

    def start(self) -> None:
        import time
        self.t0 = time.monotonic()
        self.proc0 = {name: process_cpu_s(pid) for name, pid in self.pids.items()}
        self.machine0 = machine_cpu_s()

    def stop(self) -> dict:
        """Per process and machine: CPU [% of one core] over the window, with the window [s]."""
        import time
        wall = time.monotonic() - self.t0
        out = {"window_s": wall, "process_pct": {}}
        for name, pid in self.pids.items():
            a, b = self.proc0[name], process_cpu_s(pid)
            out["process_pct"][name] = None if a is None or b is None else 100.0 * (b - a) / wall
        busy1, total1 = machine_cpu_s()
        busy0, total0 = self.machine0
        cores = (total1 - total0) / wall if wall > 0 else float("nan")
        out["machine_busy_pct"] = 100.0 * (busy1 - busy0) / wall   # of one core; nproc * 100 is all
        out["machine_cores_seen"] = cores
        ours = sum(v for v in out["process_pct"].values() if v is not None)
        out["ours_pct"] = ours
        out["others_pct"] = out["machine_busy_pct"] - ours
        out["loadavg_end"] = loadavg()
        return out
