"""The parameter schemas of the six nodes: every parameter each node declares, with its type,
default, unit, description and allowed values (lvs_ros.ros.parameters).

Defaults are written once: here, or in the core where the core already holds them (the servo's
in core.control.ServoParams, the HSV thresholds in core.tracking, joint and frame names in
core.kinematics), read from there. config/<node>.yaml holds the values a graph runs with;
test/nodes/test_config_files.py checks each against its schema.

A parameter that only one backend reads is under that backend's namespace, a dotted ROS name
(`pybullet.target_xyz`: in a parameter file `pybullet: {target_xyz: [...]}` under
ros__parameters, on the command line `-p pybullet.target_xyz:=[...]`, in the values object
`values.pybullet.target_xyz`); what every backend reads stays top-level. `robot` is top-level in
every node: it names the URDF, the one source of geometry, whichever backend runs.
"""
from __future__ import annotations

import math

from ..core import calibration, stereo_tracking, tracking
from ..core.control import SERVO_BOUNDS, ServoParams
from ..core.gaze import GazeParams
from ..core.joint_guard import DEFAULT_DECELERATION, DEFAULT_MARGIN
from ..core.kinematics import CAMERA_JOINTS, LEG_JOINTS, NECK_JOINTS, OPTICAL_FRAMES, REDUNDANT_JOINT
from .parameters import Check, ParamSpec, Range, Schema, specs_from_dataclass

DEFAULT_ROBOT = "hoap1"   # URDF preset: urdf/<name>.urdf
POSITIVE = Range.gt(0)
NON_NEGATIVE = Range.ge(0)
# OpenCV 8-bit HSV per element, as core.tracking.HSV_LIMITS states it (the one statement)
HSV = tuple(Range.closed(lo, hi) for lo, hi in tracking.HSV_LIMITS)
HSV_TEXT = tracking.HSV_TEXT
LEG_AND_J3 = len(LEG_JOINTS) + 1


def _distractors(value):
    # the form and every object's fields; a preset's objects depend on the robot (made later)
    from ..sim.dressing import parse_distractors
    parse_distractors(value, preset=lambda name: ())


def _camera_effects(value):
    from ..sim.camera_effects import parse_effects
    parse_effects(value)


def _hsv_pair(low, high):
    tracking.HsvRange.from_lists(low, high)   # raises ValueError: s and v need low <= high


def _distortion(values):
    calibration.parse_distortion(values)    # ValueError: neither 5 nor 10 coefficients


