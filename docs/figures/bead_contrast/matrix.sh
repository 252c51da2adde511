#!/bin/bash
# lvs bench tracking over 8 scenes x decoys none/default x effects none/realistic, with and
# without bead_contrast (tip prior 25 px, reach margin 0.03 m as a dressed scene runs them).
# Run from a checkout; writes OUT/<photo>_<decoys>_<effects>_bc<F>.json.
cd "$(git rev-parse --show-toplevel)" && source scripts/ros_env.sh
out=${1:-docs/figures/bead_contrast/bench}; mkdir -p "$out"
for photo in white astronaut coffee chelsea rocket hubble_deep_field immunohistochemistry retina; do
  bg=$photo; [ $photo != white ] && bg=skimage:$photo
  for dec in none default; do for fx in none realistic; do for bc in 0 0.85; do
    lvs bench tracking --background $bg --distractors $dec --camera-effects $fx --tip-prior 25 \
      --target-reach-margin 0.03 --poses 12 --bead-contrast $bc --json "$out/${photo}_${dec}_${fx}_bc${bc}.json" > /dev/null
  done; done; done
done
