# Source this file to get the project's ROS 2 environment (venv + colcon install space).
# DDS stays on loopback unless the caller already chose otherwise; a real network user can
# export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET before sourcing.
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
unset _lvs_root