STEREO_CAMERA = Schema("stereo_camera", [
    ParamSpec("backend", "string", "pybullet",
              "pybullet: render the URDF robot posed by joint_states and the red target; "
              "opencv: two cv2.VideoCapture devices or video files; each backend's own parameters "
              "are under its name (pybullet.*, opencv.*)", choices=("pybullet", "opencv")),
    # top-level in every node: the URDF is the one source of geometry (the pybullet backend
    # renders it; any backend's node names and frames come from it)
    ParamSpec("robot", "string", DEFAULT_ROBOT, "URDF preset name or .urdf path (pybullet renders it)",
              not_empty=True),
    ParamSpec("rate_hz", "double", 30.0, "frame rate (opencv; pybullet with pybullet.trigger timer)",
              unit="Hz", range=POSITIVE),
    ParamSpec("width", "int", 320, "image width", unit="px", range=Range.ge(1)),
    ParamSpec("height", "int", 240, "image height", unit="px", range=Range.ge(1)),
    ParamSpec("vertical_fov", "double", 1.0,
              "vertical field of view of the pinhole in CameraInfo (and of the rendering); 1.0 "
              "keeps Table 2's region in view when the cameras fixate its centre", unit="rad",
              range=Range.open(0.0, math.pi)),
    ParamSpec("left_frame_id", "string", OPTICAL_FRAMES["left"],
              "header.frame_id of the left image and CameraInfo", not_empty=True),
    ParamSpec("right_frame_id", "string", OPTICAL_FRAMES["right"],
              "header.frame_id of the right image and CameraInfo", not_empty=True),
    ParamSpec("left_camera_info_url", "string", "",
              "left calibration file (camera_calibration_parsers YAML) as file:///path, "
              "package://PKG/path or a path; its CameraInfo is published (the file's size must be "
              "width x height); empty: the pinhole of vertical_fov"),
    ParamSpec("right_camera_info_url", "string", "",
              "right calibration file, as left_camera_info_url"),
    ParamSpec("pybullet.trigger", "string", "timer",
              "timer (render at rate_hz on the node's clock) | joint_states (render each "
              "joint_states message with a newer stamp, stamped with it: the lockstep simulation, "
              "where the bridge publishes one per camera period)", choices=("timer", "joint_states")),
    ParamSpec("pybullet.target_xyz", "double_array", (0.0, 0.0, 0.0),
              "red target centre in base_link (settable at runtime; also set by the target "
              "topic); all zero: the centre of Table 2's region of this robot", unit="m",
              length=3, dynamic=True),
    ParamSpec("pybullet.target_shape", "string", "ring",
              "'ring' (red beads facing the cameras, the tip marker fits in its hole) or 'sphere'",
              choices=("ring", "sphere")),
    ParamSpec("pybullet.target_radius", "double", 0.0,
              "ring or sphere radius; 0: twice (ring) or once (sphere) the URDF tip marker's "
              "radius", unit="m", range=NON_NEGATIVE),
    ParamSpec("pybullet.distortion", "double_array", (0.0,) * 5,
              "the simulated lenses' plumb_bob distortion k1, k2, p1, p2, k3 (OpenCV's order): 5 "
              "values for both eyes or 10 (left, then right); all zero: ideal pinholes"),
    ParamSpec("pybullet.report_distortion", "bool", True,
              "CameraInfo reports pybullet.distortion as D (a calibrated camera); false: D = 0 (an "
              "uncalibrated user); a camera_info_url's file is reported as it is"),
    ParamSpec("pybullet.capture_skew", "double", 0.0,
              "the right eye takes its frame this long after the left (stamped so), the robot "
              "posed by the joint_states extrapolated with their velocities; 0: one stamp per pair",
              unit="s", range=Range.closed(0.0, 1.0)),
    # the scene besides the robot and the target (sim/dressing.py, sim/camera_effects.py,
    # docs/scenes.md); the defaults are the white world of a plain render
    ParamSpec("pybullet.background", "string", "",
              "photo on a wall behind the workspace: an image file (anything OpenCV reads) or "
              "skimage:NAME (a photo scikit-image ships, e.g. skimage:astronaut); empty: the "
              "white world"),
    ParamSpec("pybullet.background_distance", "double", 0.8,
              "the wall's distance from the eyes' midpoint along their mean optical axis at the "
              "fixation of Table 2's region centre (it faces the cameras there)", unit="m",
              range=Range.closed(0.05, 5.0)),
    ParamSpec("pybullet.floor", "string", "",
              "texture of a horizontal floor below all the leg can reach: an image file or "
              "skimage:NAME; empty: none"),
    ParamSpec("pybullet.distractors", "string", "none",
              "decoy objects: a preset (none | default: a yellow ball of the tip marker's size, "
              "a red bead ring and a red patch of the target's, in view, outside the region), a "
              "YAML file or inline YAML list of {shape, rgba, size, xyz, motion}; settable at "
              "runtime (replaces the decoys)", not_empty=True, dynamic=True),
    ParamSpec("pybullet.light.direction", "double_array", (0.0, 0.0, 0.0),
              "direction towards the light in base_link; all zero: from behind each camera",
              length=3),
    ParamSpec("pybullet.light.color", "double_array", (1.0, 1.0, 1.0), "light colour (r, g, b)",
              length=3, range=Range.closed(0.0, 1.0)),
    ParamSpec("pybullet.light.ambient", "double", 0.65, "ambient coefficient",
              range=Range.closed(0.0, 2.0)),
    ParamSpec("pybullet.light.diffuse", "double", 0.35, "diffuse coefficient",
              range=Range.closed(0.0, 2.0)),
    ParamSpec("pybullet.light.specular", "double", 0.0, "specular coefficient",
              range=Range.closed(0.0, 2.0)),
    ParamSpec("pybullet.light.drift", "double_array", (0.0, 0.0, 0.0),
              "slow sinusoid over sim time: (amplitude of the direction's turn about base_link z "
              "[rad], amplitude of the intensity [fraction of ambient and diffuse], period [s]); "
              "all zero: none", element_ranges=(Range.closed(0.0, math.pi), Range.closed(0.0, 1.0),
                                                NON_NEGATIVE)),
    ParamSpec("pybullet.camera_effects", "string", "none",
              "what a real camera adds to each rendered image, per eye: none | realistic (noise, "
              "defocus, exposure and white-balance drift, MJPEG; docs/scenes.md) | a YAML file "
              "of camera_effects.EffectsConfig fields", not_empty=True),
    ParamSpec("pybullet.camera_effects_seed", "int", 0,
              "seed of the camera effects' noise and per-eye gains (the same seed: the same images)",
              range=Range.ge(0)),
    ParamSpec("opencv.left_device", "string", "0",
              "left camera, a device index ('0') or a video file path", not_empty=True,
              int_as_string=True),
    ParamSpec("opencv.right_device", "string", "1",
              "right camera, a device index ('1') or a video file path", not_empty=True,
              int_as_string=True),
    ParamSpec("opencv.loop_video", "bool", True, "restart video files at their end (false: stop)"),
], checks=[Check(("pybullet.distortion",), _distortion), Check(("pybullet.distractors",), _distractors),
           Check(("pybullet.camera_effects",), _camera_effects)])

