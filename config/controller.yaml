# controller: tracking a timed reference with a real or simulated diff-drive base.
#   ros2 run diff_drive_tracking controller --ros-args --params-file config/controller.yaml
# Generated from the schema (diff_drive_tracking/core/parameters) by `ddt parameters --write`:
# edit the schema, not this file; a test holds the two equal.
/**/controller:   # any namespace (-r __ns:=/robot1); a bare name applies only at the root
  ros__parameters:
    # Which law runs: ff (the paper, feedforward only (eq. 12 without K; cannot correct a
    #   disturbance)); fb (the paper, feedback only); ff_fb (the paper, feedforward plus feedback
    #   (eqs. 9-16)); kanayama (Kanayama et al. 1990, the classic stable tracking law);
    #   pure_pursuit (pure pursuit on the timed reference); mpc (linear time-varying MPC about the
    #   reference (OSQP)); rpp (Nav2's Regulated Pure Pursuit: follows the path and not the clock).
    #   Each law's own parameters are <law>.<name>. (one of ff, fb, ff_fb, kanayama, pure_pursuit,
    #   mpc, rpp)
    law: ff_fb
    # Take K (eq. 13) from the poles (natural_frequency_*, damping_*), from k1..k4 directly, or
    #   from the continuous LQR of each axis (lqr_*). (one of poles, gains, lqr)
    gain_source: poles
    # Closed-loop natural frequency of the x axis [rad/s]; too high amplifies odometry noise and
    #   saturates the base. (range (0, 50])
    natural_frequency_x: 3.77
    # Damping ratio of the x axis; below about 0.5 the error overshoots. (range (0, 10])
    damping_x: 1.02
    # Closed-loop natural frequency of the y axis [rad/s]. (range (0, 50])
    natural_frequency_y: 3.77
    # Damping ratio of the y axis. (range (0, 10])
    damping_y: 1.02
    # Gain on the x position error [1/s^2] (gain_source gains). (range (0, 10000])
    k1: 4.0
    # Gain on the x velocity error [1/s] (gain_source gains). (range (0, 1000])
    k2: 4.0
    # Gain on the y position error [1/s^2] (gain_source gains). (range (0, 10000])
    k3: 4.0
    # Gain on the y velocity error [1/s] (gain_source gains). (range (0, 1000])
    k4: 4.0
    # LQR weight of the x position error [1/m^2] (gain_source lqr): k1 = sqrt(q_position / r).
    #   (range (0, 1e+08])
    lqr_q_position_x: 4.0
    # LQR weight of the x velocity error [s^2/m^2]: k2 = sqrt(q_velocity / r + 2 k1); 0 gives
    #   damping 0.71. (range [0, 1e+08])
    lqr_q_velocity_x: 0.0
    # LQR weight of the x acceleration [s^4/m^2]; larger is gentler. (range (0, 1e+08])
    lqr_r_x: 1.0
    # LQR weight of the y position error [1/m^2]. (range (0, 1e+08])
    lqr_q_position_y: 4.0
    # LQR weight of the y velocity error [s^2/m^2]. (range [0, 1e+08])
    lqr_q_velocity_y: 0.0
    # LQR weight of the y acceleration [s^4/m^2]. (range (0, 1e+08])
    lqr_r_y: 1.0
    # Zero-speed guard of eq. (16) [m/s]: the divisor of omega is never smaller; too small gives
    #   violent turns at standstill. (range (0, 10])
    min_speed: 0.05
    # Commanded speed limit [m/s]; above the base limit the base saturates instead. (range (0, 20])
    max_linear_speed: 0.22   # TurtleBot3 Burger limit (default 1.0)
    # Commanded yaw rate limit [rad/s]. (range (0, 50])
    max_angular_speed: 2.84   # TurtleBot3 Burger limit (default 3.0)
    # Limit of vdot [m/s^2], also the deceleration used to bring the robot to rest. (range (0, 50])
    max_linear_acceleration: 1.0   # gentle on a small base (default 2.0)
    # Control cycles per second [Hz] (timer trigger; also the watchdog rate). (range [0.1, 1000];
    #   read-only)
    control_rate: 50.0
    # timer: one cycle per control period; odometry: one cycle per odometry message (lockstep
    #   simulation). (one of timer, odometry; read-only)
    trigger: timer
    # Odometry or reference older than this [s] stops the robot. (range (0, 60])
    input_timeout: 0.5
    # Publish geometry_msgs/TwistStamped (ros2_control diff_drive_controller on Jazzy) instead of
    #   Twist. (read-only)
    cmd_vel_stamped: false
    # frame_id of stamped commands (REP 105).
    base_frame_id: base_link
    # QoS reliability of the odom and localization subscriptions: best_effort hears reliable and
    #   best-effort (sensor data) publishers alike; reliable hears only reliable ones. (one of
    #   best_effort, reliable; read-only)
    odometry_reliability: best_effort
    # Where the speed in X (eq. 9) comes from: estimate (a filter that makes it agree with the
    #   pose; wheel odometry that slips or has a wrong wheel radius otherwise holds a steady
    #   position error), odometry (the raw twist, the paper) or commanded (the last command). (one
    #   of odometry, estimate, commanded)
    speed_source: estimate
    # Where the pose comes from: odometry, or localization (geometry_msgs/PoseWithCovarianceStamped
    #   on "localization", e.g. AMCL or motion capture, fused with the odometry twist, late poses
    #   at their own stamp). With localization the robot holds still until the first pose. (one of
    #   odometry, localization; read-only)
    pose_source: odometry
    # Predict the state from the odometry stamp to when the new command acts (now plus
    #   actuator_dead_time) with the commands already sent; off, the command answers a state that
    #   is already old.
    latency_compensation: true
    # Command dead time of the base [s] (bus, firmware); the prediction looks this far ahead. Too
    #   large overshoots. (range [0, 1])
    actuator_dead_time: 0.0
    # First-order lag of the base's speed [s], as the prediction models it. (range [0, 2])
    actuator_time_constant: 0.0
    # With latency_compensation: identify the dead time and the lag from the commands sent and the
    #   odometry while tracking, starting from actuator_dead_time and actuator_time_constant and
    #   moving from them at most 50 ms/s and 100 ms/s, within [0, 0.3] s and [0, 0.5] s (the values
    #   in force are on /diagnostics and tracking_error); off, the configured values hold.
    actuator_identification: true
    # Integral time T_i of the integral action on the position error [s] (ki = k1 / T_i); 0
    #   switches it off and a persistent disturbance then leaves a steady error; must exceed 1 / k2
    #   and 1 / k4, or the loop is unstable. (range [0, 10000])
    integral_time: 4.0
    # Bound of the integral term [m/s^2] (anti-windup). (range (0, 50])
    integral_limit: 0.5
    # The integral action integrates only while the position error plus its rate over the loop
    #   frequency is within this [m] (conditional integration); too large and a kick or a late
    #   start winds it up for tens of seconds, too small and a slip larger than it is left to the
    #   speed estimate. (range (0, 100])
    integral_band: 0.02
    # curvature: scale v and omega together so that no limit (wheels included) is passed and the
    #   robot stays on the commanded arc (laws ff, fb, ff_fb: below the floor of eq. (16), where
    #   omega is the turn of the zero-speed guard and no arc, each is clamped alone and only the
    #   wheels scale both); independent: clamp each alone (the paper), which bends the path. (one
    #   of independent, curvature)
    saturation: curvature
    # laws ff, fb, ff_fb: bound of the heading loop at low speed [1/s]: the divisor of eq. (16) is
    #   floored at |U| / turn_gain too, so a robot at rest turns at turn_gain sin(angle to U) at
    #   most, which late localization or a lagging base can follow; 0 leaves only min_speed (the
    #   paper). (range [0, 1000])
    turn_gain: 5.0
    # laws ff, fb, ff_fb: reference: a robot driving the reference backwards (facing away from it)
    #   backs on while it turns to the reference heading, then drives its way; free: either sense,
    #   as eq. (16) allows (the paper). (one of free, reference)
    direction: reference
    # Wheel radius of the base [m], for the wheel limit. (range (0, 10])
    wheel_radius: 0.033
    # Distance between the wheels [m], for the wheel limit. (range (0, 10])
    track_width: 0.16
    # Wheel speed limit of the base [rad/s]; 0 for none. With saturation curvature the command is
    #   scaled to stay within it. (range [0, 10000])
    max_wheel_speed: 6.67   # 0.22 m/s at the rim of a TurtleBot3 Burger wheel (default 0.0)
    # How fast the speed scales may change [1/sqrt(s)]; too small and a changing slip is followed
    #   slowly, too large and noise moves them. (range [0, 10])
    estimator.scale_drift: 0.01
    # Prior spread of the speed scales around 1. (range [0, 10])
    estimator.initial_scale_std: 0.2
    # Pose noise [m] assumed when a message has no covariance. (range [0, 100])
    estimator.pose_std: 0.01
    # Heading noise [rad] assumed when a message has no covariance. (range [0, 10])
    estimator.heading_std: 0.01
    # Twist noise [m/s, rad/s] assumed when a message has no covariance. (range [0, 100])
    estimator.twist_std: 0.01
    # Unmodelled pose wander [m/sqrt(s)]. (range [0, 10])
    estimator.slip_std: 0.002
    # path: follow the nav_msgs/Path on "plan" (stamped poses by their stamps, all-zero stamps
    #   timed from the robot's state, volatile and transient-local publishers alike); stream:
    #   reference/odom plus reference/accel from our trajectory publisher. (one of stream, path;
    #   read-only)
    reference_source: stream
    # Path: the robot at rest within this of the last pose [m] has reached the goal; the final
    #   error is logged either way. (range (0, 100])
    goal_tolerance: 0.05
    # Path: speed limit of the time law for untimed plans [m/s]. (range (0, 20])
    path.max_speed: 0.2
    # Path: tangential acceleration of the time law [m/s^2]. (range (0, 50])
    path.max_acceleration: 0.5
    # Path: v^2 kappa limit of the time law [m/s^2]; too high and curves are taken too fast to
    #   track. (range (0, 50])
    path.max_lateral_acceleration: 0.5
    # Path: v kappa limit of the time law [rad/s]. (range (0, 50])
    path.max_angular_speed: 1.5
    # Path: a new plan mid-run takes over from the old one over this long [s], so the command does
    #   not jump; 0 switches at once. (range [0, 60])
    path.blend_time: 1.0
    # A pose further than this many standard deviations from the prediction resets the pose (a
    #   push, a re-localization). (range [1, 1000])
    estimator.gate: 8.0
    # driven_path and tracking_markers per second [Hz, node clock]; 0 switches both off, else at
    #   least 0.1. (range [0, 100]; read-only)
    visualization_rate: 10.0
    # Poses kept in driven_path; the oldest go first. (range [1, 100000]; read-only)
    driven_path_length: 1000
    # Period of the status on /diagnostics [s, node clock]. (range [0.01, 3600]; read-only)
    diagnostics_period: 1.0
    # pose_source localization: once the robot has travelled this far [m] on odometry alone since
    #   the last pose (localization stopped, or lost), it is stopped until a pose comes. AMCL
    #   publishes only after update_min_d of travel: keep this above it. (range (0, 1e+06])
    estimator.max_dead_reckoning: 1.0
    # Gain on the along-track error [1/s] (v = v_r cos e_th + kx e_x). (range (0, 1000])
    kanayama.kx: 10.0
    # Gain on the cross-track error [1/m^2] (omega = omega_r + v_r (ky e_y + kth sin e_th)). (range
    #   (0, 100000])
    kanayama.ky: 64.0
    # Gain on the heading error [1/m]; 2 sqrt(ky) damps critically. (range (0, 1000])
    kanayama.kth: 16.0
    # The goal point is the reference this far ahead [s]; short oscillates, long cuts corners.
    #   (range (0, 10])
    pure_pursuit.lookahead_time: 0.5
    # Floor of the goal distance [m]; bounds the turn when the goal is on the robot. (range (0,
    #   10])
    pure_pursuit.min_lookahead: 0.05
    # The prediction horizon [s]; longer sees the limits and the curves sooner and costs more per
    #   cycle. (range [0.05, 5])
    mpc.horizon: 1.5
    # The step of the prediction [s]; horizon / step steps (at most 100). (range [0.01, 1])
    mpc.step: 0.1
    # Weight of the position error (along and across) [1/m^2]; higher corrects faster (the default
    #   is tuned as every law is). (range (0, 1e+08])
    mpc.position_weight: 9520.0
    # Weight of the heading error [1/rad^2]. (range [0, 1e+08])
    mpc.heading_weight: 0.945
    # Weight of the speed away from the reference's [s^2/m^2]; higher is gentler. (range (0,
    #   1e+08])
    mpc.speed_weight: 1.0
    # Weight of the yaw rate away from the reference's [s^2/rad^2]. (range (0, 1e+08])
    mpc.yaw_rate_weight: 0.993
    # The speed it drives the path at [m/s] (Nav2 desired_linear_vel); it does not keep the clock.
    #   (range (0, 20])
    rpp.desired_linear_vel: 0.5
    # Lookahead distance without velocity scaling [m]. (range (0, 10])
    rpp.lookahead_dist: 0.6
    # Floor of the velocity-scaled lookahead [m]. (range (0, 10])
    rpp.min_lookahead_dist: 0.3
    # Ceiling of the velocity-scaled lookahead [m]. (range (0, 10])
    rpp.max_lookahead_dist: 0.9
    # The lookahead is the speed times this [s]. (range (0, 10])
    rpp.lookahead_time: 1.5
    # Scale the lookahead with the speed (Nav2's default is off; on is the adaptive lookahead of
    #   its paper).
    rpp.use_velocity_scaled_lookahead_dist: true
    # Yaw rate of a turn on the spot [rad/s]. (range (0, 50])
    rpp.rotate_to_heading_angular_vel: 1.8
    # Turn on the spot towards a path far off the heading, and to the goal yaw at the goal.
    rpp.use_rotate_to_heading: true
    # A carrot further off the heading than this [rad] is turned to on the spot. (range [0,
    #   3.1416])
    rpp.rotate_to_heading_min_angle: 0.785
    # Bound of the yaw acceleration of a turn on the spot [rad/s^2]. (range (0, 100])
    rpp.max_angular_accel: 3.2
    # Slow down on tight curves.
    rpp.use_regulated_linear_velocity_scaling: true
    # Curves tighter than this radius [m] are taken slower. (range (0, 100])
    rpp.regulated_linear_scaling_min_radius: 0.9
    # The curvature regulation slows down to no less than this [m/s]. (range [0, 20])
    rpp.regulated_linear_scaling_min_speed: 0.25
    # With less path left than this [m] the speed scales with the distance to the goal. (range [0,
    #   100])
    rpp.approach_velocity_scaling_dist: 0.6
    # Floor of the approach speed [m/s]. (range [0, 20])
    rpp.min_approach_linear_velocity: 0.05
    # Drive backwards to a carrot behind the robot (needs rpp.use_rotate_to_heading false).
    rpp.allow_reversing: false
    # The goal checker's distance [m] (Nav2's xy_goal_tolerance is 0.25); within it the robot turns
    #   to the goal yaw. (range (0, 100])
    rpp.goal_tolerance: 0.05
    # The goal checker's yaw tolerance [rad]; then the law stops for good. (range (0, 3.1416])
    rpp.yaw_goal_tolerance: 0.25
