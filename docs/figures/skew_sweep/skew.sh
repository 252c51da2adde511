#!/bin/bash
# Capture skew 0, 5, 15, 30 ms over pairs 0-9 (the lens sweep's first pairs), in slices of 5
# pairs alternating the skews; stops starting new slices after STOP_AT.
cd /work/wt/sweeprun
. scripts/ros_env.sh
export ROS_DOMAIN_ID=96 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
STOP_AT=${STOP_AT:-07:01}
COMMON="--graph --adaptive-gain --by-pair --j3 0 30 60 --conditions none --time-limit 3.3 --no-plots --pairs 100"
for lo in 0 5; do
  for ms in 0 5 15 30; do
    now=$(date -u +%H:%M)
    if [[ "$now" > "$STOP_AT" ]]; then echo "$(date -u) stop: $now > $STOP_AT"; exit 0; fi
    echo "$(date -u +%FT%TZ) start skew $ms $lo load $(cut -d' ' -f1-3 /proc/loadavg)"
    lvs sweep $COMMON --capture-skew $ms --pair-slice $lo:$((lo+5)) --out out/k1/skew_${ms}_$lo
    echo "$(date -u +%FT%TZ) done skew $ms $lo rc $? load $(cut -d' ' -f1-3 /proc/loadavg)"
  done
done