BLOB_TRACKER = Schema("blob_tracker", [
    ParamSpec("tip_hsv_low", "int_array", tracking.TIP_HSV[0].low,
              f"tip marker (yellow): lower {HSV_TEXT}", element_ranges=HSV, dynamic=True),
    ParamSpec("tip_hsv_high", "int_array", tracking.TIP_HSV[0].high,
              f"tip marker (yellow): upper {HSV_TEXT}", element_ranges=HSV, dynamic=True),
    ParamSpec("target_hsv_low", "int_array", tracking.TARGET_HSV[0].low,
              f"target (red): lower {HSV_TEXT}; a lower h above the upper h wraps through 0",
              element_ranges=HSV, dynamic=True),
    ParamSpec("target_hsv_high", "int_array", tracking.TARGET_HSV[0].high,
              f"target (red): upper {HSV_TEXT}", element_ranges=HSV, dynamic=True),
    ParamSpec("min_area", "double", tracking.MIN_AREA, "smallest blob taken as found",
              unit="px^2", range=NON_NEGATIVE, dynamic=True),
    ParamSpec("target_model", "string", "ring",
              "ring: centre of the ellipse fitted to the red pixels (robust to the leg hiding part "
              "of a ring target); blob: centroid of the largest red blob (a ball or a patch)",
              choices=("ring", "blob")),
    ParamSpec("max_unmatched", "int", 4, "frames per side kept waiting for their stereo partner",
              range=Range.ge(1)),
    ParamSpec("max_pair_skew", "double", 0.0,
              "left and right images pair by the nearest stamps at most this far apart "
              "(message_filters ApproximateTime); 0: exact stamps only (the simulation's)",
              unit="s", range=Range.closed(0.0, 1.0)),
    ParamSpec("max_image_pixels", "int", 1280 * 960,
              "an image of more pixels is refused before it is read (the largest stream the "
              "project runs: 1280x960, lvs bench's growth section)", unit="px", range=Range.ge(1)),
    ParamSpec("tip_model", "string", "sphere",
              "sphere: centre of the circle through the free part of the tip marker's contour "
              "(robust to the leg hiding part of it; docs/tracking.md); blob: centroid",
              choices=("sphere", "blob")),
    ParamSpec("window", "bool", True,
              "search each blob in a window about its last box (only the window converted to "
              "HSV), the full image when lost; false: always the full image"),
    ParamSpec("opencv_threads", "int", 1,
              "threads OpenCV may use in this node (cv2.setNumThreads); 0: OpenCV's default, one "
              "per core. With the other nodes on 2 cores, a pool per process competes with them: "
              "docs/bench.md", range=Range.ge(0)),
    ParamSpec("robust", "bool", False,
              "stereo tracking for cluttered scenes (core.stereo_tracking): every blob of the colour a "
              "candidate, shape and size tests, the two eyes' rows must agree, two plausible candidates "
              "=> lost with the reason 'ambiguous'; false: the largest blob of each image (a white "
              "world only)"),
    ParamSpec("row_tolerance", "double", stereo_tracking.StereoTrackerConfig.row_tolerance,
              "robust: largest difference of one point's rows in the two images", unit="px",
              range=POSITIVE),
    ParamSpec("epipolar_rows", "bool", False,
              "robust: row_tolerance holds for the right point's distance from the left point's "
              "epipolar line (the cameras of the joint state at each image and their CameraInfo K "
              "and D, as target_reach_margin takes them) instead of the rows' difference, which "
              "the two pans make up to 10 px for one point at 640 px (docs/tracking.md); without a "
              "usable joint state or CameraInfo the rows' difference, and /diagnostics counts the "
              "frame (frames_without_epipolar_rows)"),
    ParamSpec("min_separation", "double", stereo_tracking.StereoTrackerConfig.min_separation,
              "robust: candidates closer than this are one; a rival farther than this from the "
              "tracked one and as near its last position makes the feature ambiguous", unit="px",
              range=POSITIVE),
    ParamSpec("ring_beads", "int", stereo_tracking.StereoTrackerConfig.ring_beads,
              "robust: the ring target's bead count; its bead fit takes that count only (a bead "
              "that clutter pulls can make another count fit, its centre pixels off); 0: the count "
              "that fits best", range=Range.ge(0)),
    ParamSpec("ring_outline", "bool", stereo_tracking.StereoTrackerConfig.ring_outline,
              "robust: a ring whose beads merged (blur, JPEG) may be found by its outline, in both "
              "images: the image of its centre from the ellipses of its band's outer and inner "
              f"edges, reported with confidence {stereo_tracking.OUTLINE_CONFIDENCE:g} and the detail "
              f"'{stereo_tracking.OUTLINE_DETAIL}' (more than a millimetre off in 3-D in the median, "
              "docs/tracking.md); false: such a ring is lost"),
    ParamSpec("max_conic_gap", "double", stereo_tracking.StereoTrackerConfig.max_conic_gap,
              "robust, ring_outline: an outline's two edge ellipses are taken as concentric "
              "circles when the eigen-gap of inv(C_outer) C_inner is at most this (0: exactly "
              "concentric; two unrelated ellipses give ~0.3 and more)", range=POSITIVE),
    ParamSpec("bead_contrast", "double", stereo_tracking.StereoTrackerConfig.bead_contrast,
              "robust: a group of the target's colour that gives no ring is searched again on its "
              "pixels whose smoothed chroma is at least this fraction of the largest about them "
              "(blur and MJPEG's halved chroma fill the gaps between beads with their hue, not "
              "with their strength); a ring found so must keep "
              f"{stereo_tracking.CONTRAST_MIN_SHARE:g} of ring_beads in its fit; 0: off", range=Range.closed(0.0, 1.0)),
    ParamSpec("target_hold", "bool", stereo_tracking.StereoTrackerConfig.target_hold,
              "robust, target_max_jump > 0: a target hidden in one image (the leg in front of it "
              "there) keeps its last confident point in that image while the other image finds it "
              f"within {stereo_tracking.TARGET_HOLD_RADIUS:g} px (at 320 px width) of its own and the "
              "camera angles have not changed since it was seen (the target does not move); detail "
              f"'{stereo_tracking.HOLD_DETAIL} in the ... image'; false: lost"),
    ParamSpec("coarse_tip", "bool", stereo_tracking.StereoTrackerConfig.coarse_tip,
              "robust, tip_prior_radius > 0: a tip marker mostly hidden (the shank in front of it) "
              "whose visible contour still spans "
              f"{math.degrees(stereo_tracking.COARSE_MIN_ARC):.0f} deg of a circle of the prior's size, "
              "or one touching another blob of its colour (a decoy ball behind it), is found coarse, "
              f"with confidence {stereo_tracking.COARSE_CONFIDENCE:g} and the detail "
              f"'{stereo_tracking.COARSE_DETAIL}' or '{stereo_tracking.MERGED_DETAIL}': the servo "
              "moves on it and never ends a run converged on it; false: such a marker is lost"),
    ParamSpec("tip_predict", "bool", stereo_tracking.StereoTrackerConfig.tip_predict,
              "robust, tip_prior_radius > 0: a tip marker found in one image only (the shank or the "
              "ring's beads in front of it in the other) is predicted in the hidden image at its prior "
              "plus its offset from the prior when both images last found it (a point inside that "
              "image: hidden there, not out of its view), within "
              f"{stereo_tracking.PREDICT_FRAMES} frames of that and while the seen image's find is off "
              f"its prior as then within {stereo_tracking.PREDICT_TOLERANCE:g} px (at 320 px width); "
              f"confidence {stereo_tracking.COARSE_CONFIDENCE:g}, detail "
              f"'{stereo_tracking.PREDICTED_DETAIL} ... image': the servo moves on it and never ends a "
              "run converged on it; false: such a marker is lost"),
    ParamSpec("pieced_rings", "bool", stereo_tracking.StereoTrackerConfig.pieced_rings,
              "robust, ring_beads > 0: a target ring cut in parts by something in front of it (the "
              "shank across its beads) is found from its parts' beads together, at least "
              f"{stereo_tracking.PIECED_MIN_BEADS} on one ring (detail '{stereo_tracking.PIECED_DETAIL}'), "
              "and two rings in one group of their colour (the target's across a decoy's) are both "
              f"candidates, the one hidden in part from {tracking.RING_MIN_BEADS} beads, "
              f"with fewer than {stereo_tracking.PIECED_MIN_BEADS} with confidence "
              f"{stereo_tracking.COARSE_CONFIDENCE:g} and the detail '{stereo_tracking.RING_PART_DETAIL}'; "
              "false: such rings are lost"),
    ParamSpec("target_average", "int", stereo_tracking.StereoTrackerConfig.target_average,
              "robust: the target's image points are the mean of its last this many confident finds "
              "seen from the frame's camera angles (the target is still: frame-to-frame flips of its "
              "ring fit do not reach the servo); a find farther than target_average_radius from the "
              "mean in either image starts it afresh; 1: each find's own points", range=Range.ge(1)),
    ParamSpec("target_average_radius", "double", stereo_tracking.StereoTrackerConfig.target_average_radius,
              "robust, target_average > 1: a confident target find this far from the mean of the "
              "last ones (in either image) starts the mean afresh (the target moved)", unit="px",
              range=POSITIVE),
    *[ParamSpec(f"{feature}_roi", "int_array", (0, 0, 0, 0),
                f"robust: (x, y, width, height) where the {feature} is searched while it is not "
                "tracked (start-up on a cluttered scene); width or height 0: the whole image",
                unit="px", length=4, range=NON_NEGATIVE) for feature in ("tip", "target")],
    ParamSpec("debug_image", "bool", False,
              "publish ~/debug_image: left | right side by side (rgb8) with the tracked points, the "
              "windows, the confidences and the reason for a loss"),
    ParamSpec("tip_prior_radius", "double", 0.0,
              "robust: the tip marker is searched within this distance of where the joint angles "
              "(joint_states at or just before the image) and the URDF put it in each image (through "
              "its CameraInfo K and D); candidates farther away are not the marker. Without a usable "
              "joint state or CameraInfo there is no prior and tip_detail says why. 0: no prior",
              unit="px", range=NON_NEGATIVE),
    ParamSpec("tip_prior_max_age", "double", 0.1,
              "robust, tip_prior_radius or target_reach_margin > 0: a joint state taken longer than "
              "this before the image gives no prior (nor a reach check)", unit="s", range=POSITIVE),
    ParamSpec("target_max_jump", "double", stereo_tracking.StereoTrackerConfig.target_max_jump,
              "robust: once the target was found with confidence 1, a find farther than this from its "
              "last confident position in either image is not taken (lost, with the distance) until "
              "~/reset_tracking is called; the cameras' moves (joint_states and the URDF) move that "
              "position with them. 0: off", unit="px", range=NON_NEGATIVE),
    ParamSpec("target_reach_margin", "double", 0.0,
              "robust: a target must be a point the leg can reach: a stereo pair of target candidates "
              "whose point, triangulated with the cameras of the joint state at each image and their "
              "CameraInfo K and D, is farther than this from the tip positions the URDF's joint limits "
              "allow (core.reach, some 8 mm of grid error on hoap1) is not the target; without a "
              "usable joint state or CameraInfo the target is lost, target_detail says why. 0: off",
              unit="m", range=NON_NEGATIVE),
    ParamSpec("robot", "string", DEFAULT_ROBOT,
              "URDF preset or .urdf path: the leg and the cameras of tip_prior_radius's prior, of "
              "target_max_jump's camera moves, of target_reach_margin's reach and of epipolar_rows "
              "(read only when one is on)", not_empty=True),
], checks=[Check(("tip_hsv_low", "tip_hsv_high"), _hsv_pair),
           Check(("target_hsv_low", "target_hsv_high"), _hsv_pair)])


