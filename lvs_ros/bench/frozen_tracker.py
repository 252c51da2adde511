"""blob_tracker without the tracking: the pipeline benchmark's way to measure what the graph
costs around the tracker (`lvs bench --quick --json PATH --tracker frozen`).

The node is blob_tracker itself (same name, parameters, topics, QoS, raw image subscriptions,
pairing by stamp and StereoFeatures publication) except that it tracks each camera's first
image only and then answers every later stereo pair with those image points, stamped with the
pair's stamp. With the pre-rendered camera (bench.synthetic_camera) the images do not change,
so the features are the ones blob_tracker would publish; the difference between a run with
this node and one with blob_tracker is the tracking's share of the latency and of the CPU.

    python -m lvs_ros.bench.frozen_tracker --ros-args --params-file .../blob_tracker.yaml ...
"""
from __future__ import annotations

import sys

from ..ros import common
from ..nodes.blob_tracker import BlobTracker


class FrozenTracker(BlobTracker):
    def __init__(self):
        self.frozen = {}
        super().__init__()
        self.get_logger().info("frozen: tracking each camera's first image only, then publishing "
                               "its image points for every stereo pair")

    def track(self, msg, side: str = "left"):
        if side not in self.frozen:
            self.frozen[side] = super().track(msg, side)
        return self.frozen[side]


def main(args=None):
    return common.run(FrozenTracker, args)


if __name__ == "__main__":
    sys.exit(main())
