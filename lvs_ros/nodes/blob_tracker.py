"""blob_tracker: left/right images -> image points of the yellow tip marker and the red target.

The images of one stereo frame are paired by header.stamp (ros/pairing.py): the nearest stamps
of the two eyes at most max_pair_skew apart (0: the exact stamp that stereo_camera's simulation
gives both; two real cameras need their frame period's skew); the features carry the left
image's stamp, an image that finds no partner is dropped and counted (unpaired_images). Each
image is checked before anything is allocated for it: at most max_image_pixels, and of the
size its camera's CameraInfo says (both CameraInfo of one size); a refused image is counted,
warned about (rate-limited), and one of the wrong size is answered with lost features, so
the servo halts (a malformed one is dropped). Each image is binarised by colour and the
image points taken from the largest blob (core.tracking, paper section 4.1): the tip
marker's centre from the free part of its contour where the leg hides part of it (tip_model
sphere), the target's centre from its ring of beads (target_model ring).

With `robust: true` both images go to one core.stereo_tracking.StereoTracker instead (every
blob of the colour a candidate, shape, size and stereo tests; two plausible candidates make the
feature lost, "ambiguous"): each feature's confidence and the reason for a loss are published
in StereoFeatures and on /diagnostics ("blob_tracker: details"); `debug_image: true` publishes
~/debug_image, the left and right images side by side with what was decided (core.debug_view).
With `tip_prior_radius` > 0 the robust tracker also takes a prior for the tip marker: where the
joint angles (joint_states, the newest at or before each image's own stamp, at most
tip_prior_max_age before it) and the URDF put it in each image (core.tip_prior, through each
eye's CameraInfo K and D); candidates farther than the radius are not the marker. No usable
joint state or CameraInfo (none yet, stale, rejected as NaN, all newer than the image): no
prior for that frame, tip_detail says why ("no tip prior: ...") and /diagnostics counts the
frame (frames_without_tip_prior). With the prior a marker cut by what is in front of it (a
ring's beads and the shank) that fails the sphere's shape tests may still be taken within the
radius: a disc of the marker's expected image size there (the URDF's marker radius at the
prior's distance), its point that circle's centre (core.stereo_tracking.cut_sphere). With
`tip_predict` a marker found in one image only, both found within the last 30 frames, is
predicted in the other from its prior there and its offset from it then, coarse (confidence
0.5: the servo moves on it, never converges on it). The prior, the reach check and the
epipolar rows of a frame are core.frame_inputs', as `lvs bench tracking` builds them.

With `target_max_jump` > 0 the target does not jump: a find farther than that from its last
confident position is not taken (lost, with the distance); the camera joints of joint_states
move that position as the eyes move (core.tip_prior.reproject). ~/reset_tracking
(std_srvs/Trigger) forgets it and every window: call it after moving the target on purpose.

With `target_reach_margin` > 0 a target must be a point the leg can reach: each stereo pair of
target candidates is triangulated with the cameras of the joint state at each image (as the
tip prior takes it) and their CameraInfo K and D, and a pair farther than the margin from the
tip positions the URDF's joint limits allow (core.reach) is no candidate, before the tracker
decides (so a decoy ring out of reach is neither taken nor anchored by target_max_jump): lost,
"a ring at (x, y, z) m, d m beyond the leg's reach". No usable joint state or CameraInfo for
the frame: every target candidate is refused ("no reach check: ..."), the servo never starts
on an unchecked target, and /diagnostics counts the frame (frames_without_reach_check).

With `epipolar_rows` the stereo test's row_tolerance holds for the right point's distance from
the left point's epipolar line (the cameras of the joint state at each image, through their
CameraInfo K and D; core.reach.epipolar_distance) instead of the rows' difference, which the
two pans make up to 10 px for one point at 640 px. No usable joint state or CameraInfo: the
rows' difference for that frame, counted on /diagnostics (frames_without_epipolar_rows).

The images are subscribed raw and read in place (ros/cdr.py): rclpy's conversion of a 640x480
Image to a Python message copied its pixels three times, a third of this node's CPU.
"""
from __future__ import annotations

