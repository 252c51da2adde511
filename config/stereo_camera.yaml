# stereo_camera: left/right images (rgb8) and CameraInfo on stereo/{left,right}/..., both
# images and both infos of a frame with one header.stamp (the render or capture time).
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
    opencv:
      # a device index ("0") or a video file path per camera
      left_device: "0"  #: string, not empty; read at start
      right_device: "1"  #: string, not empty; read at start
      # restart video files at their end; false: stop publishing there
      loop_video: true  #: bool; read at start
