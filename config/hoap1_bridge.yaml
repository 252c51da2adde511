# hoap1_bridge: joint velocity commands -> robot, with the URDF's joint limits and a command
# timeout; publishes joint_states for every joint.
# The parameters only one backend reads are under its name (pybullet.*, ros2_control.*).
hoap1_bridge:
  ros__parameters:
    # pybullet: the URDF robot in physics; ros2_control: a real robot's forward command controller
    backend: pybullet  #: string, one of 'pybullet', 'ros2_control'; read at start
    # URDF preset (urdf/<name>.urdf) or a path to a .urdf file: joint names and limits
    robot: hoap1  #: string, not empty; read at start
    # zero velocity once no command came for this long [s] (as MoveIt Servo; lockstep: since the
    # image the last command answers). 0.09: the leg is still within 0.1 s of the last good
    # image, the physics step (1/240 s) included
    command_timeout: 0.09  #: double, > 0 [s], finite; read at start
    # the one node whose leg commands (lvs/joint_velocity_command) are executed. A writer that
    # is not it, or a second writer (a second lvs_controller), or a second publisher of
    # joint_states (a second hoap1_bridge) holds the leg (zero commands) with a named reason on
    # /diagnostics while it lasts. 'any': every writer's commands are executed, for a teleop
    # tool. UNSAFE: anyone on the ROS domain then drives the leg
    command_source: lvs_controller  #: string, not empty; read at start
    # the same for the camera commands (lvs/gaze_command) of active gaze; 'any' is UNSAFE
    gaze_command_source: active_gaze  #: string, not empty; read at start
    # a command stamped more than this [s] ahead of the bridge's clock is refused (counted and
    # on /diagnostics); 0.1: the controller's own tolerance for its inputs
    command_future_tolerance: 0.1  #: double, >= 0 [s], finite; read at start
    # every command is cut so that no joint comes closer than this [rad] to a URDF position
    # limit (MoveIt Servo's joint_limit_margin); commands are also scaled to the URDF's
    # velocity limits, whatever the controller sends
    joint_limit_margin: 0.02  #: double, >= 0 [rad], finite; read at start
    # the braking [rad/s^2] the guard counts on near a limit (PyBullet's force-limited
    # motors cannot stop a fast joint in one physics step)
    limit_deceleration: 20.0  #: double, > 0 [rad/s^2], finite; read at start
    # pybullet with clock realtime, and ros2_control: joint_states rate [Hz]
    publish_rate_hz: 100.0  #: double, > 0 [Hz], finite; read at start
    pybullet:
      # lockstep (the bridge owns simulated time and publishes /clock; the physics advances
      # one camera period once the command answering an earlier frame came, so a run does not
      # depend on how busy the machine is) | realtime (physics follows the wall clock)
      clock: lockstep  #: string, one of 'lockstep', 'realtime'; read at start
      # lockstep: camera frames per simulated second (the simulated camera renders one frame
      # per joint_states; `lvs demo --rate` sets both)
      frame_rate_hz: 30.0  #: double, > 0 [Hz], finite; read at start
      # lockstep: the step after frame n uses the command answering frame n - d (1: a command
      # acts one frame after its image, as in the in-process model and docs/control.md)
      lockstep_delay_frames: 1  #: int, >= 0 [frames]; read at start
      # lockstep: the command answering frame k comes into effect 0..lockstep_jitter_frames
      # frames after frame k + d (uniform, seeded by lockstep_jitter_seed): a jittering loop delay
      lockstep_jitter_frames: 0  #: int, >= 0 [frames]; read at start
      lockstep_jitter_seed: 0  #: int; read at start
      # lockstep: each frame also waits for the camera command (lvs/gaze_command) answering
      # frame n - d; `lvs launch sim --gaze` and `lvs demo --gaze` set it with the active_gaze node
      lockstep_await_gaze: false  #: bool; read at start
      # lockstep: wall time [s] a frame waits for its command; then it is stepped as missed
      lockstep_timeout: 1.0  #: double, > 0 [s], finite; read at start
      # lockstep: at most this many simulated seconds per wall second (1: real time, for
      # watching; 0: as fast as the graph answers, as lvs demo and lvs sweep --graph run)
      real_time_factor: 1.0  #: double, >= 0, finite; read at start
      # integration rate [Hz] (8 steps per frame at 30 Hz in lockstep)
      physics_rate_hz: 240.0  #: double, >= 1 [Hz], finite; read at start
      # gravity along z [m/s^2]; 0: the joint servos compensate it
      gravity: 0.0  #: double [m/s^2], finite; read at start
      # start angles of j0, j1, j2, j3 [rad] (read again by ~/reset)
      start_positions: [0.0, 0.6, 1.4, 0.0]  #: double_array [rad], 4 elements, each finite; dynamic
      # base_link point [m] the cameras fixate at start; all zero: the tip at start_positions
      fixate_point: [0.0, 0.0, 0.0]  #: double_array [m], 3 elements, each finite; dynamic
      # neck pan and tilt [rad], held still (read again by ~/reset)
      neck_positions: [0.0, 0.0]  #: double_array [rad], 2 elements, each finite; dynamic
      # calibration error added to the reported j0, j1, j2, j3 [rad] (robustness experiments)
      joint_offsets: [0.0, 0.0, 0.0, 0.0]  #: double_array [rad], 4 elements, each finite; dynamic
    ros2_control:
      # the forward command controller (std_msgs/Float64MultiArray on <controller>/commands)
      controller: leg_velocity_controller  #: string, not empty; read at start
      # the robot's own names of j0, j1, j2, j3, in the controller's order
      joint_name_map: [j0_hip_yaw, j1_hip_pitch, j2_knee_pitch, j3_hip_rotation]  #: string_array, 4 elements, each not empty; read at start
      # the robot's joint_states topic (republished under our names on joint_states)
      robot_joint_states: robot/joint_states  #: string, not empty; read at start
      # the camera joints' forward command controller (active gaze, lvs/gaze_command); empty:
      # the cameras are not commanded (gaze commands are refused, said once)
      gaze_controller: ""  #: string; read at start
      # the robot's own names of the left pan, right pan and tilt camera joints
      gaze_joint_name_map: [left_camera_pan, right_camera_pan, camera_tilt]  #: string_array, 3 elements, each not empty; read at start
