"""Experiments over the node graph and the in-process model: run scenarios (scenarios.py) and
the graph session that runs them through the real nodes on simulated time (graph_session.py).
The command-line modules under lvs_ros/cli only parse arguments and call these."""
