"""blob_tracker: left/right images -> image points of the yellow tip marker and the red target.

The images of one stereo frame are paired by their exact header.stamp (stereo_camera gives
both the same stamp); each is binarised by colour and the image points taken from the largest
blob (core.tracking, paper section 4.1): the tip marker's centre from the free part of its
contour where the leg hides part of it (tip_model sphere), the target's centre from its ring
of beads (target_model ring). A few unmatched frames per side are kept for a partner.

With `robust: true` both images go to one core.stereo_tracking.StereoTracker instead (every
blob of the colour a candidate, shape, size and stereo tests; two plausible candidates make the
feature lost, "ambiguous"): each feature's confidence and the reason for a loss are published
in StereoFeatures and on /diagnostics ("blob_tracker: details"); `debug_image: true` publishes
~/debug_image, the left and right images side by side with what was decided (core.debug_view).

The images are subscribed raw and read in place (ros/cdr.py): rclpy's conversion of a 640x480
Image to a Python message copied its pixels three times, a third of this node's CPU.
"""
from __future__ import annotations

import collections

import cv2
import numpy as np
from lvs_interfaces.msg import StereoFeatures
from builtin_interfaces.msg import Time
from rclpy.node import Node
from sensor_msgs.msg import Image
from std_msgs.msg import Header

from ..core import debug_view, stereo_tracking, tracking
from ..ros import common, cdr, parameters, schemas

ENCODINGS = ("rgb8", "bgr8")


def image_error(msg) -> str | None:
    """Why an Image cannot be tracked, or None: an encoding other than rgb8/bgr8, an empty
    image (0 rows or columns), a row step shorter than its pixels, or data whose length is
    not height x step (sensor_msgs/Image: the data holds exactly `height` rows of `step`
    bytes; a longer buffer is as malformed as a shorter one). msg: an Image or a
    cdr.ImageView."""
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


def image_array(msg) -> np.ndarray:
    """HxWx3 uint8 view of an rgb8/bgr8 sensor_msgs/Image (rows may be padded: step).
    Raises ValueError for an image image_error() rejects."""
    error = image_error(msg)
    if error is not None:
        raise ValueError(error)
    h, w, step = msg.height, msg.width, msg.step
    rows = np.frombuffer(msg.data, dtype=np.uint8, count=h * step).reshape(h, step)
    return rows[:, :3 * w].reshape(h, w, 3)


def _as(image: np.ndarray, encoding: str, wanted: str) -> np.ndarray:
    """image (rgb8 or bgr8) in the wanted channel order."""
    return image if encoding == wanted else image[..., ::-1]


def _roi(values) -> tuple[int, int, int, int] | None:
    """A *_roi parameter as (x, y, w, h), None for the whole image (width or height 0)."""
    x, y, w, h = (int(v) for v in values)
    return None if w == 0 or h == 0 else (x, y, w, h)


def stereo_config(v) -> stereo_tracking.StereoTrackerConfig:
    """The robust tracker's thresholds from the node's parameter values."""
    return stereo_tracking.StereoTrackerConfig(min_area=float(v.min_area), row_tolerance=float(v.row_tolerance),
                                               min_separation=float(v.min_separation))


def finders(v) -> dict:
    """The tip's and the target's finders (HSV ranges and model, core.tracking.feature_finders)
    from the node's parameter values."""
    return tracking.feature_finders(lambda name: getattr(v, name))


