# binocular_space: eq. 1-2 of the paper, image points -> binocular visual space V.
binocular_space:
  ros__parameters:
    # URDF preset (urdf/<name>.urdf) or .urdf path: which way each camera joint turns its eye,
    # for eq. 1's alpha_L, alpha_R, alpha_D (alpha_D positive upward) from joint positions
    robot: hoap1  #: string, not empty; read at start
    # features and joint_states stamped longer ago than this [s] (on this node's clock) are
    # refused; the servo's own stale limit (lvs_controller stale_frames) is tighter
    max_input_age: 1.0  #: double, > 0 [s], finite; read at start
    # stamps up to this far [s] ahead of this node's clock are taken (the simulated /clock
    # and the data travel on separate topics)
    future_tolerance: 0.1  #: double, >= 0 [s], finite; read at start
    # false: the paper's small-angle form X/f; true: arctan(X/f)
    exact_arctan: false  #: bool; read at start
    # calibration error injected on the camera angles (alpha_L, alpha_R, alpha_D) as read [rad];
    # zero for normal use, non-zero to test the paper's robustness claim
    camera_angle_bias: [0.0, 0.0, 0.0]  #: double_array [rad], 3 elements, each finite; dynamic
    # joint_states names of the left pan, right pan and common tilt joints
    camera_joints: [left_camera_pan, right_camera_pan, camera_tilt]  #: string_array, 3 elements, each not empty; read at start
