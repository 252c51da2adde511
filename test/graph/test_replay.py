"""Replay of the committed demo bag into the live perception and control nodes.

bags/demo_j3_30 is one `lvs demo --bag` run (scripts/make_demo_bag.sh). Its stereo images,
camera infos and joint_states are played with `lvs play --clock` into blob_tracker ->
binocular_space -> lvs_controller processes, all with use_sim_time:=true so that their clock
is the bag's time (the controller's stale check compares that clock with the image stamps);
the controller has the recording's parameters, but is not paused. Every command the recording
holds for a servo step (its servo status, paired by publication sequence number, is RUNNING or
CONVERGED) must come again, with the same stamp (the source image's), the same V - V_d and
the same velocities (up to what a different j3 explains).
docs/bags.md ("Replaying the demo bag") explains the choices and the tolerance.
"""
from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy

import lvs_ros
from lvs_ros.bag.reader import BagReader
from ros_helpers import spin_until

ROOT = pathlib.Path(__file__).resolve().parents[2]
BAG = pathlib.Path(os.environ.get("LVS_REPLAY_BAG", ROOT / "bags" / "demo_j3_30"))
PLAYED = ["/stereo/left/image_raw", "/stereo/right/image_raw", "/stereo/left/camera_info",
          "/stereo/right/camera_info", "/joint_states"]
COMMAND = "/lvs/joint_velocity_command"
STATUS = "/lvs/servo_status"
BINOCULAR = "/lvs/binocular"
SERVO_STATES = ("RUNNING", "CONVERGED")
# Paced on the controller's command (`lvs play --pace-on`): after each stereo frame the player
# waits for the command that answers it, and the bag's time on /clock stands still meanwhile,
# so a loaded machine slows the replay instead of dropping frames or aging inputs past the
# controller's stale limit (before the pacing, 13 of 72 steps were not regenerated at load 14).
# A 200 Hz clock lags the bag's time by at most 5 ms of bag time.
RATE = 1.0
CLOCK_HZ = 200
PACE_TIMEOUT = 10.0      # [s] of wall time for one frame's answer
# [s] of bag played before the first compared frame: joint_states for j3, and the frames of
# the recording's paused start, which let the DDS matching of the replayed pipeline settle
LEAD_IN = 1.5
# Agreement with the recording. The replayed images give the same features and so the same
# V - V_d, bit for bit (ERROR_TOLERANCE [rad]). The command also depends on j3, the newest
# joint_states at the step, which is not always the one the recording used: the simulated j3
# drifts while the leg moves (by up to 1e-3 rad between neighbouring joint_states here). So a
# command must agree within TOLERANCE [rad/s] plus what the j3 difference the two servo statuses
# report can explain through R(j3) (docs/bags.md, "Replaying the demo bag": measured 0.0 with
# the same j3, up to ~8.5e-5 rad/s, 14 % of that limit, with a different one).
ERROR_TOLERANCE = 1e-12
TOLERANCE = 1e-9
# Every recorded servo step whose two images are in the bag must come again: paced, the replay
# loses no frame (it used to require 90 %, and at load 14 got 59 of 72 unpaced)
TIMEOUT = 60.0



@pytest.fixture(autouse=True)
def _bag_is_there():
    assert (BAG / "metadata.yaml").is_file(), f"no bag at {BAG}: scripts/make_demo_bag.sh"


