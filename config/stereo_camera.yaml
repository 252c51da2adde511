# stereo_camera: left/right images (rgb8) and CameraInfo on stereo/{left,right}/..., both
# images and both infos of a frame with one header.stamp (the render time; opencv, and
# pybullet.capture_skew: each eye's own capture time).
# The parameters only one backend reads are under its name (pybullet.*, opencv.*).
stereo_camera:
  ros__parameters:
    # pybullet: render the URDF robot posed by joint_states, and the red target;
    # opencv: two cv2.VideoCapture devices or video files
    backend: pybullet  #: string, one of 'pybullet', 'opencv'; read at start
    # URDF preset (urdf/<name>.urdf) or a path to a .urdf file (pybullet renders it)
    robot: hoap1  #: string, not empty; read at start
    # frame rate [Hz] (opencv; pybullet when pybullet.trigger is timer: the realtime graph)
    rate_hz: 30.0  #: double, > 0 [Hz], finite; read at start
    # image width [px]
    width: 320  #: int, >= 1 [px]; read at start
    # image height [px]
    height: 240  #: int, >= 1 [px]; read at start
    # vertical field of view [rad] of CameraInfo's pinhole (square pixels, principal point at
    # the image centre) and of the rendering. 1.0 rad (57 deg; 70 deg horizontally at 4:3)
    # keeps all of Table 2's region (hoap1: +-29 deg across, +-21 deg up/down) in view when
    # the cameras fixate its centre. A real rig needs its calibrated K instead.
    vertical_fov: 1.0  #: double, in (0, 3.14159) [rad], finite; read at start
    # header.frame_id of the left and right images and CameraInfo (the URDF's optical frames)
    left_frame_id: left_camera_optical_frame  #: string, not empty; read at start
    right_frame_id: right_camera_optical_frame  #: string, not empty; read at start
    # calibration files of the left and right camera (camera_calibration_parsers YAML, as
    # `lvs calibrate` writes them): file:///abs/left.yaml, package://PKG/path/left.yaml or a
    # path. Their CameraInfo (K, D, R, P) is published; image_width x image_height must be
    # width x height. Empty: the pinhole of vertical_fov (with pybullet.distortion as D)
    left_camera_info_url: ""  #: string; read at start
    right_camera_info_url: ""  #: string; read at start
    pybullet:
      # timer (render at rate_hz) | joint_states (one frame per joint_states, stamped with
      # it: the lockstep simulation; config/sim_graph.yaml sets it)
      trigger: timer  #: string, one of 'timer', 'joint_states'; read at start
      # red target centre in base_link [m], settable at runtime
      # (ros2 param set /stereo_camera pybullet.target_xyz "[x, y, z]") and by
      # lvs/target_position (geometry_msgs/PointStamped, frame base_link); all zero: the centre
      # of Table 2's region about the robot's hip (r 0.16 m, phi 105 deg, psi 62.5 deg),
      # computed from the URDF
      target_xyz: [0.0, 0.0, 0.0]  #: double_array [m], 3 elements, each finite; dynamic
      # the red object. ring: red beads about the target point that face the cameras; the tip
      # marker fits in its hole, so near convergence neither hides the other (a sphere at the
      # point would). sphere: a red ball at the point.
      target_shape: ring  #: string, one of 'ring', 'sphere'; read at start
      # ring or sphere radius [m]; 0: twice (ring) or once (sphere) the tip marker's radius
      target_radius: 0.0  #: double, >= 0 [m], finite; read at start
      # the scene besides the robot and the target (docs/scenes.md); these defaults are the
      # white world, the results in docs/ were measured with.
      # photo on a wall behind the workspace: an image file (anything OpenCV reads) or
      # skimage:NAME (a photo scikit-image ships: skimage:astronaut, coffee, chelsea, rocket);
      # empty: none
      background: ""  #: string; read at start
      # the wall's distance [m] from the eyes' midpoint along their mean optical axis at the
      # fixation of Table 2's region centre; it faces the cameras there and fills both views
      background_distance: 0.8  #: double, in [0.05, 5] [m], finite; read at start
      # texture of a horizontal floor below all the leg can reach (image file or
      # skimage:NAME); empty: none
      floor: ""  #: string; read at start
      # decoys: none | default (a yellow ball of the tip marker's size, a red bead ring and a
      # red patch of the target's, in both views, outside Table 2's region) | a YAML file or an
      # inline YAML list of {shape: sphere|ring|box|patch, rgba, size [m], xyz [m] base_link,
      # motion: {axis, amplitude [m], period [s]}}; settable at runtime (replaces the decoys)
      distractors: none  #: string, not empty; dynamic
      light:
        # direction towards the light in base_link; all zero: from behind each camera
        direction: [0.0, 0.0, 0.0]  #: double_array, 3 elements, each finite; read at start
        # light colour (r, g, b), 0..1
        color: [1.0, 1.0, 1.0]  #: double_array, 3 elements, each in [0, 1], each finite; read at start
        # ambient coefficient (high: the marker and the target keep saturated colours)
        ambient: 0.65  #: double, in [0, 2], finite; read at start
        # diffuse coefficient
        diffuse: 0.35  #: double, in [0, 2], finite; read at start
        # specular coefficient
        specular: 0.0  #: double, in [0, 2], finite; read at start
        # slow sinusoid over sim time: [direction turn about base_link z [rad], intensity
        # [fraction], period [s]]; all zero: none
        drift: [0.0, 0.0, 0.0]  #: double_array, 3 elements, elements in [0, 3.14159], [0, 1], >= 0, each finite; read at start
      # what a real camera adds to each image, per eye: none | realistic (docs/scenes.md) | a
      # YAML file of camera_effects.EffectsConfig fields
      camera_effects: none  #: string, not empty; read at start
      # seed of the camera effects (the same seed and stamps: the same images)
      camera_effects_seed: 0  #: int, >= 0; read at start
      # the simulated lenses' plumb_bob distortion k1, k2, p1, p2, k3 (OpenCV's order): 5 values
      # for both eyes or 10 (left then right); the image is rendered through a wider pinhole and
      # warped once per frame (cv2.remap). All zero: ideal pinholes
      distortion: [0.0, 0.0, 0.0, 0.0, 0.0]  #: double_array, at least 1 element, each finite; read at start
      # CameraInfo's D is the distortion above (a calibrated camera); false: D = 0 (an
      # uncalibrated user whose points are not undistorted)
      report_distortion: true  #: bool; read at start
      # [s] the right eye takes its frame this long after the left (and is stamped so), the
      # robot posed by the joint_states extrapolated at their velocities; 0: one stamp per pair
      capture_skew: 0.0  #: double, in [0, 1] [s], finite; read at start
    opencv:
      # a device index ("0") or a video file path per camera
      left_device: "0"  #: string, not empty; read at start
      right_device: "1"  #: string, not empty; read at start
      # restart video files at their end; false: stop publishing there
      loop_video: true  #: bool; read at start
