#!/bin/bash
# The photo-scene graph sweep (astronaut wall, default decoys, realistic effects, robust tracker,
# tight ranges, tip prior 25 px) on pairs LO:HI, with the extra -p options given after the name.
cd /work/wt/sweeprun
. scripts/ros_env.sh
export ROS_DOMAIN_ID=95 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
name=$1; slice=$2; shift 2
echo "$(date -u +%FT%TZ) start $name $slice load $(cut -d' ' -f1-3 /proc/loadavg) commit $(git rev-parse --short HEAD)"
lvs sweep --graph --background skimage:astronaut --distractors default --camera-effects realistic \
  -p blob_tracker.robust:=true -p blob_tracker.tip_hsv_low:=[21,190,100] \
  -p blob_tracker.tip_hsv_high:=[33,255,255] -p blob_tracker.target_hsv_low:=[176,200,80] \
  -p blob_tracker.target_hsv_high:=[4,255,255] -p blob_tracker.tip_prior_radius:=25 "$@" \
  --adaptive-gain --by-pair --j3 0 30 60 --conditions none --time-limit 3.3 --pairs 100 \
  --pair-slice $slice --no-plots --out out/photo/$name
echo "$(date -u +%FT%TZ) done $name rc $? load $(cut -d' ' -f1-3 /proc/loadavg)"
