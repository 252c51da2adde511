# The simulated LVS graph (lvs launch sim, launch/sim.launch.py): one process per node, each
# with its parameter file from this directory. Data flow:
#   hoap1_bridge --joint_states--> stereo_camera --stereo/{left,right}/image_raw--> blob_tracker
#   --lvs/features--> binocular_space --lvs/binocular--> lvs_controller
#   --lvs/joint_velocity_command--> hoap1_bridge
# The simulated cameras render the robot where it truly is (lvs/sim/joint_states), not where
# its encoders say it is (joint_states, which carry hoap1_bridge's joint_offsets).
#
# Simulated time: hoap1_bridge owns the clock (/clock) and advances the physics in lockstep
# with the frames (its `pybullet.clock: lockstep`); every other node runs with use_sim_time, and the
# camera renders one frame per joint_states of the bridge.
#
# When a node dies, the launcher (lvs launch and sim.launch.py alike) stops the whole graph
# and exits non-zero, unless that node's entry says
#     respawn: true          # start it again (as launch_ros's Node(respawn=True))
#     respawn_delay: 1.0     # [s] after it died (default 0)
# A respawned node starts afresh from its parameter file (runtime parameter changes are lost;
# the controller starts paused if its start_paused says so). No entry below sets it: a death
# is a defect to see, not to hide (docs/reliability.md).
#
# An entry's `parameters:` (and the `realtime:` overrides) reach the node after its parameter
# file, as `-p` overrides. A backend's parameter goes by its dotted ROS name
# (pybullet.trigger); a nested mapping (pybullet: {trigger: ...}) means the same, both
# launchers flatten it.
nodes:
  - executable: hoap1_bridge
    params: hoap1_bridge.yaml
  - executable: stereo_camera
    params: stereo_camera.yaml
    parameters: {use_sim_time: true, pybullet.trigger: joint_states}
    remappings:
      joint_states: lvs/sim/joint_states
  - executable: blob_tracker
    params: blob_tracker.yaml
    parameters: {use_sim_time: true}
  - executable: binocular_space
    params: binocular_space.yaml
    parameters: {use_sim_time: true}
  - executable: lvs_controller
    params: lvs_controller.yaml
    parameters: {use_sim_time: true}
# `lvs launch sim --realtime` (ros2 launch lvs_ros sim.launch.py realtime:=true): the physics
# follows the wall clock, every node its system clock, and the camera renders at its rate_hz.
realtime:
  active_gaze: {use_sim_time: false}
  hoap1_bridge: {pybullet.clock: realtime}
  stereo_camera: {use_sim_time: false, pybullet.trigger: timer}
  blob_tracker: {use_sim_time: false}
  binocular_space: {use_sim_time: false}
  lvs_controller: {use_sim_time: false}
# A dressed scene (stereo_camera's pybullet.background, .distractors or .camera_effects set:
# `lvs launch sim --background ...`, any of lvs demo's, sweep's or bench's scene options;
# ros2 launch lvs_ros sim.launch.py background:=...): the cameras at 640 x 480, as a USB
# webcam's (at 320 x 240 the effects' noise and JPEG leave the points' disparity some 0.5 px
# off, millimetres in depth: docs/sweep.md), blob_tracker's robust stereo tracker
# (docs/tracking.md, "Real scenes"), which reports a feature it is not sure of lost with the
# reason, with the tip prior (its pixel sizes those of 640 px), a target that does not jump and that the leg can reach
# (within 3 cm: the reach grid's 7.5 mm and the decoys 41-82 mm beyond it), and colour ranges about the
# simulation's own marker colours (yellow h 27, red h 0, both fully saturated; a photo holds
# many colours near blob_tracker's default ranges), and a ring group that gives no ring
# searched again on its beads' chroma (the camera effects' blur and JPEG merge the beads in
# the colour mask), and a still target hidden in one eye by the leg held where it was while
# the other eye finds it there, and a tip mostly hidden by the shank found coarse (the servo moves
# on it, never converges on it), and a target ring the shank cuts in parts found from its
# parts' beads, and the still target's points averaged over its last 15 confident finds (half
# a second at 30 Hz; restarted by a find 2 px off), and the two eyes' rows compared along the
# epipolar lines of the cameras at the frame's joint angles, and a tip hidden in one eye
# predicted there from the joint angles and its last offset (coarse). `-p` overrides still win.
real_scene:
  stereo_camera:
    width: 640
    height: 480
  blob_tracker:
    robust: true
    tip_hsv_low: [21, 190, 100]
    tip_hsv_high: [33, 255, 255]
    target_hsv_low: [176, 200, 80]
    target_hsv_high: [4, 255, 255]
    tip_prior_radius: 50.0
    target_max_jump: 60.0
    row_tolerance: 8.0
    epipolar_rows: true
    min_separation: 40.0
    target_reach_margin: 0.03
    bead_contrast: 0.85
    target_hold: true
    coarse_tip: true
    tip_predict: true
    pieced_rings: true
    target_average: 15
    target_average_radius: 2.0
# `lvs launch sim --gaze` (ros2 launch lvs_ros sim.launch.py gaze:=true): active gaze.
# active_gaze answers every feature message with camera joint velocities
# (lvs/gaze_command) that fixate the midpoint of the tip and the target; hoap1_bridge guards
# them and, in lockstep, waits for them too.
gaze:
  nodes:
    - executable: active_gaze
      params: active_gaze.yaml
      parameters: {use_sim_time: true}
  parameters:
    hoap1_bridge: {pybullet.lockstep_await_gaze: true}
