# Source this file to get the project's ROS 2 environment (venv + colcon install space).
# DDS stays on loopback unless the caller already chose otherwise; a real network user can
# export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET (or ROS_STATIC_PEERS) before sourcing, which also
# selects the multi-host Fast DDS profile (docs/multihost.md).
_lvs_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
. "$_lvs_root/.venv/bin/activate"
export AMENT_PREFIX_PATH="${VIRTUAL_ENV}${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export CMAKE_PREFIX_PATH="${VIRTUAL_ENV}${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
if [ -f "$_lvs_root/install/setup.bash" ]; then
  # colcon's setup scripts reference unset variables; keep callers' `set -u` from tripping.
  set +u
  . "$_lvs_root/install/setup.bash"
  case ":$PATH:" in *":$_lvs_root/install/bin:"*) ;; *) export PATH="$_lvs_root/install/bin:$PATH" ;; esac
fi
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# The Fast DDS profile of the graph (config/fastdds_*.xml, docs/bench.md), unless the caller set
# FASTRTPS_DEFAULT_PROFILES_FILE (even to the empty string: Fast DDS's own defaults): on one host
# shared memory with a segment that holds a 640x480 stereo pair and UDP on 127.0.0.1 only; when
# discovery reaches other hosts (a range other than LOCALHOST, or ROS_STATIC_PEERS) UDP only.
# lvs_ros/process.py makes the same choice for processes started without this file.
# Fast DDS 2.14 (Jazzy) reads only FASTRTPS_DEFAULT_PROFILES_FILE (FASTDDS_DEFAULT_PROFILES_FILE
# is Fast DDS 3's name and is not set here).
if [ -z "${FASTRTPS_DEFAULT_PROFILES_FILE+set}" ]; then
  _lvs_peers="${ROS_STATIC_PEERS:-}"; _lvs_peers="${_lvs_peers//[; ]/}"
  if [ "$ROS_AUTOMATIC_DISCOVERY_RANGE" = LOCALHOST ] && [ -z "$_lvs_peers" ]; then
    _lvs_profile=fastdds_single_host.xml
  else
    _lvs_profile=fastdds_multihost.xml
  fi
  if [ -f "$_lvs_root/config/$_lvs_profile" ]; then
    export FASTRTPS_DEFAULT_PROFILES_FILE="$_lvs_root/config/$_lvs_profile"
  fi
  unset _lvs_peers _lvs_profile
fi
unset _lvs_root
