# active_gaze: camera joint velocities that fixate the midpoint of the tip
# and the target (core/gaze.py), one lvs/gaze_command per feature message. Not in the default
# graph: `lvs launch sim --gaze` and `lvs demo --gaze` add it (and hoap1_bridge's
# pybullet.lockstep_await_gaze).
active_gaze:
  ros__parameters:
    # URDF preset (urdf/<name>.urdf) or .urdf path: the camera joints' limits, and which way the
    # tilt joint turns the eyes
    robot: hoap1
    # drive the cameras; false: zero camera commands, still one per frame (settable at runtime)
    active: true
    # d(alpha)/dt = gain (alpha* - alpha) [1/s]: alpha* fixates the midpoint of tip and target
    gain: 4.0
    # the largest camera joint velocity commanded [rad/s]; hoap1_bridge still cuts at the URDF's limits
    max_velocity: 1.0
    # no camera motion while every camera angle is this close to its goal [rad]
    deadband: 0.002
    # features and joint_states stamped longer ago than this [s] get a zero camera command
    max_input_age: 1.0
    # stamps up to this far [s] ahead of this node's clock are taken
    future_tolerance: 0.1
    # joint_states and command names of the left pan, right pan and common tilt joints
    camera_joints: [left_camera_pan, right_camera_pan, camera_tilt]