def stereo_tracker_config(values) -> stereo_tracking.StereoTrackerConfig:
    """The robust tracker's thresholds from blob_tracker's parameter values: the
    StereoTrackerConfig fields that the schema names (min_area, row_tolerance, ...)."""
    return BLOB_TRACKER.build(stereo_tracking.StereoTrackerConfig, values)


def _input_age_specs(then: str) -> list[ParamSpec]:
    """max_input_age and future_tolerance of a node that takes features and joint_states;
    `then`: what happens to an input older than max_input_age."""
    return [ParamSpec("max_input_age", "double", 1.0,
                      f"features and joint_states stamped longer ago than this (on this node's clock) {then}",
                      unit="s", range=POSITIVE),
            ParamSpec("future_tolerance", "double", 0.1,
                      "stamps up to this far ahead of this node's clock are taken", unit="s",
                      range=NON_NEGATIVE)]


BINOCULAR_SPACE = Schema("binocular_space", [
    ParamSpec("robot", "string", DEFAULT_ROBOT,
              "URDF preset or .urdf path: which way the camera joints turn the eyes (eq. 1's "
              "angles from joint positions)", not_empty=True),
    *_input_age_specs("are refused; the servo's own stale limit is tighter"),
    ParamSpec("exact_arctan", "bool", False,
              "true: eq. 2 with arctan(X/f); false: the paper's small-angle X/f"),
    ParamSpec("camera_angle_bias", "double_array", (0.0, 0.0, 0.0),
              "calibration error injected on (alpha_L, alpha_R, alpha_D) as read (settable at "
              "runtime: a new run of an experiment)", unit="rad", length=len(CAMERA_JOINTS),
              dynamic=True),
    ParamSpec("camera_joints", "string_array", CAMERA_JOINTS,
              "joint_states names of the left pan, right pan and common tilt joints",
              length=len(CAMERA_JOINTS), not_empty=True),
])

