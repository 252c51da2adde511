# active_gaze: camera joint velocities that fixate the midpoint of the tip
# and the target (core/gaze.py), one lvs/gaze_command per feature message. Not in the default
# graph: `lvs launch sim --gaze` and `lvs demo --gaze` add it (and hoap1_bridge's
# pybullet.lockstep_await_gaze).
active_gaze:
  ros__parameters:
    # URDF preset (urdf/<name>.urdf) or .urdf path: the camera joints' limits, and which way the
    # tilt joint turns the eyes
    robot: hoap1  #: string, not empty; read at start
    # drive the cameras; false: zero camera commands, still one per frame (settable at runtime)
    active: true  #: bool; dynamic
    # d(alpha)/dt = gain (alpha* - alpha) [1/s]: alpha* fixates the midpoint of tip and target
    gain: 4.0  #: double, > 0 [1/s], finite; dynamic
    # the largest camera joint velocity commanded [rad/s]; hoap1_bridge still cuts at the URDF's limits
    max_velocity: 1.0  #: double, > 0 [rad/s], finite; dynamic
    # no camera motion while every camera angle is this close to its goal [rad]
    deadband: 0.002  #: double, >= 0 [rad], finite; dynamic
    # features and joint_states stamped longer ago than this [s] get a zero camera command
    max_input_age: 1.0  #: double, > 0 [s], finite; read at start
    # stamps up to this far [s] ahead of this node's clock are taken
    future_tolerance: 0.1  #: double, >= 0 [s], finite; read at start
    # joint_states and command names of the left pan, right pan and common tilt joints
    camera_joints: [left_camera_pan, right_camera_pan, camera_tilt]  #: string_array, 3 elements, each not empty; read at start
