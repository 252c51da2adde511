"""The pipeline benchmark: the real node graph (config/sim_graph.yaml, every node a process of
its own), the leg held still, and a monitor process (bench.monitor) that measures frames
published and answered, latency from the image stamp to the joint command, and CPU per node.

The leg is held still by starting lvs_controller paused (start_paused): the controller still
runs its whole step on every binocular state (servo.step: staleness checks, table
interpolation, the control law, saturation) and publishes the command and the status through
the same publishers; only the command's values are replaced by zeros. The camera sees the
same scene every frame, so the load is steady. The pose is the first of lvs demo's runs
(j3 = 0), where the tip and the target are both in view.

A spec chooses the image size and rate, the camera (render: stereo_camera renders every
frame with PyBullet's TinyRenderer; synthetic: bench.synthetic_camera publishes one
pre-rendered pair, so what remains is transport and processing), and the transport
(environment variables and an optional Fast DDS XML profile, loopback or shared memory only).
"""
from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import pathlib
import re
import subprocess
import sys
import time

from ..launcher import Graph
from .monitor import STAGES   # the monitor's stages, in the order a frame passes them

# ---------- transports: Fast DDS settings, loopback / shared memory only ----------
_XML_HEAD = '<?xml version="1.0" encoding="UTF-8" ?>\n' \
            '<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">\n'
_UDP_LOOPBACK = """    <transport_descriptor>
      <transport_id>udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
    </transport_descriptor>
"""


def _shm(segment_mb: int, max_message_kb: int | None) -> str:
    size = f"\n      <maxMessageSize>{max_message_kb * 1024}</maxMessageSize>" if max_message_kb else ""
    return f"""    <transport_descriptor>
      <transport_id>shm</transport_id>
      <type>SHM</type>
      <segment_size>{segment_mb * 1024 * 1024}</segment_size>{size}
    </transport_descriptor>
"""


def _profile(descriptors: str, ids: list[str]) -> str:
    users = "".join(f"        <transport_id>{i}</transport_id>\n" for i in ids)
    return (_XML_HEAD + "  <transport_descriptors>\n" + descriptors + "  </transport_descriptors>\n"
            '  <participant profile_name="lvs_bench" is_default_profile="true">\n    <rtps>\n'
            f"      <userTransports>\n{users}      </userTransports>\n"
            "      <useBuiltinTransports>false</useBuiltinTransports>\n    </rtps>\n  </participant>\n"
            "</profiles>\n")


# An empty profile file name: Fast DDS's own defaults instead of the project's profile, which
# lvs_ros.process otherwise gives every node (process.dds_environment).
_PROFILES = "FASTRTPS_DEFAULT_PROFILES_FILE"


@dataclasses.dataclass(frozen=True)
class Transport:
    name: str
    description: str
    env: tuple = ()            # (name, value) pairs
    xml: str | None = None     # a Fast DDS profile, written next to the results

    def environment(self, directory: pathlib.Path) -> dict[str, str]:
        env = dict(self.env)
        if self.xml is not None:
            directory.mkdir(parents=True, exist_ok=True)
            path = directory / f"fastdds_{self.name}.xml"
            path.write_text(self.xml)
            env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(path.resolve())
        return env


TRANSPORTS = {t.name: t for t in (
    Transport("default", "the project's setting: config/fastdds_single_host.xml (SHM with a 16 MB "
              "segment + UDPv4 on 127.0.0.1), as lvs launch, lvs demo and the tests run"),
    Transport("fastdds_defaults", "Fast DDS's own defaults (UDPv4 + SHM with its 512 KB segment)",
              env=((_PROFILES, ""),)),
    Transport("shm", "FASTDDS_BUILTIN_TRANSPORTS=SHM: shared memory only, default segment",
              env=(("FASTDDS_BUILTIN_TRANSPORTS", "SHM"), (_PROFILES, ""))),
    Transport("udp_loopback", "XML: UDPv4 on 127.0.0.1 only, no shared memory",
              xml=_profile(_UDP_LOOPBACK, ["udp_loopback"])),
    Transport("shm16_udp", "XML: SHM with a 16 MB segment + UDPv4 on 127.0.0.1",
              xml=_profile(_shm(16, None) + _UDP_LOOPBACK, ["shm", "udp_loopback"])),
    Transport("shm16_nofrag", "XML: SHM only, 16 MB segment, 4 MB messages (an image is not fragmented)",
              xml=_profile(_shm(16, 4096), ["shm"])),
    Transport("async", "RMW_FASTRTPS_PUBLICATION_MODE=ASYNCHRONOUS (a sender thread), default transports",
              env=(("RMW_FASTRTPS_PUBLICATION_MODE", "ASYNCHRONOUS"), (_PROFILES, ""))),
)}


