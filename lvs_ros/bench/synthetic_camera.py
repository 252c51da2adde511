"""stereo_camera without the rendering: the pipeline benchmark's way to separate render time
from transport time.

The node is stereo_camera itself (same name, parameters, topics, QoS, messages and publish())
except that it renders one stereo pair, at the first joint_states, and then publishes that
pre-rendered pair at every tick with a fresh stamp. With the leg held still the images are the
ones stereo_camera would render, so blob_tracker and the rest do the same work.

    python -m lvs_ros.bench.synthetic_camera --ros-args --params-file .../stereo_camera.yaml ...
"""
from __future__ import annotations

import sys

from ..ros import common
from ..nodes.stereo_camera import StereoCamera


class SyntheticCamera(StereoCamera):
    def __init__(self):
        self.frame = None
        super().__init__()
        if self.backend != "pybullet":
            self.fail("the synthetic camera needs the pybullet backend (it renders one pair)")

    def on_render_timer(self) -> None:
        if self.q is None:
            return
        if self.frame is None:
            self.frame = self.render(self.get_clock().now().to_msg())[1]     # (stamps, images)
            self.get_logger().info("rendered once: publishing this stereo pair from now on")
        self.publish(self.get_clock().now().to_msg(), self.frame)


def main(args=None):
    return common.run(SyntheticCamera, args)


if __name__ == "__main__":
    sys.exit(main())