# The servo's parameters are ServoParams' fields: their defaults stay in the core (which runs
# without ROS: lvs simulate, the bench, the core tests), the schema adds what ROS needs.
def _servo_range(name: str) -> Range:
    """A servo parameter's range as core.control.SERVO_BOUNDS states it (the one statement)."""
    return Range(*SERVO_BOUNDS[name])


SERVO = specs_from_dataclass(
    ServoParams,
    gain=dict(description="lambda: u = -lambda R (V - V_d); see docs/control.md for its choice",
              unit="1/s", range=_servo_range("gain")),
    max_velocity=dict(description="saturation of the j0, j1, j2 velocity commands (the vector is "
                                  "scaled as a whole)", unit="rad/s", range=_servo_range("max_velocity")),
    converge_threshold=dict(description="CONVERGED when |V - V_d| stays under this for "
                                        "converge_hold", unit="rad", range=_servo_range("converge_threshold")),
    converge_hold=dict(description="how long, in input (image stamp) time, |V - V_d| stays under "
                                   "converge_threshold before CONVERGED; a late frame holds the "
                                   "leg without restarting it", unit="s", range=_servo_range("converge_hold")),
    stale_frames=dict(description="a binocular state or joint state older than this many camera "
                                  "periods (the period as the image stamps show it) halts the servo",
                      unit="camera periods", range=_servo_range("stale_frames")),
    j3_margin=dict(description="a measured j3 this far outside the table's range uses its end; "
                               "further out halts (HALTED_LIMIT)", unit="rad", range=_servo_range("j3_margin")),
    adaptive=dict(name="adaptive_gain",
                  description="true: lambda(|V - V_d|) of ViSP's vpAdaptiveGain instead of gain"),
    gain_at_zero=dict(description="adaptive: l0, lambda at zero error", unit="1/s", range=_servo_range("gain_at_zero")),
    gain_at_infinity=dict(description="adaptive: linf, lambda for a large error", unit="1/s",
                          range=_servo_range("gain_at_infinity")),
    slope_at_zero=dict(description="adaptive: |dlambda/dx| at x = |V - V_d| = 0", unit="1/(s rad)",
                       range=_servo_range("slope_at_zero")),
    j3_control=dict(description="command j3 too: a secondary task moves it toward j3_goal (also "
                                "set by the topic lvs/j3_goal) at most j3_max_velocity, in the same "
                                "command message as j0..j2; false: j3 is not commanded"),
    j3_goal=dict(description="j3_control: the j3 posture the secondary task moves toward (clipped "
                             "to the table's j3 range)", unit="rad", range=_servo_range("j3_goal")),
    j3_max_velocity=dict(description="j3_control: the largest j3 velocity the task commands; at most "
                                     "the URDF's velocity limit of the redundant joint", unit="rad/s",
                         range=_servo_range("j3_max_velocity")),
    feed_forward=dict(description="j3_control: add (R'(j3) V + C'(j3)) dj3/dt to the j0..j2 command, "
                                  "holding the tip still while j3 moves; false: the plain law"),
    progress_frames=dict(description="HALTED_NO_PROGRESS when, over this many frames of running, the "
                                     "error never falls below progress_ratio x its value at their "
                                     "start, or the saturated command reverses oscillation_reversals "
                                     "times; 0: no such rule", unit="frames", range=_servo_range("progress_frames")),
    progress_ratio=dict(description="the fraction of its value progress_frames ago the error must "
                                    "fall below", range=_servo_range("progress_ratio")),
    oscillation_reversals=dict(description="saturated commands reversing direction this many times "
                                           "within progress_frames halt the servo (HALTED_NO_PROGRESS)",
                               range=_servo_range("oscillation_reversals")),
    min_converge_confidence=dict(description="CONVERGED only while the tracker's confidence in the tip "
                                             "and in the target (BinocularState) is at least this; "
                                             "below it the servo keeps servoing, RUNNING with the "
                                             "reason ('not converged: target confidence 0.50 ...'); "
                                             "0: any found feature may converge",
                                 range=_servo_range("min_converge_confidence")),
)