@dataclasses.dataclass(frozen=True)
class PipelineSpec:
    width: int
    height: int
    rate_hz: float
    seconds: float
    camera: str = "render"           # render | synthetic
    transport: str = "default"       # a key of TRANSPORTS
    warmup: float = 2.0
    startup_timeout: float = 60.0
    probe_images: bool = False       # the monitor reads both images too (adds readers)
    mode: str = "pipeline"           # pipeline | transport (bridge + camera + monitor only)
    probe_reliability: str = "reliable"   # QoS of the monitor's image readers
    probe_depth: int = 0                  # their depth; 0: common.IMAGE_QOS's
    robot: str = "hoap1"
    extra_env: tuple = ()            # (name, value) pairs, after the transport's
    tracker: str = "track"           # track | robust (blob_tracker's robust: true) | frozen
                                     # (bench.frozen_tracker: no tracking)
    scene: tuple = ()                # (stereo_camera parameter, value) pairs: cli.scene_args
    params: tuple = ()               # (node, parameter, value): -p NODE.PARAM:=VALUE, set after
                                     # the bench's own overrides

    @property
    def label(self) -> str:
        probe = ""
        if self.mode == "transport" or self.probe_images:
            probe = " probe" + ("-be" if self.probe_reliability == "best_effort" else "") \
                    + (f"-d{self.probe_depth}" if self.probe_depth else "")
        return (f"{self.width}x{self.height}@{self.rate_hz:g}Hz {self.camera} {self.transport}"
                + (" transport-only" if self.mode == "transport" else "") + probe
                + (f" {self.tracker}-tracker" if self.tracker != "track" else "")
                + "".join(f" {k.rpartition('.')[2]}={v}" for k, v in self.scene)
                + "".join(f" {node}.{name}={v}" for node, name, v in self.params)
                + "".join(f" {k}={v}" for k, v in self.extra_env))

    @property
    def slug(self) -> str:
        return re.sub(r"[^A-Za-z0-9_.-]+", "_", self.label)


def still_pose(robot: str = "hoap1") -> dict:
    """Overrides that hold the leg at the start of lvs demo's first run (j3 = 0; both points
    in view, the leg hiding little of the tip marker), the cameras fixating between tip and
    target as in the demo."""
    from ..core.kinematics import LegEyeModel
    from ..core.urdf_model import load_robot
    from ..experiments.scenarios import default_runs
    model = LegEyeModel(load_robot(robot))
    run = default_runs(model)[0]
    return {"pybullet.start_positions": [*run.start, run.j3],
            "pybullet.fixate_point": [float(v) for v in run.fixation_point(model)],
            "pybullet.target_xyz": list(run.target_xyz)}


class BenchGraph(Graph):
    """The sim graph on the wall clock (its `realtime` overrides: latency and loss are
    wall-clock quantities); with camera='synthetic' its stereo_camera process is
    bench.synthetic_camera, with tracker='frozen' its blob_tracker process is
    bench.frozen_tracker (same node names, parameter files and overrides)."""

    def __init__(self, log_dir, overrides, camera: str = "render", only=None, tracker: str = "track"):
        super().__init__("sim", log_dir, overrides, realtime=True)
        if camera not in ("render", "synthetic"):
            raise ValueError(f"camera must be 'render' or 'synthetic', got {camera!r}")
        if tracker not in ("track", "frozen"):
            raise ValueError(f"tracker must be 'track' or 'frozen', got {tracker!r}")
        self.camera, self.tracker = camera, tracker
        if only is not None:
            self.nodes = [n for n in self.nodes if n["executable"] in only]

    def command(self, node: dict) -> list[str]:
        args = super().command(node)
        module = {"stereo_camera": "synthetic_camera" if self.camera == "synthetic" else None,
                  "blob_tracker": "frozen_tracker" if self.tracker == "frozen" else None}.get(node["executable"])
        if module:
            # this process's lvs_ros (the other nodes run the install space's)
            code = (f"import sys; sys.path.insert(0, {_package_root()!r}); "
                    f"from lvs_ros.bench.{module} import main; sys.exit(main())")
            args = [sys.executable, "-c", code] + args[1:]
        return args


