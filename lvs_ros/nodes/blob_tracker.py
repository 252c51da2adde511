"""blob_tracker: left/right images -> image points of the yellow tip marker and the red target.

The images of one stereo frame are paired by their exact header.stamp (stereo_camera gives
both the same stamp); each is binarised by colour and the image points taken from the largest
blob (core.tracking, paper section 4.1): the tip marker's centre from the free part of its
contour where the leg hides part of it (tip_model sphere), the target's centre from its ring
of beads (target_model ring). A few unmatched frames per side are kept for a partner.
"""
from __future__ import annotations

import collections
import math

import cv2
import numpy as np
import rclpy.logging
from lvs_interfaces.msg import StereoFeatures
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import Image

from ..core import tracking
from . import common

ENCODINGS = ("rgb8", "bgr8")
THRESHOLD_PARAMETERS = ("tip_hsv_low", "tip_hsv_high", "target_hsv_low", "target_hsv_high", "min_area")


def image_error(msg: Image) -> str | None:
    """Why an Image cannot be tracked, or None: an encoding other than rgb8/bgr8, an empty
    image (0 rows or columns), a row step shorter than its pixels, or data whose length is
    not height x step (sensor_msgs/Image: the data holds exactly `height` rows of `step`
    bytes; a longer buffer is as malformed as a shorter one)."""
    if msg.encoding not in ENCODINGS:
        return f"unsupported encoding {msg.encoding!r} (supported: {', '.join(ENCODINGS)})"
    h, w, step = msg.height, msg.width, msg.step
    if h == 0 or w == 0:
        return f"empty {w}x{h} image"
    if step < 3 * w:
        return f"{w}x{h} {msg.encoding} image with step {step} < 3 x width"
    if len(msg.data) != h * step:
        return (f"{w}x{h} image with step {step} has {len(msg.data)} bytes of data, "
                f"not height x step = {h * step}")
    return None


def image_array(msg: Image) -> np.ndarray:
    """HxWx3 uint8 view of an rgb8/bgr8 sensor_msgs/Image (rows may be padded: step).
    Raises ValueError for an image image_error() rejects."""
    error = image_error(msg)
    if error is not None:
        raise ValueError(error)
    h, w, step = msg.height, msg.width, msg.step
    rows = np.frombuffer(msg.data, dtype=np.uint8, count=h * step).reshape(h, step)
    return rows[:, :3 * w].reshape(h, w, 3)