def _adaptive_gain_decreases(gain_at_zero, gain_at_infinity):
    # core.control.adaptive_gain with l0 < linf grows without bound and turns negative for
    # large errors (span * exp(+...) with span < 0)
    if gain_at_zero < gain_at_infinity:
        raise ValueError("need gain_at_zero >= gain_at_infinity (the adaptive gain grows as the "
                         "error shrinks; the other way round it turns negative for large errors)")


LVS_CONTROLLER = Schema("lvs_controller", [
    ParamSpec("robot", "string", DEFAULT_ROBOT,
              "URDF preset the table was fitted on (its sha256 must match the table's)",
              not_empty=True),
    ParamSpec("table", "string", "", "R(j3) table YAML; empty: <share>/config/<robot>_lvs_table.yaml"),
    *SERVO,
    ParamSpec("start_paused", "bool", False,
              "start with zero commands (WAITING) until ~/pause is called with data: false"),
    ParamSpec("watchdog_rate_hz", "double", 30.0,
              "rate at which a halt is published when inputs stop coming", unit="Hz", range=POSITIVE),
    ParamSpec("joints", "string_array", LEG_JOINTS,
              "names of j0, j1, j2 in commands and joint_states", length=len(LEG_JOINTS),
              not_empty=True),
    ParamSpec("redundant_joint", "string", REDUNDANT_JOINT, "name of j3 in joint_states",
              not_empty=True),
], checks=[Check(("gain_at_zero", "gain_at_infinity"), _adaptive_gain_decreases)])