@contextlib.contextmanager
def patched_environ(env: dict[str, str]):
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _package_root() -> str:
    import lvs_ros
    return str(pathlib.Path(lvs_ros.__file__).resolve().parents[1])


def run_pipeline(spec: PipelineSpec, work_dir, progress=None) -> dict:
    """One benchmark run: start the graph and the monitor, wait for the monitor's window,
    stop everything. Returns the monitor's measurements with the spec and the node totals."""
    work = pathlib.Path(work_dir) / spec.slug
    work.mkdir(parents=True, exist_ok=True)
    if spec.transport not in TRANSPORTS:
        raise ValueError(f"unknown transport {spec.transport!r} (one of {', '.join(TRANSPORTS)})")
    env = TRANSPORTS[spec.transport].environment(work)
    env.update(dict(spec.extra_env))
    pose = still_pose(spec.robot)
    overrides = {
        "hoap1_bridge": {"robot": spec.robot, "pybullet.start_positions": pose["pybullet.start_positions"],
                         "pybullet.fixate_point": pose["pybullet.fixate_point"]},
        "stereo_camera": {"robot": spec.robot, "width": spec.width, "height": spec.height,
                          "rate_hz": float(spec.rate_hz), "pybullet.target_xyz": pose["pybullet.target_xyz"],
                          **dict(spec.scene)},
        "lvs_controller": {"robot": spec.robot, "start_paused": True},
    }
    if spec.tracker == "robust":
        overrides["blob_tracker"] = {"robust": True}
    for node, name, value in spec.params:
        overrides.setdefault(node, {})[name] = value
    if spec.mode not in ("pipeline", "transport"):
        raise ValueError(f"mode must be 'pipeline' or 'transport', got {spec.mode!r}")
    only = ("hoap1_bridge", "stereo_camera") if spec.mode == "transport" else None
    graph = BenchGraph(work / "logs", overrides, spec.camera, only, "frozen" if spec.tracker == "frozen" else "track")
    monitor_json = work / "monitor.json"
    monitor_json.unlink(missing_ok=True)
    started = time.monotonic()
    with patched_environ(env):
        graph.start()
        pids = ",".join(f"{p.name}:{p.proc.pid}" for p in graph.procs)
        cmd = [sys.executable, "-m", "lvs_ros.bench.monitor", "--seconds", str(spec.seconds),
               "--warmup", str(spec.warmup), "--startup-timeout", str(spec.startup_timeout),
               "--rate", str(spec.rate_hz), "--pids", pids, "--out", str(monitor_json)]
        cmd += ["--mode", spec.mode, "--image-reliability", spec.probe_reliability,
                "--image-depth", str(spec.probe_depth)]
        if spec.probe_images:
            cmd.append("--probe-images")
        # The monitor runs this process's lvs_ros.
        monitor_env = dict(os.environ, PYTHONPATH=_package_root() + os.pathsep + os.environ.get("PYTHONPATH", ""))
        with open(work / "logs" / "monitor.log", "w") as log:
            monitor = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=monitor_env)
    error = None
    try:
        limit = spec.startup_timeout + spec.warmup + spec.seconds + 30.0
        while monitor.poll() is None:
            dead = graph.dead()
            if dead:
                error = "node died: " + ", ".join(f"{p.name} (status {p.proc.returncode})" for p in dead) \
                        + "\n" + "\n".join(graph.tail(p) for p in dead)
                break
            if time.monotonic() - started > limit:
                error = f"monitor did not finish within {limit:.0f} s"
                break
            time.sleep(0.2)
    finally:
        if monitor.poll() is None:
            monitor.terminate()
            try:
                monitor.wait(5)
            except subprocess.TimeoutExpired:
                monitor.kill()
                monitor.wait()
        graph.stop()
    try:
        result = json.loads(monitor_json.read_text())
    except (OSError, ValueError):
        result = {"ok": False}
    if error or not result.get("ok"):
        tail = (work / "logs" / "monitor.log").read_text()[-2000:] if (work / "logs" / "monitor.log").exists() else ""
        result["ok"] = False
        result["error"] = error or result.get("error") or f"monitor failed:\n{tail}"
    # the camera's and the tracker's own frame counts, from their /diagnostics (bench.monitor)
    result.setdefault("node_totals", {})
    result["spec"] = dataclasses.asdict(spec)
    result["label"] = spec.label
    result["run_s"] = time.monotonic() - started
    if progress:
        progress(result)
    return result


