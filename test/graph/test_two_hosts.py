"""Two hosts, as on a real robot (docs/multihost.md): stereo_camera and blob_tracker in one Linux
network namespace (the robot's computer), hoap1_bridge, binocular_space, lvs_controller and the
run's monitor in a second (the workstation), joined by a veth pair with addresses of this test's
own; the lockstep servo of lvs demo's j3 = 30 deg run converges across the link.

The link: two namespaces created and deleted by the test (`ip netns`), each holding only `lo`
and one end of the veth pair (asserted below), 10.213.<domain>.1/30 and .2/30. Nothing in them
routes anywhere else, so no packet of this test can leave the two namespaces.
DDS: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST with ROS_STATIC_PEERS=<the other end's veth
address>: rmw_fastrtps then turns multicast discovery off and sends discovery only to 127.0.0.1
and that peer. Transport: config/fastdds_multihost.xml (UDPv4 only, no shared memory: the two
namespaces share this host's /dev/shm, and a shared-memory locator would carry the images past
the link; rmw_fastrtps also turns Fast DDS's data sharing off).

Needs root (CAP_NET_ADMIN) and iproute2: skipped, with the reason, where it cannot create the
namespaces. Slow (one full servo run of the graph): run it alone."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
import time

import pytest
import yaml

from lvs_ros.launcher import Graph, load_graph
from lvs_ros.process import PROFILES_ENV, MULTIHOST_PROFILE, Process, fastdds_profile, stop_all

ROBOT_NODES = ("stereo_camera", "blob_tracker")     # the robot's computer; the rest: workstation
MAX_ERROR_PX = 0.5          # as test_sim_graph: converged in image space
RUN_TIMEOUT = 900.0         # [s] wall clock for start-up and the run on a busy machine


def ip(*args, check=True) -> subprocess.CompletedProcess:
    return subprocess.run(["ip", *args], capture_output=True, text=True, check=check, timeout=30)


@pytest.fixture
def link():
    """Two namespaces joined by a veth pair: {"robot": (netns, veth, address), "workstation": ...}.
    Deleted (with the veth pair inside them) on teardown, whatever happened."""
    if os.geteuid() != 0:
        pytest.skip("needs root (CAP_NET_ADMIN) to create network namespaces")
    if shutil.which("ip") is None:
        pytest.skip("needs iproute2's `ip` to create network namespaces")
    tag = os.getpid() % 100000
    octet = int(os.environ.get("ROS_DOMAIN_ID", "0") or 0) % 256
    sides = {"robot": (f"lvs_robot_{tag}", f"lvs{tag}r", f"10.213.{octet}.1"),
             "workstation": (f"lvs_ws_{tag}", f"lvs{tag}w", f"10.213.{octet}.2")}
    created = []
    try:
        for ns, _, _ in sides.values():
            r = ip("netns", "add", ns, check=False)
            if r.returncode != 0:
                pytest.skip(f"cannot create a network namespace here: `ip netns add` said {r.stderr.strip()!r}")
            created.append(ns)
        (ns_r, dev_r, _), (ns_w, dev_w, _) = sides["robot"], sides["workstation"]
        r = ip("link", "add", dev_r, "netns", ns_r, "type", "veth", "peer", "name", dev_w, "netns", ns_w,
               check=False)
        if r.returncode != 0:
            pytest.skip(f"cannot create a veth pair here: `ip link add` said {r.stderr.strip()!r}")
        for ns, dev, address in sides.values():
            ip("-n", ns, "addr", "add", f"{address}/30", "dev", dev)
            ip("-n", ns, "link", "set", dev, "up")
            ip("-n", ns, "link", "set", "lo", "up")
            r = subprocess.run(["ip", "netns", "exec", ns, "true"], capture_output=True, text=True, timeout=30)
            if r.returncode != 0:
                pytest.skip(f"cannot run a process in a network namespace: {r.stderr.strip()!r}")
            # only lo and the veth end: what keeps DDS (and everything else) on the link
            links = sorted(line.split(":")[1].strip().split("@")[0]
                           for line in ip("-n", ns, "-o", "link", "show").stdout.splitlines())
            assert links == sorted(["lo", dev]), links
            routes = ip("-n", ns, "route", "show").stdout
            assert "default" not in routes, routes
        yield {side: (ns, dev, address) for side, (ns, dev, address) in sides.items()}
    finally:
        for ns in created:
            ip("netns", "delete", ns, check=False)


def packets(ns: str, dev: str) -> tuple[int, int]:
    """(received, sent) packets of a link in a namespace."""
    stats = json.loads(ip("-n", ns, "-s", "-j", "link", "show", "dev", dev).stdout)[0]["stats64"]
    return stats["rx"]["packets"], stats["tx"]["packets"]


def udp_only(profile) -> bool:
    """The Fast DDS profile file declares UDPv4 transports only and turns the builtin ones
    (which include shared memory) off."""
    import xml.etree.ElementTree as ET
    ns = {"p": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    root = ET.parse(profile).getroot()
    kinds = {t.text.strip() for t in root.findall("p:transport_descriptors/p:transport_descriptor/p:type", ns)}
    builtin = [b.text.strip() for b in root.findall(".//p:rtps/p:useBuiltinTransports", ns)]
    return kinds == {"UDPv4"} and builtin == ["false"]


def environment(peer: str) -> dict[str, str]:
    """DDS discovery to 127.0.0.1 and the other end of the link only, over UDP only."""
    profile = fastdds_profile(MULTIHOST_PROFILE)
    assert profile is not None, f"no config/{MULTIHOST_PROFILE}"
    assert udp_only(profile), profile
    return {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": peer,
            PROFILES_ENV: str(profile)}


RUNNER = textwrap.dedent("""
    # one lvs demo run (j3 = 30 deg) through the graph file given, summary as JSON
    import json, sys
    from lvs_ros.core.kinematics import LegEyeModel
    from lvs_ros.core.urdf_model import load_robot
    from lvs_ros.experiments.graph_session import GraphSession
    from lvs_ros.experiments.scenarios import default_runs
    graph, log_dir, out = sys.argv[1:4]
    model = LegEyeModel(load_robot("hoap1"))
    spec = [s for s in default_runs(model) if s.label == "j3=30deg"][0]
    with GraphSession(log_dir, graph=graph, startup_timeout=300.0) as session:
        result = session.run(spec, model, seconds=10.0, stall_timeout=300.0)
    summary = result.summary()
    summary.pop("trajectory", None)
    summary.pop("image_errors", None)
    json.dump(summary, open(out, "w"))
    print("run done:", summary["converged"], summary["final_error_px"], flush=True)
