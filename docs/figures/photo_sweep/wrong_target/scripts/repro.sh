#!/bin/bash
# usage: repro.sh NAME START TARGETXYZ
cd /work/wt/wander && . scripts/ros_env.sh >/dev/null 2>&1; export ROS_DOMAIN_ID=93
N=$1; shift
lvs demo --j3 0 --start="$1" --target-xyz="$2" --seconds 3.3 --rate 30 --adaptive-gain \
  --background skimage:astronaut --distractors default --camera-effects realistic \
  -p blob_tracker.robust:=true -p blob_tracker.tip_hsv_low:=[21,190,100] \
  -p blob_tracker.tip_hsv_high:=[33,255,255] -p blob_tracker.target_hsv_low:=[176,200,80] \
  -p blob_tracker.target_hsv_high:=[4,255,255] -p blob_tracker.tip_prior_radius:=25 \
  -p lvs_controller.gain:=4.0 --bag out/$N/bag --log-dir out/$N/logs --summary out/$N/summary.json --no-progress