def _stamp(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def recorded_servo_steps(bag) -> dict:
    """stamp [ns] -> (velocities, ServoStatus) of the recorded servo steps on a frame.

    lvs_controller publishes one command and then one status per step, so the n-th message
    of both publishers (the DDS publication sequence numbers the recorder stored) belong
    together. Steps on a frame are those stamped like a recorded binocular state; the others
    are the watchdog's (stamped with the clock when no frame came for 1.5 periods)."""
    from lvs_interfaces.msg import BinocularState, ServoStatus
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    commands, statuses, frames = {}, {}, set()
    for m in BagReader(bag).messages([COMMAND, STATUS, BINOCULAR]):
        if m.topic == COMMAND:
            commands[m.sequence] = deserialize_message(m.data, JointState)
        elif m.topic == STATUS:
            statuses[m.sequence] = deserialize_message(m.data, ServoStatus)
        else:
            frames.add(_stamp(deserialize_message(m.data, BinocularState).header))
    steps = {}
    for seq, cmd in commands.items():
        status = statuses.get(seq)
        if status is None:
            continue
        assert list(status.command) == list(cmd.velocity), f"status {seq} is not command {seq}'s"
        if status.state_name in SERVO_STATES and _stamp(cmd.header) in frames:
            steps[_stamp(cmd.header)] = (np.array(cmd.velocity), status)
    return steps


def stereo_pairs_in(bag) -> set:
    """The header stamps [ns] the bag holds both a left and a right image of."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import Image
    seen = {}
    for m in BagReader(bag).messages(PLAYED[:2]):
        seen.setdefault(m.topic, set()).add(_stamp(deserialize_message(m.data, Image).header))
    return seen.get(PLAYED[0], set()) & seen.get(PLAYED[1], set())


def _env():
    """The player imports the same lvs_ros as this test (source tree or install)."""
    env = os.environ.copy()
    here = str(pathlib.Path(lvs_ros.__file__).resolve().parents[1])
    env["PYTHONPATH"] = here + os.pathsep + env.get("PYTHONPATH", "")
    return env


def test_the_bag_reads_in_lvs_bag_info_and_rosbags():
    from rosbags.rosbag2 import Reader
    info = BagReader(BAG).info()
    assert info.from_metadata and not info.notes
    ours = {t.name: t.message_count for t in info.topics}
    assert set(PLAYED + [COMMAND, STATUS, "/lvs/features", "/lvs/binocular",
                         "/lvs/sim/tip_position"]) <= set(ours)
    assert info.size <= 10 * 1024 * 1024
    with Reader(BAG) as reader:     # the independent rosbags library reads the same bag
        assert {c.topic: c.msgcount for c in reader.connections} == ours
    out = subprocess.run([sys.executable, "-m", "lvs_ros.bag.info", str(BAG)], env=_env(),
                         capture_output=True, text=True, timeout=TIMEOUT)
    assert out.returncode == 0, out.stderr
    assert "Chunk compression: zstd" in out.stdout
    assert f"Messages:          {info.message_count}" in out.stdout


def r_slope(table) -> float:
    """Lipschitz constant of the interpolated R(j3) [1/rad] (spectral norm): linear between
    grid points, so the steepest segment's."""
    return max(np.linalg.norm(table.R[k + 1] - table.R[k], 2) / (table.j3[k + 1] - table.j3[k])
               for k in range(len(table.j3) - 1))


def test_replayed_images_regenerate_the_recorded_commands(launch_node, ros_node):
    from lvs_interfaces.msg import ServoStatus
    from lvs_ros.core.lvs_table import load_table
    from lvs_ros.core.urdf_model import share_dir
    from sensor_msgs.msg import JointState
    steps = recorded_servo_steps(BAG)
    pairs = stereo_pairs_in(BAG)
    unplayable = len([s for s in steps if s not in pairs])   # the recorder lost an image
    steps = {s: v for s, v in steps.items() if s in pairs}
    assert len(steps) >= 30, f"the bag holds only {len(steps)} servo steps"
    info = BagReader(BAG).info()
    offset = max(0.0, (min(steps) - info.start_ns) / 1e9 - LEAD_IN)
    config = share_dir() / "config"
    slope = r_slope(load_table(config / "hoap1_lvs_table.yaml"))

    commands, statuses = {}, {}      # by publication sequence number, as in the recording
    qos = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)
    ros_node.create_subscription(
        JointState, COMMAND,
        lambda m, i: commands.__setitem__(i["publication_sequence_number"], m), qos)
    ros_node.create_subscription(
        ServoStatus, STATUS,
        lambda m, i: statuses.__setitem__(i["publication_sequence_number"], m), qos)

    def regenerated() -> dict:
        return {_stamp(c.header): (np.array(c.velocity), statuses[n])
                for n, c in commands.items() if n in statuses}

    sim_time = {"use_sim_time": True}
    nodes = [launch_node("blob_tracker", params=sim_time, params_file=config / "blob_tracker.yaml"),
             launch_node("binocular_space", params=sim_time,
                         params_file=config / "binocular_space.yaml"),
             # as `lvs demo` runs it (robot hoap1, the configured gain, limits and table), but
             # not paused: the recorded steps compared are those after the demo unpaused it
             launch_node("lvs_controller", params={**sim_time, "robot": "hoap1",
                                                    "start_paused": False},
                         params_file=config / "lvs_controller.yaml")]

    def graph_up():
        return (ros_node.count_subscribers("/lvs/features") >= 1
                and ros_node.count_subscribers(BINOCULAR) >= 1
                and ros_node.count_subscribers("/joint_states") >= 2
                and ros_node.count_subscribers("/clock") >= 3
                and ros_node.count_publishers(COMMAND) >= 1)
    assert spin_until(ros_node, graph_up, timeout=TIMEOUT), \
        "nodes did not come up:\n" + "\n".join(n.log()[-2000:] for n in nodes)

    player = subprocess.Popen(
        [sys.executable, "-m", "lvs_ros.bag.player", str(BAG), "--topics", *PLAYED,
         "--clock", str(CLOCK_HZ), "--rate", str(RATE), "--start-offset", f"{offset:.3f}",
         "--wait-for-subscribers", str(TIMEOUT), "--pace-on", COMMAND,
         "--pace-timeout", str(PACE_TIMEOUT)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
    try:
        spin_until(ros_node, lambda: player.poll() is not None, timeout=10 * TIMEOUT)
        # the last frames are still in the pipeline when the player ends
        spin_until(ros_node, lambda: set(steps) <= set(regenerated()), timeout=5.0)
    finally:
        if player.poll() is None:
            player.kill()
        out, err = player.communicate()
    assert player.returncode == 0, f"player: {out}\n{err}"
    assert "Traceback" not in err, err

    got = regenerated()
    gains = {(st.gain, steps[s][1].gain) for s, (_, st) in got.items() if s in steps}
    assert all(a == b for a, b in gains), \
        f"gain (replayed, recorded) {gains}: the bag is older than the config; re-record it"
    agree, same_j3, worst, use, bad = 0, 0, 0.0, 0.0, []
    for stamp, (u_rec, st_rec) in sorted(steps.items()):
        if stamp not in got:
            bad.append(f"  {stamp}: not regenerated")
            continue
        u, st = got[stamp]
        du = float(np.max(np.abs(u - u_rec)))
        d_err = float(np.max(np.abs(np.array(st.error) - np.array(st_rec.error))))
        d_j3 = abs(st.j3 - st_rec.j3)
        # u = sat(-gain R(j3) e): the same e, and R(j3) differs by at most slope |dj3|;
        # the saturation (a radial scaling) at most doubles a difference.
        tol = TOLERANCE + 2 * st_rec.gain * slope * float(np.linalg.norm(st_rec.error)) * d_j3
        if st.state_name in SERVO_STATES and d_err <= ERROR_TOLERANCE and du <= tol:
            agree += 1
            same_j3 += d_j3 == 0
            worst = max(worst, du)
            use = max(use, du / tol)
        else:
            bad.append(f"  {stamp}: recorded {u_rec} ({st_rec.state_name}, j3 {st_rec.j3:.6f}), "
                       f"replayed {u} ({st.state_name}, j3 {st.j3:.6f}): |du| {du:.3g} rad/s "
                       f"(limit {tol:.3g}), |d(V - V_d)| {d_err:.3g} rad")
    paced = [line for line in err.splitlines() if "paced on" in line]
    summary = (f"{agree}/{len(steps)} recorded servo steps regenerated and agreeing "
               f"({same_j3} with the same j3); max |du| {worst:.3g} rad/s, at most "
               f"{use:.0%} of its limit; {paced}")
    print(summary)
    summary += f"; {unplayable} recorded steps without both images in the bag left out"
    assert agree == len(steps), summary + "\n" + "\n".join(bad)