""")


def test_servo_converges_across_two_network_namespaces(link, tmp_path):
    (ns_robot, dev_robot, addr_robot), (ns_ws, _, addr_ws) = link["robot"], link["workstation"]
    before = packets(ns_robot, dev_robot)
    graph = load_graph("sim")
    robot_nodes = [n for n in graph["nodes"] if n["executable"] in ROBOT_NODES]
    ws_graph = tmp_path / "workstation_graph.yaml"
    ws_graph.write_text(yaml.safe_dump({"nodes": [n for n in graph["nodes"] if n["executable"] not in ROBOT_NODES],
                                        "realtime": graph["realtime"]}))
    assert [n["executable"] for n in robot_nodes] == list(ROBOT_NODES)
    # the robot's nodes as the graph starts them, with GraphSession's overrides (30 Hz, hoap1)
    commands = Graph("sim", tmp_path / "robot_logs", {"stereo_camera": {"robot": "hoap1", "rate_hz": 30.0}})
    robot = [Process(n["executable"], ["ip", "netns", "exec", ns_robot, *commands.command(n)],
                     tmp_path / "robot_logs" / f"{n['executable']}.log", env=environment(addr_ws))
             for n in robot_nodes]
    script = tmp_path / "run_one.py"
    script.write_text(RUNNER)
    summary = tmp_path / "summary.json"
    runner = Process("workstation", ["ip", "netns", "exec", ns_ws, sys.executable, str(script), str(ws_graph),
                                     str(tmp_path / "ws_logs"), str(summary)],
                     tmp_path / "workstation.log", env=environment(addr_robot), this_package=True)
    try:
        deadline = time.monotonic() + RUN_TIMEOUT
        while runner.running() and time.monotonic() < deadline and all(p.running() for p in robot):
            time.sleep(1.0)
        logs = "\n".join(f"----- {p.name} -----\n{p.tail(30)}" for p in [runner, *robot])
        assert not runner.running(), f"no result within {RUN_TIMEOUT:g} s\n{logs}"
        assert runner.returncode == 0 and summary.exists(), logs
    finally:
        stop_all([runner, *robot])
    r = json.loads(summary.read_text())
    assert r["converged"] and r["final_state"] == "CONVERGED", r
    assert r["final_error_px"] < MAX_ERROR_PX and not r["halts"], r
    assert r["frames"] > 0, r
    # the features came across the link: the camera and the tracker ran in the robot's
    # namespace only, and stopped cleanly; every frame's joint_states came in over the veth
    # and its features went out over it (not through shared memory: the namespaces share
    # /dev/shm, so a transport with shared memory would carry them past the link)
    rx, tx = (a - b for a, b in zip(packets(ns_robot, dev_robot), before))
    assert rx >= r["frames"] and tx >= r["frames"], (rx, tx, r["frames"])
    for p in robot:
        assert p.returncode == 0, p.tail(30)
    assert sorted(f.name for f in (tmp_path / "ws_logs").glob("*.log")) == \
        ["binocular_space.log", "hoap1_bridge.log", "lvs_controller.log"]
