# binocular_space: eq. 1-2 of the paper, image points -> binocular visual space V.
binocular_space:
  ros__parameters:
    # URDF preset (urdf/<name>.urdf) or .urdf path: which way each camera joint turns its eye,
    # for eq. 1's alpha_L, alpha_R, alpha_D (alpha_D positive upward) from joint positions
    robot: hoap1
    # features and joint_states stamped longer ago than this [s] (on this node's clock) are
    # refused; the servo's own stale limit (lvs_controller stale_frames) is tighter
    max_input_age: 1.0
    # stamps up to this far [s] ahead of this node's clock are taken (the simulated /clock
    # and the data travel on separate topics)
    future_tolerance: 0.1
    # false: the paper's small-angle form X/f; true: arctan(X/f)
    exact_arctan: false
    # calibration error injected on the camera angles (alpha_L, alpha_R, alpha_D) as read [rad];
    # zero for normal use, non-zero to test the paper's robustness claim
    camera_angle_bias: [0.0, 0.0, 0.0]
    # joint_states names of the left pan, right pan and common tilt joints
    camera_joints: [left_camera_pan, right_camera_pan, camera_tilt]
