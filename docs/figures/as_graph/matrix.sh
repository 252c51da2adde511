#!/bin/bash
# lvs bench tracking --as-graph over 8 scenes x decoys none/default x effects none/realistic:
# the cameras and blob_tracker as the simulated graph runs them in each scene (a dressed scene:
# the real_scene layer, 640 x 480). Run from a checkout; writes OUT/<photo>_<decoys>_<effects>.json.
cd "$(git rev-parse --show-toplevel)" && source scripts/ros_env.sh
out=${1:-docs/figures/as_graph/bench}; mkdir -p "$out"
for photo in white astronaut coffee chelsea rocket hubble_deep_field immunohistochemistry retina; do
  bg=$photo; [ $photo != white ] && bg=skimage:$photo
  for dec in none default; do for fx in none realistic; do
    lvs bench tracking --as-graph --background $bg --distractors $dec --camera-effects $fx --poses 12 \
      --json "$out/${photo}_${dec}_${fx}.json" > /dev/null
  done; done
done
