#!/bin/bash
# Interleaved slices of 10 pairs: calibrated, then uncalibrated, so that the two cases always
# cover the same pairs whenever the sweep is stopped. Stops starting new slices after STOP_AT.
cd /work/wt/sweeprun
. scripts/ros_env.sh
export ROS_DOMAIN_ID=96 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
STOP_AT=${STOP_AT:-06:47}
COMMON="--graph --adaptive-gain --by-pair --j3 0 30 60 --conditions none --time-limit 3.3 --no-plots --pairs 100"
for lo in 0 10 20 30 40 50 60 70 80 90; do
  hi=$((lo+10))
  for case in cal uncal; do
    now=$(date -u +%H:%M)
    if [[ "$now" > "$STOP_AT" ]]; then echo "$(date -u) stop: $now > $STOP_AT"; exit 0; fi
    extra=""; [ $case = uncal ] && extra="--uncalibrated"
    echo "$(date -u +%FT%TZ) start $case $lo:$hi load $(cut -d' ' -f1-3 /proc/loadavg)"
    lvs sweep $COMMON --distortion=-0.25,0,0,0,0 $extra --pair-slice $lo:$hi --out out/k1/${case}_$lo
    echo "$(date -u +%FT%TZ) done $case $lo:$hi rc $? load $(cut -d' ' -f1-3 /proc/loadavg)"
  done
done
for lo in 0 10 20 30 40 50 60 70 80 90; do
  hi=$((lo+10))
  now=$(date -u +%H:%M)
  if [[ "$now" > "$STOP_AT" ]]; then echo "$(date -u) stop: $now > $STOP_AT"; exit 0; fi
  echo "$(date -u +%FT%TZ) start white $lo:$hi load $(cut -d' ' -f1-3 /proc/loadavg)"
  lvs sweep $COMMON --pair-slice $lo:$hi --out out/k1/white_$lo
  echo "$(date -u +%FT%TZ) done white $lo:$hi rc $? load $(cut -d' ' -f1-3 /proc/loadavg)"
done