import dataclasses
import os

import cv2
import numpy as np
from lvs_interfaces.msg import StereoFeatures
from builtin_interfaces.msg import Time
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Header
from std_srvs.srv import Trigger

from ..core import debug_view, frame_inputs, reach, stereo_tracking, tip_prior, tracking
from ..core.history import StampedHistory
from ..core.kinematics import CAMERA_JOINTS, NECK_JOINTS
from ..ros import common, cdr, parameters, schemas, validation
from ..ros.pairing import StereoPairing

ENCODINGS = ("rgb8", "bgr8")
CAMERA_VIEW_JOINTS = (*CAMERA_JOINTS, *NECK_JOINTS)   # what moves the cameras' view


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
        self.max_pixels = v.max_image_pixels
        cv2.setNumThreads(v.opencv_threads or cv2.getNumThreads())   # 0: OpenCV's own default
        self.finders, self.min_area = finders(v), float(v.min_area)
        self.searches_before = 0   # full-image searches of the window trackers replaced
        self.use_robust = v.robust
        self.stereo_config = schemas.stereo_tracker_config(v)
        self.rois = {n: _roi(getattr(v, f"{n}_roi")) for n in ("tip", "target")}
        self.windows = self.make_windows()
        self.pairing = StereoPairing(round(v.max_pair_skew * 1e9), v.max_unmatched)
        self.frames = 0
        self.no_prior = 0   # frames tracked with tip_prior_radius > 0 but no usable prior
        self.no_reach = 0   # frames tracked with target_reach_margin > 0 but no reach check
        self.no_epipolar = 0    # frames tracked with epipolar_rows on but the rows' difference
        self.rejected = 0   # images refused by image_error or their CameraInfo
        self.sizes: dict[str, tuple[int, int]] = {}    # (width, height) of each side's CameraInfo
        self.intrinsics: dict = {}      # side -> core.camera.Intrinsics of a good CameraInfo
        self.info_fault: dict[str, str] = {}
        self.lost_stamp = None      # the stamp last answered with lost features
        self.rejects = validation.RejectionLog(self.get_logger())
        self.pub = self.create_publisher(StereoFeatures, common.FEATURES, common.STREAM_QOS)
        self.debug_pub = self.create_publisher(Image, "~/debug_image", common.STREAM_QOS) if v.debug_image else None
        self.last_detail = {"tip": "", "target": ""}
        self.last_confidence = {"tip": 0.0, "target": 0.0}
        common.publish_counts(self, lambda: {
            "frames_tracked": self.frames, "images_rejected": self.rejected,
            "unpaired_images": self.pairing.dropped, "largest_pair_skew_us": self.pairing.largest_skew_ns // 1000,
            "full_image_searches": self.full_searches(), "frames_without_tip_prior": self.no_prior,
            "frames_without_reach_check": self.no_reach, "frames_without_epipolar_rows": self.no_epipolar},
            details=lambda: {**{f"{n}_confidence": f"{c:.3f}" for n, c in self.last_confidence.items()},
                             **{f"{n}_detail": d for n, d in self.last_detail.items()}})
        for side, topic, info in (("left", common.LEFT_IMAGE, common.LEFT_INFO),
                                  ("right", common.RIGHT_IMAGE, common.RIGHT_INFO)):
            self.create_subscription(Image, topic, lambda raw, s=side: self.on_image(s, raw),
                                     common.IMAGE_QOS, raw=True)
            reader = common.CameraInfoReader()
            self.create_subscription(CameraInfo, info, validation.guarded(
                lambda raw, s=side, r=reader: self.on_info(s, *r.read(raw)), self.rejects, info),
                common.CAMERA_INFO_QOS, raw=True)
        self.joint_model = self.make_joint_model(v)
        m = self.joint_model
        # the tip prior, the reach check and epipolar_rows: what they read of the frame's cameras
        self.frame_inputs = frame_inputs.FrameInputs() if m is None else frame_inputs.FrameInputs(
            prior_radius=float(v.tip_prior_radius), marker_radius=m["marker"],
            leg_reach=reach.LegReach(m["model"]) if v.target_reach_margin > 0 else None,
            reach_margin=float(v.target_reach_margin), target_kind=self.finders["target"][1],
            epipolar=bool(v.epipolar_rows))
        if v.robust:
            self.create_service(Trigger, "~/reset_tracking", self.on_reset_tracking)
        self.get_logger().info(f"finders: {self.finders}, min_area {self.min_area}")

    def make_joint_model(self, v) -> dict | None:
        """The model, joint names, marker radius, age limit and joint_states history that the
        tip prior, target_max_jump's camera moves, the reach check and epipolar_rows read, with
        its joint_states subscription; None when none is on (or the tracker is not robust)."""
        if v.tip_prior_radius <= 0 and v.target_max_jump <= 0 and v.target_reach_margin <= 0 and not v.epipolar_rows:
            return None
        if not v.robust:
            self.get_logger().warn("tip_prior_radius, target_max_jump, target_reach_margin and epipolar_rows "
                                   "are only used by the robust tracker (robust: false)")
            return None
        from ..core.kinematics import LegEyeModel
        from ..core.urdf_model import load_robot
        model = LegEyeModel(load_robot(v.robot))     # a missing URDF stops the node here
        joints = {"model": model, "joints": tip_prior.prior_joints(model), "marker": tip_prior.marker_radius(model),
                  "max_age": float(v.tip_prior_max_age), "history": StampedHistory()}
        self.create_subscription(JointState, common.JOINT_STATES, validation.guarded(
            self.on_joints, self.rejects, common.JOINT_STATES), common.STREAM_QOS)
        return joints

    def on_reset_tracking(self, request, response):
        """~/reset_tracking: forget where the features were (the windows and the target's last
        confident position): the next frame searches both from scratch."""
        self.windows["stereo"].reset()
        response.success, response.message = True, "tracking reset: both features searched from scratch"
        self.get_logger().info(response.message)
        return response

    # ---------- parameters ----------
    def apply_parameters(self, values, changed) -> None:
        """New thresholds or min_area (validated by the schema): new window trackers."""
        self.finders, self.min_area = finders(values), float(values.min_area)
        self.stereo_config = schemas.stereo_tracker_config(values)
        self.searches_before = self.full_searches()
        self.windows = self.make_windows()
        self.get_logger().info(f"finders: {self.finders}, min_area {self.min_area}")

    def make_windows(self) -> dict:
        """One window tracker per camera for the current finders, or (robust) one stereo tracker."""
        if self.use_robust:
            return {"stereo": stereo_tracking.StereoTracker(self.finders, self.stereo_config, self.rois,
                                                            self.reproject)}
        return {side: tracking.WindowTracker(self.finders, self.min_area) for side in ("left", "right")}

    def full_searches(self) -> int:
        """Features searched in the whole image since the start: the first frame, a feature
        lost, a window test failed (core.tracking.WindowTracker); each is a frame slower."""
        return self.searches_before + sum(w.full_searches for w in self.windows.values())

    # ---------- images ----------
    def on_info(self, side: str, stamp, check, intrinsics) -> None:
        """The image size a camera's CameraInfo promises and its intrinsics (the tip prior's
        projection); a rejected one promises none."""
        if check:
            self.sizes[side] = (intrinsics.width, intrinsics.height)
            self.intrinsics[side] = intrinsics
            self.info_fault.pop(side, None)
        else:
            self.sizes.pop(side, None)
            self.intrinsics.pop(side, None)
            self.info_fault[side] = f"{side} CameraInfo rejected: {check.reason}"
            self.rejects.accept(common.LEFT_INFO if side == "left" else common.RIGHT_INFO, check)

    # ---------- the tip prior ----------
    def on_joints(self, msg: JointState) -> None:
        """A joint state of the prior's joints, kept by its stamp: the angles, or why they
        cannot be used (a frame imaged after it has no prior); a stamp older than the newest
        kept (a simulation reset) starts the history again, a repeated one is dropped."""
        history, joints = self.joint_model["history"], self.joint_model["joints"]
        stamp = common.stamp_to_sec(msg.header.stamp)
        check = validation.joint_state(msg, joints, position=True)
        value = dict(zip(joints, validation.joint_values(msg, joints))) if check \
            else f"joint_states rejected: {check.reason}"
        if not check:
            self.rejects.accept(common.JOINT_STATES, check)
        newest = history.newest()
        if newest is not None and stamp == newest[0]:
            return
        history.add(stamp, value, restart=True)

    def frame_eyes(self, stamps: tuple[float, float]):
        """The joint state at each image's own stamp `stamps` [s] (the newest at or before it, at
        most tip_prior_max_age older: core.tip_prior.frame_eyes), looked up once per image for
        the tip prior, the reach check and the target's camera moves; None when none is on."""
        p = self.joint_model
        return None if p is None else tip_prior.frame_eyes(p["model"], p["history"], stamps, p["max_age"])

    def missing_info(self) -> str:
        """Why a CameraInfo is missing ('' when both eyes have a good one)."""
        return next((self.info_fault.get(side, f"no {side} CameraInfo yet") for side in ("left", "right")
                     if side not in self.intrinsics), "")

    # ---------- the cameras' moves (target_max_jump) ----------
    def view(self, eyes):
        """The camera and neck angles (CAMERA_VIEW_JOINTS' order) of the left image's joint
        state (frame_eyes) as StereoTracker's view, None without a usable one (or with
        target_max_jump off)."""
        if eyes is None or self.stereo_config.target_max_jump <= 0 or eyes[0][0] is None:
            return None
        q = eyes[0][0].q
        return tuple(float(q[name]) for name in CAMERA_VIEW_JOINTS)

    def reproject(self, points, then, now):
        """StereoTracker's reproject: the target's last image points seen from view `then`, as
        the cameras at view `now` see them (core.tip_prior.reproject); None without CameraInfo."""
        if "left" not in self.intrinsics or "right" not in self.intrinsics:
            return None
        return tip_prior.reproject(self.joint_model["model"], self.intrinsics["left"], self.intrinsics["right"],
                                   points, dict(zip(CAMERA_VIEW_JOINTS, then)), dict(zip(CAMERA_VIEW_JOINTS, now)))

    def size_error(self, side: str, msg) -> str | None:
        """Why an image of a valid layout is not to be tracked, from its header alone (before
        its pixels are touched): over max_image_pixels, not the size of its CameraInfo, or the
        two CameraInfo of different sizes."""
        w, h = msg.width, msg.height
        if w * h > self.max_pixels:
            return f"{w}x{h} image is over max_image_pixels = {self.max_pixels}"
        if side in self.sizes and self.sizes[side] != (w, h):
            return f"{w}x{h} image, its CameraInfo says {self.sizes[side][0]}x{self.sizes[side][1]}"
        if len(self.sizes) == 2 and self.sizes["left"] != self.sizes["right"]:
            return (f"the left CameraInfo is {self.sizes['left'][0]}x{self.sizes['left'][1]}, the right "
                    f"{self.sizes['right'][0]}x{self.sizes['right'][1]}")
        return None

    def on_image(self, side: str, raw: bytes) -> None:
        msg, lost = None, False
        try:
            msg = cdr.decode(raw)       # a view into raw: nothing copied yet
            error = image_error(msg)
            if error is None:
                error = self.size_error(side, msg)
                lost = error is not None
        except ValueError as exc:
            error = str(exc)
        if error is not None:
            # counted, and logged at most every 5 s: a bad stream must neither end the node
            # nor flood the log
            self.rejected += 1
            self.get_logger().error(f"{side} image rejected: {error} ({self.rejected} images "
                                    f"rejected so far)", throttle_duration_sec=5.0)
            if lost:    # a well-formed image of a stream that is not the calibrated one
                self.publish_lost(msg, f"{side} image refused: {error}")
            return
        dropped = self.pairing.dropped
        pair = self.pairing.add(side, msg.stamp_sec * 1_000_000_000 + msg.stamp_nanosec, msg)
        if self.pairing.dropped > dropped:  # e.g. two free-running cameras with max_pair_skew 0
            self.get_logger().warn(f"{self.pairing.dropped} images found no partner within max_pair_skew = "
                                   f"{self.pairing.max_skew_ns * 1e-9:g} s", throttle_duration_sec=5.0)
        if pair is not None:
            self.process(pair[0], pair[1])

    def publish_lost(self, msg: cdr.ImageView, reason: str) -> None:
        """Features lost in both images, stamped with a refused image (once per stamp): the
        servo halts on them instead of acting on a stream it cannot see."""
        stamp = (msg.stamp_sec, msg.stamp_nanosec)
        if stamp == self.lost_stamp:
            return
        self.lost_stamp = stamp
        nan = float("nan")
        out = StereoFeatures(header=Header(stamp=Time(sec=msg.stamp_sec, nanosec=msg.stamp_nanosec),
                                           frame_id=msg.frame_id))
        for name in ("tip", "target"):
            setattr(out, name, [nan] * 4)
            setattr(out, f"{name}_found", [False, False])
            setattr(out, f"{name}_area", [0.0, 0.0])
            setattr(out, f"{name}_detail", reason)
        common.publish_all(self, [(self.pub, out)])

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
                tracker.reset(windows_only=True)
            stamps = tuple(m.stamp_sec + m.stamp_nanosec * 1e-9 for m in (left, right))
            eyes = self.frame_eyes(stamps)
            missing = self.missing_info()
            inputs = self.frame_inputs.of(eyes, None if missing else (self.intrinsics["left"], self.intrinsics["right"]),
                                          missing)
            why, unchecked = inputs.no_prior, inputs.no_reach
            self.no_reach += bool(unchecked)
            self.no_epipolar += bool(inputs.no_rows)
            # the right image in the left one's channel order (unchanged when they agree)
            out = tracker.track(image_array(left), _as(image_array(right), right.encoding, left.encoding),
                                left.encoding, inputs.priors, self.view(eyes), inputs.reach, inputs.rows)
            if unchecked and not out["target"].detail.startswith("no reach check"):
                target = out["target"]    # lost for another reason first: this one too
                out["target"] = dataclasses.replace(target, detail=f"{target.detail}; no reach check: {unchecked}")
            if why:
                self.no_prior += 1
                tip = out["tip"]
                out["tip"] = dataclasses.replace(tip, detail="; ".join(filter(None, (tip.detail, f"no tip prior: {why}"))))
            return out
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
                                         f"{self.pairing.dropped} unpaired, largest pair skew "
                                         f"{self.pairing.largest_skew_ns / 1e6:.3f} ms, "
                                         f"{self.full_searches()} features searched in the whole image")
        return super().destroy_node()


def main(args=None):
    # with the project's Fast DDS profiles, the image readers free each sample when it is taken
    # (their DYNAMIC reader memory, config/fastdds_single_host.xml): a burst of huge frames must
    # not keep its memory. Another profile file is left to its own endpoint settings.
    if os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE", "").endswith(("fastdds_single_host.xml",
                                                                       "fastdds_multihost.xml")):
        os.environ.setdefault("RMW_FASTRTPS_USE_QOS_FROM_XML", "1")
    return common.run(BlobTracker, args)