HOAP1_BRIDGE = Schema("hoap1_bridge", [
    ParamSpec("backend", "string", "pybullet",
              "pybullet: the URDF robot in physics; ros2_control: a real robot's forward command "
              "controller; each backend's own parameters are under its name (pybullet.*, "
              "ros2_control.*)", choices=("pybullet", "ros2_control")),
    ParamSpec("robot", "string", DEFAULT_ROBOT, "URDF preset or .urdf path: joint names and limits",
              not_empty=True),
    ParamSpec("command_source", "string", "lvs_controller",
              "the one node whose leg commands (lvs/joint_velocity_command) are executed; another "
              "writer, or a second one, holds the leg with a named reason while it lasts. 'any': "
              "every writer's commands are executed (a teleop tool; UNSAFE: anyone on the domain "
              "then drives the leg)", not_empty=True),
    ParamSpec("gaze_command_source", "string", "active_gaze",
              "the one node whose camera commands (lvs/gaze_command) are executed, as "
              "command_source; 'any': every writer's (UNSAFE)", not_empty=True),
    ParamSpec("command_future_tolerance", "double", 0.1,
              "a command stamped further than this ahead of the bridge's clock is refused "
              "(counted, on /diagnostics): a stamp from the future would stand for every later "
              "command", unit="s", range=NON_NEGATIVE),
    ParamSpec("command_timeout", "double", 0.09,
              "zero velocity when no command came for this long (lockstep: since the image the "
              "last command answers)", unit="s", range=POSITIVE),
    ParamSpec("publish_rate_hz", "double", 100.0,
              "joint_states rate (pybullet with pybullet.clock realtime, and ros2_control)", unit="Hz",
              range=POSITIVE),
    ParamSpec("joint_limit_margin", "double", DEFAULT_MARGIN,
              "every command is cut so that no joint comes closer than this to a URDF position "
              "limit (as MoveIt Servo's joint_limit_margin)", unit="rad", range=NON_NEGATIVE),
    ParamSpec("limit_deceleration", "double", DEFAULT_DECELERATION,
              "the braking the guard counts on near a limit (PyBullet's force-limited motors "
              "cannot stop in one step)", unit="rad/s^2", range=POSITIVE),
    ParamSpec("pybullet.clock", "string", "lockstep",
              "lockstep (simulated time on /clock; the physics advances one camera period once "
              "the command answering an earlier frame came) | realtime (wall clock)",
              choices=("lockstep", "realtime")),
    ParamSpec("pybullet.frame_rate_hz", "double", 30.0, "lockstep: camera frames per simulated second",
              unit="Hz", range=POSITIVE),
    ParamSpec("pybullet.lockstep_delay_frames", "int", 1,
              "lockstep: the step after frame n uses the command answering frame n - d",
              unit="frames", range=Range.ge(0)),
    ParamSpec("pybullet.lockstep_jitter_frames", "int", 0,
              "lockstep: the command answering frame k comes into effect 0..J frames after frame "
              "k + d (uniform, seeded): a loop delay that jitters", unit="frames",
              range=Range.ge(0)),
    ParamSpec("pybullet.lockstep_jitter_seed", "int", 0, "lockstep: seed of the jitter draws"),
    ParamSpec("pybullet.lockstep_await_gaze", "bool", False,
              "lockstep: each frame also waits for the camera command (lvs/gaze_command) answering "
              "frame n - d: set when the active_gaze node runs, so that a gaze run repeats"),
    ParamSpec("pybullet.lockstep_timeout", "double", 1.0,
              "lockstep: wall time a frame waits for its command before it is stepped as a "
              "missed frame (holding the last command)", unit="s", range=POSITIVE),
    ParamSpec("pybullet.real_time_factor", "double", 1.0,
              "lockstep: at most this many simulated seconds per wall second; 0: as fast as the "
              "graph answers", range=NON_NEGATIVE),
    # the simulation advances whole physics steps, at most physics_rate_hz of them per timer
    # call: below 1 Hz it would never step
    ParamSpec("pybullet.physics_rate_hz", "double", 240.0, "integration rate", unit="Hz",
              range=Range.ge(1.0)),
    ParamSpec("pybullet.start_positions", "double_array", (0.0, 0.6, 1.4, 0.0),
              "start angles of j0, j1, j2, j3 (read again by ~/reset)", unit="rad",
              length=LEG_AND_J3, dynamic=True),
    ParamSpec("pybullet.gravity", "double", 0.0,
              "gravity along z; 0: the servos compensate it, as HOAP-1's position servos do at "
              "this scale", unit="m/s^2"),
    ParamSpec("pybullet.fixate_point", "double_array", (0.0, 0.0, 0.0),
              "base_link point the cameras fixate at start (read again by ~/reset); all zero: the "
              "tip at start_positions", unit="m", length=3, dynamic=True),
    ParamSpec("pybullet.neck_positions", "double_array", (0.0, 0.0),
              "neck pan, tilt (read again by ~/reset)", unit="rad", length=len(NECK_JOINTS),
              dynamic=True),
    ParamSpec("pybullet.joint_offsets", "double_array", (0.0, 0.0, 0.0, 0.0),
              "calibration error added to the reported j0, j1, j2, j3 (read again by ~/reset)",
              unit="rad", length=LEG_AND_J3, dynamic=True),
    ParamSpec("ros2_control.controller", "string", "leg_velocity_controller",
              "forward command controller name", not_empty=True),
    ParamSpec("ros2_control.joint_name_map", "string_array", (*LEG_JOINTS, REDUNDANT_JOINT),
              "the robot's names of j0, j1, j2, j3", length=LEG_AND_J3, not_empty=True),
    ParamSpec("ros2_control.robot_joint_states", "string", "robot/joint_states",
              "the robot's joint_states topic", not_empty=True),
    ParamSpec("ros2_control.gaze_controller", "string", "",
              "forward command controller of the camera joints (active gaze: lvs/gaze_command); "
              "empty: the cameras are not commanded"),
    ParamSpec("ros2_control.gaze_joint_name_map", "string_array", CAMERA_JOINTS,
              "the robot's names of the left pan, right pan and tilt camera joints",
              length=len(CAMERA_JOINTS), not_empty=True),
])

