# lvs_controller: u = -lambda R(j3) (V - V_d), eq. 6 and 10 of the paper.
lvs_controller:
  ros__parameters:
    # URDF preset the table was fitted on (its sha256 must match the table's urdf_sha256)
    robot: hoap1  #: string, not empty; read at start
    # R(j3) table; empty: <share>/config/<robot>_lvs_table.yaml
    table: ""  #: string; read at start
    # lambda [1/s]: u [rad/s] = -lambda R (V - V_d) [rad]. The loop closes once per camera
    # frame T (33 ms at 30 Hz) with about one frame of delay, so each mode of the error obeys
    # e[k+1] = e[k] - lambda T mu e[k-1], mu an eigenvalue of R dV/dj (0.32..1.74 over the
    # hoap1 region). Well damped needs lambda T mu <= 0.25: lambda <= 4.3 1/s (docs/control.md).
    gain: 4.0  #: double, > 0 [1/s], finite; read at start
    # saturation of the j0, j1, j2 velocity commands [rad/s]; the vector is scaled as a whole.
    # Half the URDF's 3 rad/s: at 1.0 the approach was rate-limited in 719 of 732 graph sweep
    # runs and the far pairs at j3 = 45-60 deg ended past 3 s (docs/control.md)
    max_velocity: [1.5, 1.5, 1.5]  #: double_array, 3 elements, each > 0 [rad/s], each finite; read at start
    # CONVERGED once |V - V_d| [rad] stays below this for converge_hold [s]
    converge_threshold: 0.003  #: double, > 0 [rad], finite; read at start
    # [s] of input (image stamp) time; a late frame holds the leg without restarting it
    converge_hold: 0.3  #: double, >= 0 [s], finite; read at start
    # a binocular state or joint state older than this many camera periods (the period as the
    # image stamps show it) halts the servo (zero command) until a fresh one comes: 8 frames
    # = 0.27 s at 30 Hz, past the image-to-command latency of a busy 2-core machine
    stale_frames: 8.0  #: double, >= 1 [camera periods], finite; read at start
    # true: lambda(x) = (l0 - linf) exp(-slope x / (l0 - linf)) + linf with x = |V - V_d|
    # [rad] (ViSP's vpAdaptiveGain) instead of the constant gain; docs/control.md measures it
    adaptive_gain: false  #: bool; read at start
    # adaptive: l0, lambda at zero error [1/s]. 6, not 8: near the target a higher gain
    # amplifies the tracker's sub-pixel jitter into a ring that keeps the error from holding
    # under 0.5 px (docs/control.md, "Choosing the adaptive gain")
    gain_at_zero: 6.0  #: double, > 0 [1/s], finite; read at start
    # adaptive: linf, lambda for a large error [1/s]
    gain_at_infinity: 5.0  #: double, > 0 [1/s], finite; read at start
    # adaptive: slope, |dlambda/dx| at x = 0 [1/(s rad)]
    slope_at_zero: 100.0  #: double, >= 0 [1/(s rad)], finite; read at start
    # a measured j3 up to this far [rad] outside the table's range uses the table's end value
    # (0.2 rad = 11.5 deg: a j3 encoder off by 10 deg at the table's edge, j3 = 0, still
    # servos, as the paper's robustness to joint-angle errors asks); further out the servo
    # halts (HALTED_LIMIT): the table says nothing there. The in-process model applies the
    # same rule (core.baselines.lvs_command)
    j3_margin: 0.2  #: double, >= 0 [rad], finite; read at start
    # true: lvs_controller commands j3 too: dj3/dt = -gain (j3 - j3_goal), at
    # most j3_max_velocity, sent with j0..j2 in lvs/joint_velocity_command; false: j3 is not
    # commanded (the paper's servo, j3 held by the bridge)
    j3_control: false  #: bool; read at start
    # j3_control: the posture [rad] j3 moves toward, clipped to the table's j3 range; the
    # topic lvs/j3_goal (std_msgs/Float64, rad) sets it at runtime
    j3_goal: 0.0  #: double, in [-3.14159, 3.14159] [rad], finite; read at start
    # j3_control: largest j3 velocity [rad/s] commanded, at most the URDF's velocity limit of
    # j3_hip_rotation (the node refuses more)
    j3_max_velocity: 0.5  #: double, > 0 [rad/s], finite; read at start
    # j3_control: add the feed-forward (R'(j3) V + C'(j3)) dj3/dt (derivatives of the table's
    # interpolation) to the j0..j2 command so the tip holds still while j3 moves
    feed_forward: true  #: bool; read at start
    # a servo that makes no progress stops (HALTED_NO_PROGRESS, latched until a new target or
    # ~/pause): over progress_frames frames of running (90 = 3 s at 30 Hz) the error must
    # fall below progress_ratio x its value at their start, and the command saturated at
    # max_velocity must not reverse direction oscillation_reversals times in them (a table
    # whose R does not fit the robot). progress_frames 0: no such rule
    progress_frames: 90  #: int, >= 0 [frames]; read at start
    progress_ratio: 0.95  #: double, in (0, 1], finite; read at start
    oscillation_reversals: 4  #: int, >= 1; read at start
    # CONVERGED only on features the tracker is sure of: with the tip's or the target's
    # confidence (BinocularState, the smaller of the two images') below this, an error under
    # converge_threshold does not start the hold; the servo keeps servoing and says why in
    # ServoStatus.detail ("not converged: target confidence 0.50 (below 1): coarse: ring
    # outline"). A ring found by its outlines is 3.5-11 mm off in 3-D (docs/tracking.md)
    min_converge_confidence: 1.0  #: double, in [0, 1], finite; read at start
    # start with zero commands (state WAITING) until the service ~/pause (std_srvs/SetBool)
    # is called with data: false; data: true pauses again
    start_paused: false  #: bool; read at start
    # rate [Hz] at which a halt is published while inputs are missing
    watchdog_rate_hz: 30.0  #: double, > 0 [Hz], finite; read at start
    # names of j0, j1, j2 in the commands and in joint_states
    joints: [j0_hip_yaw, j1_hip_pitch, j2_knee_pitch]  #: string_array, 3 elements, each not empty; read at start
    # name of j3 in joint_states: R(j3) is read at its measured angle
    redundant_joint: j3_hip_rotation  #: string, not empty; read at start
