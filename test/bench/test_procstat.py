"""bench.procstat (psutil) gives what proc(5) says: CPU time of a process and of the machine,
resident memory and load, read side by side with the files themselves."""
import os
import subprocess
import sys

import pytest

from lvs_ros.bench import procstat

CLK_TCK = os.sysconf("SC_CLK_TCK")
pytestmark = pytest.mark.skipif(not os.path.exists("/proc/self/stat"), reason="Linux /proc")


def proc_cpu_s(pid) -> float:
    text = open(f"/proc/{pid}/stat").read()
    fields = text[text.rindex(")") + 2:].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


def proc_machine_s() -> tuple[float, float]:
    values = [int(v) for v in open("/proc/stat").readline().split()[1:]]
    idle = values[3] + values[4]
    total = sum(values[:8])
    return (total - idle) / CLK_TCK, total / CLK_TCK


@pytest.fixture
def busy_child():
    """A process that has used some CPU and then sleeps, so that its times stand still."""
    p = subprocess.Popen([sys.executable, "-c", "import time\nx = sum(range(3_000_000))\n"
                          "print('ready', flush=True)\ntime.sleep(30)"], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    yield p.pid
    p.kill()
    p.wait()


def test_process_cpu_and_memory_are_procs_own_numbers(busy_child):
    assert procstat.process_cpu_s(busy_child) == pytest.approx(proc_cpu_s(busy_child), abs=1.5 / CLK_TCK)
    assert procstat.process_cpu_s(busy_child) > 0
    vmrss = next(int(line.split()[1]) for line in open(f"/proc/{busy_child}/status") if line.startswith("VmRSS:"))
    assert procstat.rss_kb(busy_child) == pytest.approx(vmrss, rel=0.02)
    assert procstat.process_cpu_s("self") == pytest.approx(proc_cpu_s("self"), abs=0.05)


def test_a_process_that_is_gone_reads_none(busy_child):
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    assert procstat.process_cpu_s(p.pid) is None
    assert procstat.rss_kb(p.pid) is None


def test_machine_cpu_and_load_are_procs_own_numbers():
    busy, total = procstat.machine_cpu_s()
    busy_p, total_p = proc_machine_s()
    assert total == pytest.approx(total_p, abs=0.05 * os.cpu_count())
    assert busy == pytest.approx(busy_p, abs=0.05 * os.cpu_count())
    assert busy < total
    load = [float(v) for v in open("/proc/loadavg").read().split()[:3]]
    assert procstat.loadavg() == pytest.approx(load, abs=0.05)
