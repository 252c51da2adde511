"""A servo that makes no progress stops, in the running graph (lockstep): a table whose R has the
wrong sign (plausible in size, so accepted at start) drives the tip away from the target; the
servo halts with HALTED_NO_PROGRESS and its reason, the leg stays within its limits and is
still afterwards. The simulated time from the first RUNNING to the halt is printed (-s)."""
from __future__ import annotations

import time

import yaml

from faults.fault_helpers import GraphRig, LimitWatch, moving_overrides
from lvs_ros.core.urdf_model import share_dir
from lvs_ros.ros import common

STILL = 1e-3        # [rad/s] every leg joint


def test_a_table_of_the_wrong_sign_halts_with_no_progress(tmp_path):
    from lvs_interfaces.msg import ServoStatus
    doc = yaml.safe_load((share_dir() / "config" / "hoap1_lvs_table.yaml").read_text())
    doc["R"] = [[[-x for x in row] for row in R] for R in doc["R"]]
    table = tmp_path / "wrong_sign.yaml"
    table.write_text(yaml.safe_dump(doc))
    overrides, _ = moving_overrides()
    overrides["lvs_controller"] = {"table": str(table)}
    rig = GraphRig(tmp_path, overrides, "no_progress_monitor")
    try:
        status = []
        watch = LimitWatch(rig.node)
        rig.node.create_subscription(ServoStatus, common.STATUS, status.append, common.RECORD_QOS)
        end = time.monotonic() + 180.0
        while not any(s.state_name == "HALTED_NO_PROGRESS" for s in status):
            assert not rig.dead(), rig.dead()
            assert time.monotonic() < end, f"no HALTED_NO_PROGRESS; last {status[-1].state_name if status else None}"
            rig.executor.spin_once(timeout_sec=0.02)
        halt = next(s for s in status if s.state_name == "HALTED_NO_PROGRESS")
        first = next(s for s in status if s.state_name == "RUNNING")
        n = len(status)
        end = time.monotonic() + 5.0
        while time.monotonic() < end:
            rig.executor.spin_once(timeout_sec=0.02)
        after = status[n:]
        assert after and all(s.state_name == "HALTED_NO_PROGRESS" for s in after), "the halt is latched"
        assert watch.speeds() is not None and watch.speeds().max() < STILL, watch.speeds()
        assert not watch.past_position and not watch.over_velocity, watch.report()
        t = (halt.header.stamp.sec + halt.header.stamp.nanosec * 1e-9) - \
            (first.header.stamp.sec + first.header.stamp.nanosec * 1e-9)
        print(f"\nwrong-sign table: HALTED_NO_PROGRESS {t:.2f} s (simulated) after the first RUNNING: "
              f"{halt.detail}; leg still (max |v| {watch.speeds().max():.2e} rad/s), {watch.report()}")
    finally:
        rig.close()
