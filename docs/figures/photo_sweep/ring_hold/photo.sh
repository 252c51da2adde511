#!/bin/bash
# photo sweep: astronaut wall, default decoys, realistic effects (real_scene layer applies), pairs LO:HI, extra -p after name
cd "$(git rev-parse --show-toplevel)"
. scripts/ros_env.sh
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-82} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
name=$1; slice=$2; shift 2
echo "$(date -u +%FT%TZ) start $name $slice load $(cut -d' ' -f1-3 /proc/loadavg) commit $(git rev-parse --short HEAD)"
lvs sweep --graph --background skimage:astronaut --distractors default --camera-effects realistic "$@" \
  --adaptive-gain --by-pair --j3 0 30 60 --conditions none --time-limit 3.3 --pairs 100 \
  --pair-slice $slice --no-plots --out out/photo/$name
echo "$(date -u +%FT%TZ) done $name rc $? load $(cut -d' ' -f1-3 /proc/loadavg)"