ACTIVE_GAZE = Schema("active_gaze", [
    ParamSpec("robot", "string", DEFAULT_ROBOT,
              "URDF preset or .urdf path: the camera joints' limits and which way the tilt turns",
              not_empty=True),
    ParamSpec("active", "bool", True,
              "drive the cameras; false: zero camera commands (still one per frame, so the "
              "lockstep simulation keeps its pace): the cameras hold still (settable at runtime)",
              dynamic=True),
    *specs_from_dataclass(
        GazeParams,
        gain=dict(description="d(alpha)/dt = gain (alpha* - alpha), alpha* the camera angles "
                              "fixating the midpoint of tip and target (core/gaze.py)", unit="1/s",
                  range=POSITIVE, dynamic=True),
        max_velocity=dict(description="largest camera joint velocity commanded (the vector scaled "
                                      "as a whole); the bridge also cuts at the URDF's limits",
                          unit="rad/s", range=POSITIVE, dynamic=True),
        deadband=dict(description="no camera motion while every camera angle is this close to its "
                                  "goal", unit="rad", range=NON_NEGATIVE, dynamic=True)),
    *_input_age_specs("get a zero camera command"),
    ParamSpec("camera_joints", "string_array", CAMERA_JOINTS,
              "joint_states and command names of the left pan, right pan and common tilt joints",
              length=len(CAMERA_JOINTS), not_empty=True),
])

SCHEMAS = {s.node: s for s in (STEREO_CAMERA, BLOB_TRACKER, BINOCULAR_SPACE, LVS_CONTROLLER, HOAP1_BRIDGE,
                               ACTIVE_GAZE)}