# ---------- `lvs bench --quick --json`: one run under the defaults, a small JSON ----------
QUICK = {"width": 640, "height": 480, "rate_hz": 60.0, "seconds": 20.0}


def quick_spec(width: int = QUICK["width"], height: int = QUICK["height"], rate_hz: float = QUICK["rate_hz"],
               seconds: float = QUICK["seconds"], warmup: float = 2.0, camera: str = "synthetic",
               tracker: str = "track") -> PipelineSpec:
    """The quick benchmark's one run: the real node graph with pre-rendered frames (camera
    'synthetic'; 'render' renders them) under the defaults a user gets (transport 'default':
    no transport setting of the benchmark's own), measured for `seconds` [s] after `warmup` [s].
    tracker 'frozen': blob_tracker without the tracking (bench.frozen_tracker), the graph's
    cost around it."""
    return PipelineSpec(int(width), int(height), float(rate_hz), float(seconds), camera, "default",
                        warmup=warmup, tracker=tracker)



def quick_summary(r: dict) -> dict:
    """A run_pipeline result as `lvs bench --quick --json` writes it: frames published and
    lost (published but not answered by a joint command), the image stamp to command latency
    [ms] (p50, p99; null if no frame was answered) and CPU [% of one core] per graph node (the
    monitor's own under "run"), with the run's settings and outcome under "run", and there the
    latency of each stage (stages_ms: the camera's, tracker's, binocular_space's and
    controller's publications, the command's arrival)."""
    ok = bool(r.get("ok"))
    lat = (r.get("latency_ms") or {}).get(r.get("headline"), {}) if ok else {}
    pct = dict(((r.get("cpu") or {}).get("process_pct") or {}))
    monitor = pct.pop("monitor", None)
    def num(v):
        return None if v is None else float(v)
    spec = r.get("spec", {})
    run = {"ok": ok, "label": r.get("label"), "width": spec.get("width"), "height": spec.get("height"),
           "rate_hz": spec.get("rate_hz"), "seconds": spec.get("seconds"), "camera": spec.get("camera"),
           "tracker": spec.get("tracker"), "transport": spec.get("transport"),
           "scene": dict(spec.get("scene") or ()),
           "params": {f"{node}.{name}": value for node, name, value in spec.get("params") or ()},
           "frames_expected": r.get("expected"),
           "frames_answered": r.get("commanded"), "latency_max_ms": num(lat.get("max")),
           "monitor_cpu_percent": num(monitor), "loadavg_end": (r.get("cpu") or {}).get("loadavg_end")}
    if not ok:
        run["error"] = str(r.get("error", ""))
    else:   # where the latency goes: p50 / p99 [ms] from the image stamp to each publication
        run["stages_ms"] = {stage: {"p50": num(v.get("p50")), "p99": num(v.get("p99"))}
                            for stage in STAGES if (v := (r.get("latency_ms") or {}).get(stage))}
    return {"frames_published": int(r.get("published") or 0), "frames_lost": int(r.get("lost") or 0),
            "latency_ms": {"p50": num(lat.get("p50")), "p99": num(lat.get("p99"))},
            "cpu_percent": {name: num(v) for name, v in pct.items()},
            "run": run}


def one_line(r: dict) -> str:
    """A one-line summary of a run_pipeline result."""
    if not r.get("ok"):
        return f"{r['label']}: FAILED ({str(r.get('error', '')).splitlines()[0] if r.get('error') else '?'})"
    lat = r["latency_ms"][r["headline"]]
    cpu = r["cpu"]["process_pct"]
    cpus = " ".join(f"{k.split('_')[0]}={v:.0f}%" for k, v in cpu.items() if v is not None)
    done = f"both images {r['both_images']}" if r["mode"] == "transport" else f"commanded {r['commanded']}"
    return (f"{r['label']}: published {r['published']}/{r['expected']} {done} "
            f"lost {r['lost']} | latency p50 {lat['p50']:.1f} p99 {lat['p99']:.1f} max {lat['max']:.1f} ms "
            f"| cpu {cpus} others={r['cpu']['others_pct']:.0f}% load {r['cpu']['loadavg_end'][0]:.2f}")
