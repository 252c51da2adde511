#!/bin/bash
# The lens sweep's last 20 pairs (calibrated, uncalibrated interleaved), then the same 100 pairs
# without a lens, then slice 0:10 again with this code (do the earlier slices still hold?).
cd /work/wt/sweeprun
. scripts/ros_env.sh
export ROS_DOMAIN_ID=95 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
STOP_AT=${STOP_AT:-10:30}
COMMON="--graph --adaptive-gain --by-pair --j3 0 30 60 --conditions none --time-limit 3.3 --no-plots --pairs 100"
run() {  # case lo
  now=$(date -u +%H:%M)
  if [[ "$now" > "$STOP_AT" ]]; then echo "$(date -u) stop: $now > $STOP_AT"; exit 0; fi
  hi=$(($2+10)); extra=""
  case $1 in cal) extra="--distortion=-0.25,0,0,0,0";; uncal) extra="--distortion=-0.25,0,0,0,0 --uncalibrated";; esac
  echo "$(date -u +%FT%TZ) start $1 $2:$hi load $(cut -d' ' -f1-3 /proc/loadavg) commit $(git rev-parse --short HEAD)"
  lvs sweep $COMMON $extra --pair-slice $2:$hi --out out/k1/$1_$2$3
  echo "$(date -u +%FT%TZ) done $1 $2:$hi rc $? load $(cut -d' ' -f1-3 /proc/loadavg)"
}
for lo in 80 90; do run cal $lo; run uncal $lo; done
for lo in 0 10 20 30 40 50 60 70 80 90; do run white $lo; done
run cal 0 _again; run uncal 0 _again
