#!/usr/bin/env bash
# Put an `lvs` command into install/bin/ (on PATH after `. scripts/ros_env.sh`) that runs the
# colcon-installed console script with the project's ROS environment, so
# `. scripts/ros_env.sh && lvs ...` works like a ROS install. It lives in this checkout's
# install space, not in the venv, so two checkouts sharing one venv each run their own.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
mkdir -p "$root/install/bin"
cat > "$root/install/bin/lvs" <<WRAP
#!/usr/bin/env bash
. "$root/scripts/ros_env.sh"
exec "$root/install/lvs_ros/lib/lvs_ros/lvs" "\$@"
WRAP
chmod +x "$root/install/bin/lvs"