class BlobTracker(Node):
    def __init__(self):
        super().__init__("blob_tracker")
        tip_low, tip_high = tracking.TIP_HSV[0].low, tracking.TIP_HSV[0].high
        target_low, target_high = tracking.TARGET_HSV[0].low, tracking.TARGET_HSV[0].high
        hue = "OpenCV HSV [h 0..179, s 0..255, v 0..255]"
        common.declare(self, "tip_hsv_low", list(tip_low), f"tip marker (yellow): lower {hue}")
        common.declare(self, "tip_hsv_high", list(tip_high), f"tip marker (yellow): upper {hue}")
        common.declare(self, "target_hsv_low", list(target_low),
                       f"target (red): lower {hue}; a lower h above the upper h wraps through 0")
        common.declare(self, "target_hsv_high", list(target_high), f"target (red): upper {hue}")
        common.declare(self, "min_area", tracking.MIN_AREA,
                       "smallest blob [px^2] taken as found")
        self.target_model = common.declare(
            self, "target_model", "ring",
            "ring: centre of a ring target (the beads' homography, else the ellipse fitted to "
            "the red pixels; robust to the leg hiding part of the ring); blob: centroid of the "
            "largest red blob (a ball or a patch)")
        if self.target_model not in ("ring", "blob"):
            self.get_logger().fatal(f"target_model must be 'ring' or 'blob', got {self.target_model!r}")
            raise SystemExit(1)
        self.tip_model = common.declare(
            self, "tip_model", "sphere",
            "sphere: centre of the circle through the free part of the marker's contour when the "
            "leg hides part of it (else the centroid); blob: centroid of the largest yellow blob")
        if self.tip_model not in ("sphere", "blob"):
            self.get_logger().fatal(f"tip_model must be 'sphere' or 'blob', got {self.tip_model!r}")
            raise SystemExit(1)
        self.use_window = common.declare(
            self, "window", True,
            "search each blob in a window about its last box, converting only that to HSV; the "
            "full image when it is lost or the window test fails (core.tracking.WindowTracker)")
        self.max_unmatched = common.declare(self, "max_unmatched", 4,
                                            "frames per side kept waiting for their stereo partner")
        try:
            self.thresholds = self.read_thresholds({})
        except (TypeError, ValueError) as exc:
            self.get_logger().fatal(f"bad threshold parameters: {exc}")
            raise SystemExit(1)
        self.windows = self.make_windows()
        self.pending = {"left": collections.OrderedDict(), "right": collections.OrderedDict()}
        self.frames = 0
        self.rejected = 0   # images refused by image_error
        self.pub = self.create_publisher(StereoFeatures, common.FEATURES, common.STREAM_QOS)
        self.create_subscription(Image, common.LEFT_IMAGE, lambda m: self.on_image("left", m),
                                 common.IMAGE_QOS)
        self.create_subscription(Image, common.RIGHT_IMAGE, lambda m: self.on_image("right", m),
                                 common.IMAGE_QOS)
        self.add_on_set_parameters_callback(self.check_parameters)
        self.add_post_set_parameters_callback(self.apply_parameters)
        self.get_logger().info(f"thresholds: {self.thresholds}")

    # ---------- parameters ----------
    def read_thresholds(self, changed: dict):
        """(tip ranges, target ranges, min_area) from the parameters, `changed` overriding."""
        value = {n: changed.get(n, self.get_parameter(n).value) for n in THRESHOLD_PARAMETERS}
        tip = (tracking.HsvRange.from_lists(value["tip_hsv_low"], value["tip_hsv_high"]),)
        target = (tracking.HsvRange.from_lists(value["target_hsv_low"], value["target_hsv_high"]),)
        min_area = float(value["min_area"])
        if not math.isfinite(min_area) or min_area < 0:
            raise ValueError(f"min_area must be >= 0, got {min_area}")
        return {"tip": tip, "target": target, "min_area": min_area}

    def check_parameters(self, params) -> SetParametersResult:
        changed = {p.name: p.value for p in params if p.name in THRESHOLD_PARAMETERS}
        if changed:
            try:
                self.read_thresholds(changed)
            except (TypeError, ValueError) as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def apply_parameters(self, params) -> None:
        if any(p.name in THRESHOLD_PARAMETERS for p in params):
            self.thresholds = self.read_thresholds({})
            self.windows = self.make_windows()
            self.get_logger().info(f"thresholds: {self.thresholds}")

    def make_windows(self) -> dict[str, tracking.WindowTracker]:
        """One window tracker per camera for the current thresholds and models."""
        t = self.thresholds
        finders = {"tip": (t["tip"], self.tip_model), "target": (t["target"], self.target_model)}
        return {side: tracking.WindowTracker(finders, t["min_area"]) for side in ("left", "right")}

    # ---------- images ----------
    def on_image(self, side: str, msg: Image) -> None:
        error = image_error(msg)
        if error is not None:
            # counted, and logged at most every 5 s: a bad stream must neither end the node
            # nor flood the log
            self.rejected += 1
            self.get_logger().error(f"{side} image rejected: {error} ({self.rejected} images "
                                    f"rejected so far)", throttle_duration_sec=5.0)
            return
        other = "right" if side == "left" else "left"
        key = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        partner = self.pending[other].pop(key, None)
        if partner is None:
            mine = self.pending[side]
            mine[key] = msg
            while len(mine) > self.max_unmatched:
                mine.popitem(last=False)
            return
        # Frames older than a matched pair will find no partner any more.
        for queue in self.pending.values():
            for stale in [k for k in queue if k < key]:
                del queue[stale]
        left, right = (msg, partner) if side == "left" else (partner, msg)
        self.process(left, right)

    def process(self, left: Image, right: Image) -> None:
        try:
            blobs = [self.track(left, "left"), self.track(right, "right")]
        except (ValueError, cv2.error) as exc:
            self.get_logger().error(f"stereo frame rejected: {exc}", throttle_duration_sec=5.0)
            return
        out = StereoFeatures(header=left.header)
        for name in ("tip", "target"):
            bl, br = blobs[0][name], blobs[1][name]
            setattr(out, name, [bl.u, br.u, bl.v, br.v])
            setattr(out, f"{name}_found", [bl.found, br.found])
            setattr(out, f"{name}_area", [bl.area, br.area])
        try:
            self.pub.publish(out)
        except Exception:
            # Ctrl-C shuts the context down while a frame is tracked: not an error.
            if self.context.ok():
                raise
            return
        self.frames += 1

    def track(self, msg: Image, side: str = "left") -> dict[str, tracking.Blob]:
        t = self.thresholds
        image = image_array(msg)
        if self.use_window:
            return self.windows[side].track(image, msg.encoding)
        hsv = tracking.to_hsv(image, msg.encoding)
        tip = tracking.find_sphere_hsv if self.tip_model == "sphere" else tracking.find_blob_hsv
        target = tracking.find_blob_hsv(hsv, t["target"], t["min_area"], image) \
            if self.target_model == "blob" else tracking.find_ring_hsv(hsv, t["target"], t["min_area"])
        return {"tip": tip(hsv, t["tip"], t["min_area"], image), "target": target}

    def destroy_node(self):
        # After Ctrl-C the context is down and the node logger's rosout publisher with it.
        logger = self.get_logger() if self.context.ok() else \
            rclpy.logging.get_logger(self.get_logger().name + ".shutdown")
        logger.info(f"{self.frames} stereo frames tracked, {self.rejected} images rejected")
        return super().destroy_node()


def main(args=None):
    return common.run(BlobTracker, args)
