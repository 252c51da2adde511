import json, sys
from lvs_ros.experiments.demo import j3_sweep
which = sys.argv[1]
if which == "ff":
    r = j3_sweep(50, 12, feed_forward=True, graph_runs=50, log_dir="out/j3_sweep50/logs_ff")
else:
    r = j3_sweep(50, 12, feed_forward=False, graph_runs=0, log_dir="out/j3_sweep50/logs_noff")
json.dump(r, open(f"out/j3_sweep50/{which}.json", "w"), indent=1)
