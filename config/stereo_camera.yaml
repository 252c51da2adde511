# stereo_camera: left/right images (rgb8) and CameraInfo on stereo/{left,right}/..., both
# images and both infos of a frame with one header.stamp (the render time; opencv, and
# pybullet.capture_skew: each eye's own capture time).
# The parameters only one backend reads are under its name (pybullet.*, opencv.*).
stereo_camera:
  ros__parameters:
    # pybullet: render the URDF robot posed by joint_states, and the red target;
    # opencv: two cv2.VideoCapture devices or video files
    backend: pybullet
    # URDF preset (urdf/<name>.urdf) or a path to a .urdf file (pybullet renders it)
    robot: hoap1
    # frame rate [Hz] (opencv; pybullet when pybullet.trigger is timer: the realtime graph)
    rate_hz: 30.0
    # image width [px]
    width: 320
    # image height [px]
    height: 240
    # vertical field of view [rad] of CameraInfo's pinhole (square pixels, principal point at
    # the image centre) and of the rendering. 1.0 rad (57 deg; 70 deg horizontally at 4:3)
    # keeps all of Table 2's region (hoap1: +-29 deg across, +-21 deg up/down) in view when
    # the cameras fixate its centre. A real rig needs its calibrated K instead.
    vertical_fov: 1.0
    # header.frame_id of the left and right images and CameraInfo (the URDF's optical frames)
    left_frame_id: left_camera_optical_frame
    right_frame_id: right_camera_optical_frame
    # calibration files of the left and right camera (camera_calibration_parsers YAML, as
    # `lvs calibrate` writes them): file:///abs/left.yaml, package://PKG/path/left.yaml or a
    # path. Their CameraInfo (K, D, R, P) is published; image_width x image_height must be
    # width x height. Empty: the pinhole of vertical_fov (with pybullet.distortion as D)
    left_camera_info_url: ""
    right_camera_info_url: ""
    pybullet:
      # timer (render at rate_hz) | joint_states (one frame per joint_states, stamped with
      # it: the lockstep simulation; config/sim_graph.yaml sets it)
      trigger: timer
      # red target centre in base_link [m], settable at runtime
      # (ros2 param set /stereo_camera pybullet.target_xyz "[x, y, z]") and by
      # lvs/target_position (geometry_msgs/PointStamped, frame base_link); all zero: the centre
      # of Table 2's region about the robot's hip (r 0.16 m, phi 105 deg, psi 62.5 deg),
      # computed from the URDF
      target_xyz: [0.0, 0.0, 0.0]
      # the red object. ring: red beads about the target point that face the cameras; the tip
      # marker fits in its hole, so near convergence neither hides the other (a sphere at the
      # point would). sphere: a red ball at the point.
      target_shape: ring
      # ring or sphere radius [m]; 0: twice (ring) or once (sphere) the tip marker's radius
      target_radius: 0.0
      # the simulated lenses' plumb_bob distortion k1, k2, p1, p2, k3 (OpenCV's order): 5 values
      # for both eyes or 10 (left then right); the image is rendered through a wider pinhole and
      # warped once per frame (cv2.remap). All zero: ideal pinholes
      distortion: [0.0, 0.0, 0.0, 0.0, 0.0]
      # CameraInfo's D is the distortion above (a calibrated camera); false: D = 0 (an
      # uncalibrated user whose points are not undistorted)
      report_distortion: true
      # [s] the right eye takes its frame this long after the left (and is stamped so), the
      # robot posed by the joint_states extrapolated at their velocities; 0: one stamp per pair
      capture_skew: 0.0
    opencv:
      # a device index ("0") or a video file path per camera
      left_device: "0"
      right_device: "1"
      # restart video files at their end; false: stop publishing there
      loop_video: true
