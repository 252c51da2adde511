"""The simulated LVS graph on a full ROS 2 install: ros2 launch lvs_ros sim.launch.py [realtime:=true] [gaze:=true]
[background:=PATH|skimage:NAME] [distractors:=PRESET|FILE] [camera_effects:=PRESET|FILE]

Reads the same graph description as `lvs launch sim` (config/sim_graph.yaml), so the two
cannot drift apart: by default simulated time in lockstep (hoap1_bridge publishes /clock),
with realtime:=true the graph's `realtime` overrides (wall clock), with gaze:=true its `gaze`
nodes and parameters (active gaze). Any node that dies shuts
the whole launch down, unless its entry says `respawn: true`: then it is started again after
`respawn_delay` seconds (launch_ros's own respawn), as `lvs launch` does. background,
distractors and camera_effects set stereo_camera's pybullet.background, .distractors and
.camera_effects (docs/scenes.md), as lvs launch's --background, --distractors, --camera-effects;
such a dressed scene brings the graph's `real_scene` overrides too (blob_tracker's robust tracker)."""
import os

import yaml
from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import (DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler,
                            SetEnvironmentVariable)
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from lvs_ros.process import graph_layers, merge_params


# stereo_camera's scene parameters as launch arguments (empty: the config file's value)
SCENE = {"background": "photo behind the workspace: an image file or skimage:NAME",
         "distractors": "decoys: none | default | a YAML file",
         "camera_effects": "camera effects: none | realistic | a YAML file"}


def nodes(context):
    config = os.path.join(get_package_share_directory("lvs_ros"), "config")
    with open(os.path.join(config, "sim_graph.yaml")) as f:
        graph = yaml.safe_load(f)
    realtime = LaunchConfiguration("realtime").perform(context).lower() in ("true", "1", "yes")
    gaze = LaunchConfiguration("gaze").perform(context).lower() in ("true", "1", "yes")
    scene = {f"pybullet.{name}": LaunchConfiguration(name).perform(context) for name in SCENE}
    scene = {k: v for k, v in scene.items() if v}
    # the graph's nodes and its parameter layers in lvs launch's order (entry, gaze, realtime,
    # real_scene for a dressed scene, the scene arguments last): the same function
    entries, layers = graph_layers(graph, {"stereo_camera": scene} if scene else None, realtime=realtime, gaze=gaze)
    actions = []
    for entry in entries:
        exe = entry["executable"]
        params = [os.path.join(config, entry["params"])] if entry.get("params") else []
        # dotted ROS names (pybullet.clock) or nested mappings, flattened as lvs launch does
        overrides = merge_params(entry.get("parameters"), layers.get(exe))
        if overrides:
            params.append(overrides)
        respawn = bool(entry.get("respawn", False))
        node = Node(package="lvs_ros", executable=exe, name=exe, parameters=params,
                    remappings=list(entry.get("remappings", {}).items()), output="screen",
                    respawn=respawn, respawn_delay=float(entry.get("respawn_delay", 0.0)))
        actions.append(node)
        if not respawn:
            actions.append(RegisterEventHandler(OnProcessExit(
                target_action=node, on_exit=[EmitEvent(event=Shutdown(reason=f"{exe} exited"))])))
    return actions


def generate_launch_description():
    return LaunchDescription([
        SetEnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE",
                               os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")),
        # the project's Fast DDS profile (shared memory that holds a stereo pair, UDP on
        # 127.0.0.1; docs/bench.md), unless the user chose one (even the empty string)
        SetEnvironmentVariable("FASTRTPS_DEFAULT_PROFILES_FILE", os.environ.get(
            "FASTRTPS_DEFAULT_PROFILES_FILE",
            os.path.join(get_package_share_directory("lvs_ros"), "config", "fastdds_single_host.xml"))),
        DeclareLaunchArgument("realtime", default_value="false",
                              description="wall clock instead of the lockstep simulated clock"),
        DeclareLaunchArgument("gaze", default_value="false",
                              description="active gaze: the active_gaze node drives the cameras"),
        *(DeclareLaunchArgument(name, default_value="", description=text) for name, text in SCENE.items()),
        OpaqueFunction(function=nodes),
    ])