class BlobTracker(Node):
    def __init__(self):
        super().__init__("blob_tracker", **parameters.NODE_OPTIONS)
        self.parameters = parameters.declare(self, schemas.BLOB_TRACKER, on_change=self.apply_parameters)
        v = self.parameters.values          # ParameterError (a ValueError): one line, exit 1
        self.use_window = v.window
        self.max_unmatched = v.max_unmatched
        cv2.setNumThreads(v.opencv_threads or cv2.getNumThreads())   # 0: OpenCV's own default
        self.finders, self.min_area = finders(v), float(v.min_area)
        self.searches_before = 0   # full-image searches of the window trackers replaced
        self.use_robust = v.robust
        self.stereo_config = stereo_config(v)
        self.rois = {n: _roi(getattr(v, f"{n}_roi")) for n in ("tip", "target")}
        self.windows = self.make_windows()
        self.pending = {"left": collections.OrderedDict(), "right": collections.OrderedDict()}
        self.frames = 0
        self.rejected = 0   # images refused by image_error
        self.pub = self.create_publisher(StereoFeatures, common.FEATURES, common.STREAM_QOS)
        self.debug_pub = self.create_publisher(Image, "~/debug_image", common.STREAM_QOS) if v.debug_image else None
        self.last_detail = {"tip": "", "target": ""}
        self.last_confidence = {"tip": 0.0, "target": 0.0}
        common.publish_counts(self, lambda: {"frames_tracked": self.frames, "images_rejected": self.rejected,
                                             "full_image_searches": self.full_searches()},
                              details=lambda: {**{f"{n}_confidence": f"{c:.3f}" for n, c in self.last_confidence.items()},
                                               **{f"{n}_detail": d for n, d in self.last_detail.items()}})
        for side, topic in (("left", common.LEFT_IMAGE), ("right", common.RIGHT_IMAGE)):
            self.create_subscription(Image, topic, lambda raw, s=side: self.on_image(s, raw),
                                     common.IMAGE_QOS, raw=True)
        self.get_logger().info(f"finders: {self.finders}, min_area {self.min_area}")

    # ---------- parameters ----------
    def apply_parameters(self, values, changed) -> None:
        """New thresholds or min_area (validated by the schema): new window trackers."""
        self.finders, self.min_area = finders(values), float(values.min_area)
        self.stereo_config = stereo_config(values)
        self.searches_before = self.full_searches()
        self.windows = self.make_windows()
        self.get_logger().info(f"finders: {self.finders}, min_area {self.min_area}")

    def make_windows(self) -> dict:
        """One window tracker per camera for the current finders, or (robust) one stereo tracker."""
        if self.use_robust:
            return {"stereo": stereo_tracking.StereoTracker(self.finders, self.stereo_config, self.rois)}
        return {side: tracking.WindowTracker(self.finders, self.min_area) for side in ("left", "right")}

    def full_searches(self) -> int:
        """Features searched in the whole image since the start: the first frame, a feature
        lost, a window test failed (core.tracking.WindowTracker); each is a frame slower."""
        return self.searches_before + sum(w.full_searches for w in self.windows.values())

    # ---------- images ----------
    def on_image(self, side: str, raw: bytes) -> None:
        try:
            msg = cdr.decode(raw)
            error = image_error(msg)
        except ValueError as exc:
            error = str(exc)
        if error is not None:
            # counted, and logged at most every 5 s: a bad stream must neither end the node
            # nor flood the log
            self.rejected += 1
            self.get_logger().error(f"{side} image rejected: {error} ({self.rejected} images "
                                    f"rejected so far)", throttle_duration_sec=5.0)
            return
        other = "right" if side == "left" else "left"
        key = (msg.stamp_sec, msg.stamp_nanosec)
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

    def process(self, left: cdr.ImageView, right: cdr.ImageView) -> None:
        try:
            features = self.track_pair(left, right)
        except (ValueError, cv2.error) as exc:
            self.get_logger().error(f"stereo frame rejected: {exc}", throttle_duration_sec=5.0)
            return
        out = StereoFeatures(header=Header(stamp=Time(sec=left.stamp_sec, nanosec=left.stamp_nanosec),
                                           frame_id=left.frame_id))
        for name, f in features.items():
            bl, br = f.left, f.right
            setattr(out, name, [bl.u, br.u, bl.v, br.v])
            setattr(out, f"{name}_found", [bl.found, br.found])
            setattr(out, f"{name}_area", [bl.area, br.area])
            setattr(out, f"{name}_confidence", [float(c) for c in f.confidence])
            setattr(out, f"{name}_detail", f.detail)
            self.last_detail[name], self.last_confidence[name] = f.detail, float(min(f.confidence))
        if common.publish_all(self, [(self.pub, out)]):
            self.frames += 1
        if self.debug_pub is not None:
            self.publish_debug(out.header, left, right, features)

    def track_pair(self, left: cdr.ImageView, right: cdr.ImageView) -> dict[str, stereo_tracking.StereoFeature]:
        """name -> StereoFeature of one stereo frame, by the robust or the per-image tracker."""
        if self.use_robust:
            tracker = self.windows["stereo"]
            if not self.use_window:
                tracker.reset()
            return tracker.track(image_array(left), image_array(right), left.encoding) \
                if left.encoding == right.encoding else \
                tracker.track(image_array(left), _as(image_array(right), right.encoding, left.encoding),
                              left.encoding)
        blobs = [self.track(left, "left"), self.track(right, "right")]
        return {n: stereo_tracking.StereoFeature(blobs[0][n], blobs[1][n],
                                                 (float(blobs[0][n].found), float(blobs[1][n].found)), "")
                for n in self.finders}

    def track(self, msg: cdr.ImageView, side: str = "left") -> dict[str, tracking.Blob]:
        tracker = self.windows[side]
        if not self.use_window:
            tracker.reset()     # window: false: every feature searched in the whole image
        return tracker.track(image_array(msg), msg.encoding)

    def publish_debug(self, header, left: cdr.ImageView, right: cdr.ImageView, features) -> None:
        """~/debug_image: what the tracker saw and decided (core.debug_view), rgb8."""
        images = [_as(image_array(m), m.encoding, "rgb8") for m in (left, right)]
        tracker = self.windows.get("stereo")
        windows = {n: tracker.windows(n) for n in features} if tracker is not None else None
        picture = debug_view.draw(images[0], images[1], features, windows)
        h, w = picture.shape[:2]
        self.debug_pub.publish(Image(header=header, height=h, width=w, encoding="rgb8", is_bigendian=0,
                                     step=3 * w, data=picture.tobytes()))

    def destroy_node(self):
        common.closing_logger(self).info(f"{self.frames} stereo frames tracked, {self.rejected} images rejected, "
                                         f"{self.full_searches()} features searched in the whole image")
        return super().destroy_node()


def main(args=None):
    return common.run(BlobTracker, args)
