# blob_tracker: stereo images -> lvs/features (lvs_interfaces/StereoFeatures), the centroids of
# the yellow tip marker and the red target in both images. Left and right images are paired
# by their nearest header.stamps within max_pair_skew.
blob_tracker:
  ros__parameters:
    # OpenCV 8-bit HSV: h 0..179 (degrees / 2), s and v 0..255, bounds inclusive.
    # Tip marker, URDF yellow (1.0, 0.9, 0.0): h = 27. The robot's grey, white and dark
    # materials have s <= 51 and its blue h = 115; PyBullet's background is white (s = 0).
    tip_hsv_low: [20, 150, 100]  #: int_array, 3 elements, elements in [0, 179], [0, 255], [0, 255]; dynamic
    tip_hsv_high: [35, 255, 255]  #: int_array, 3 elements, elements in [0, 179], [0, 255], [0, 255]; dynamic
    # Target, red (1, 0, 0): h = 0. A lower h above the upper h wraps through 0: the range is
    # h 170..179 together with h 0..10.
    target_hsv_low: [170, 150, 80]  #: int_array, 3 elements, elements in [0, 179], [0, 255], [0, 255]; dynamic
    target_hsv_high: [10, 255, 255]  #: int_array, 3 elements, elements in [0, 179], [0, 255], [0, 255]; dynamic
    # smallest blob taken as found [px^2] (a float)
    min_area: 6.0  #: double, >= 0 [px^2], finite; dynamic
    # frames per side kept waiting for their stereo partner (same stamp)
    max_unmatched: 4  #: int, >= 1; read at start
    # [s] left and right images pair by their nearest stamps at most this far apart
    # (message_filters' ApproximateTime); 0: exact stamps only, as the simulation gives them.
    # Two free-running cameras: about half their frame period (0.016 at 30 Hz); with
    # stereo_camera's pybullet.capture_skew, at least that skew
    max_pair_skew: 0.0  #: double, in [0, 1] [s], finite; read at start
    # [px] an image of more pixels is refused before it is read (its CameraInfo's size is
    # checked too): the largest stream the project runs, 1280x960 (lvs bench's growth section)
    max_image_pixels: 1228800  #: int, >= 1 [px]; read at start
    # how the target's image point is found. ring: the image of a ring's centre: from the
    # centres of its whole beads (a homography of the bead circle, exact under perspective;
    # beads the leg hides drop out), else the centre of the ellipse fitted to all
    # target-coloured pixels (a continuous ring); blob: the centroid of the largest
    # target-coloured blob (a ball or a patch on a real target). docs/tracking.md
    target_model: ring  #: string, one of 'ring', 'blob'; read at start
    # how the tip marker's image point is found. sphere: where the leg hides part of the
    # marker, the centre of the circle through the free part of its contour (the centroid of
    # the visible part moves away from the hidden part: 4-6 mm at the end of a demo run);
    # the sub-pixel centroid when it is whole; blob: always the centroid. docs/tracking.md
    tip_model: sphere  #: string, one of 'sphere', 'blob'; read at start
    # search each blob in a window about its last box (only the window is converted to HSV);
    # the full image when it was lost, touches the window's edge or changed area by over 2x.
    # Same image points as the full search (core.tracking.WindowTracker); false: full image
    window: true  #: bool; read at start
    # threads OpenCV may use here (cv2.setNumThreads); 0: one per core (OpenCV's default).
    # One: on a 2-core machine shared with the graph's other nodes a pool only competes.
    opencv_threads: 1  #: int, >= 0; read at start
    # robust: stereo tracking for cluttered scenes (docs/tracking.md): every blob of the colour
    # is a candidate; a sphere must be solid, round and of a plausible size, a ring must hold
    # its beads' homography; one point's rows in the two images must agree; two plausible
    # candidates make the feature lost ("ambiguous"), never guessed. false: the largest blob
    # of each image (enough for a white world; the default, so that existing results hold)
    robust: false  #: bool; read at start
    # robust: largest difference of one point's rows in the two images [px] (a float)
    row_tolerance: 4.0  #: double, > 0 [px], finite; read at start
    # robust: row_tolerance along the epipolar lines of the URDF's cameras at each image's
    # joint state (joint_states and CameraInfo), not the rows' difference, which the two pans
    # make up to 10 px for one point at 640 px. Without a usable joint state the rows'
    # difference, counted on /diagnostics (frames_without_epipolar_rows)
    epipolar_rows: false  #: bool; read at start
    # robust: candidates closer than this [px] are one; a rival farther than this from the
    # tracked point and about as near its last position makes it ambiguous (a float)
    min_separation: 20.0  #: double, > 0 [px], finite; read at start
    # robust: the ring target's bead count (the simulation's ring has 16); the bead fit takes
    # that count only. 0: the count that fits best (clutter can make a wrong one fit)
    ring_beads: 16  #: int, >= 0; read at start
    # robust: a ring whose beads merged (blur, JPEG) may be found by its outline in both
    # images, the image of its centre from its band's two edge ellipses, reported coarse
    # (confidence 0.5): over a millimetre off in 3-D in the median (docs/tracking.md)
    ring_outline: false  #: bool; read at start
    # robust, ring_outline: the largest eigen-gap of the two edge ellipses (0: concentric)
    max_conic_gap: 0.2  #: double, > 0, finite; read at start
    # robust: a group of the target's colour that gives no ring is searched again on its
    # pixels of at least this fraction of the largest smoothed chroma about them (beads that
    # blur and MJPEG joined part again); such a ring keeps 10 of its 16 beads in its fit. 0: off
    bead_contrast: 0.0  #: double, in [0, 1], finite; read at start
    # robust, target_max_jump > 0: a target hidden in one image keeps its last confident point
    # there while the other image finds it where it was and the cameras have not moved
    target_hold: false  #: bool; read at start
    # robust, tip_prior_radius > 0: a tip marker mostly hidden by the shank, its visible contour
    # still 90 deg of a circle of the prior's size, or one touching another blob of its colour,
    # is found coarse (confidence 0.5): the servo moves on it and never ends a run converged on
    # it. false: such a marker is lost
    coarse_tip: false  #: bool; read at start
    # robust, tip_prior_radius > 0: a tip marker found in one image only is predicted in the
    # other at its prior plus its offset from the prior when both last found it (within 30
    # frames, the seen image's offset unchanged within 2 px at 320 px width, the point inside
    # the other image), confidence 0.5:
    # the servo moves on it and never ends a run converged on it. false: such a marker is lost
    tip_predict: false  #: bool; read at start
    # robust, ring_beads > 0: a target ring the shank cuts in parts is found from its parts'
    # beads together (10 of its 16 on one ring), and two rings in one group of their colour
    # are both candidates (the one hidden in part coarse, confidence 0.5, below 10 beads).
    # false: lost
    pieced_rings: false  #: bool; read at start
    # robust: the target's points are the mean of its last N confident finds from the same
    # camera angles (a still target: its ring fit's flips between frames do not reach the
    # servo); a find farther than target_average_radius from the mean starts it afresh. 1: off
    target_average: 1  #: int, >= 1; read at start
    target_average_radius: 1.0  #: double, > 0 [px], finite; read at start
    # robust: (x, y, width, height) [px] where each feature is searched while it is not
    # tracked, for start-up on a cluttered scene; width or height 0: the whole image
    tip_roi: [0, 0, 0, 0]  #: int_array, 4 elements, each >= 0 [px]; read at start
    # the same for the target
    target_roi: [0, 0, 0, 0]  #: int_array, 4 elements, each >= 0 [px]; read at start
    # publish ~/debug_image (rgb8, left | right): tracked points, windows, confidences, reasons
    debug_image: false  #: bool; read at start
    # robust: search the tip marker only within this distance [px] of where the joint angles
    # (joint_states at or just before the image) and the URDF put it in each image, through
    # each eye's CameraInfo K and D (core.tip_prior): a decoy ball farther away is not the
    # marker. Without a usable joint state or CameraInfo: no prior, tip_detail says why. 0: off
    tip_prior_radius: 0.0  #: double, >= 0 [px], finite; read at start
    # a joint state taken longer than this [s] before the image gives no prior (nor a reach
    # check: target_reach_margin)
    tip_prior_max_age: 0.1  #: double, > 0 [s], finite; read at start
    # robust: the target does not jump. Once found with confidence 1, a find farther than
    # this [px] from its last confident position in either image (a decoy ring found from
    # scratch while the true one is lost) is not taken: lost, with the distance, until
    # ~/reset_tracking (std_srvs/Trigger) is called (a target moved on purpose). When the
    # cameras move (active gaze) that position moves with them (joint_states and the URDF).
    # 0: off
    target_max_jump: 0.0  #: double, >= 0 [px], finite; read at start
    # robust: a target must be a point the leg can reach. A stereo pair of target candidates
    # whose point, triangulated with the cameras of the joint state at each image (the same
    # as the prior's, at most tip_prior_max_age old) and their CameraInfo K and D, lies
    # farther than this [m] from every tip position within the URDF's joint limits
    # (core.reach: a 5 deg joint grid, some 8 mm of error on hoap1) is not the target: lost,
    # "a ring at (x, y, z) m, d m beyond the leg's reach". Without a usable joint state or
    # CameraInfo the target is lost, target_detail says why. 0.02-0.03 keeps the sweep's
    # targets near the reach's edge (docs/sweep.md). 0: off
    target_reach_margin: 0.0  #: double, >= 0 [m], finite; read at start
    # URDF preset or .urdf path of the prior's leg and cameras, of target_max_jump's camera
    # moves and of target_reach_margin's reach (read only when one of them is > 0)
    robot: hoap1  #: string, not empty; read at start
