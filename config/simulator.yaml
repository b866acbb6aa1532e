# simulator: a kinematic stand-in for a TurtleBot3-sized base.
#   ros2 run diff_drive_tracking simulator --ros-args --params-file config/simulator.yaml
# Generated from the schema (diff_drive_tracking/core/parameters) by `ddt parameters --write`:
# edit the schema, not this file; a test holds the two equal.
/**/simulator:   # any namespace (-r __ns:=/robot1); a bare name applies only at the root
  ros__parameters:
    # Scenario file or name; when set, robot, initial state, rates, duration, disturbances, noise
    #   and seed come from it (the parameters below that say "without a scenario" are then
    #   ignored). (read-only)
    scenario: ''
    # Initial x [m] (without a scenario). (read-only)
    initial_x: 1.0   # the start of the default circle (default 0.0)
    # Initial y [m] (without a scenario). (read-only)
    initial_y: 0.0
    # Initial heading [rad] (without a scenario). (read-only)
    initial_theta: 1.5707963267948966   # along the default circle (default 0.0)
    # Initial linear speed [m/s] (without a scenario). (read-only)
    initial_speed: 0.0
    # Wheel radius r [m] (without a scenario). (range (0, 10]; read-only)
    wheel_radius: 0.033
    # Track width L [m] (without a scenario). (range (0, 10]; read-only)
    track_width: 0.16
    # Wheel speed limit [rad/s] (without a scenario). (range (0, 1e+06]; read-only)
    max_wheel_speed: 6.67   # a TurtleBot3 Burger wheel, 0.22 m/s at the rim (default 1000.0)
    # Odometry noise on x and y [m] (without a scenario). (range [0, 10]; read-only)
    position_noise_std: 0.001   # odometry noise like a real base (default 0.0)
    # Odometry noise on heading [rad] (without a scenario). (range [0, 10]; read-only)
    heading_noise_std: 0.002   # odometry noise like a real base (default 0.0)
    # Noise generator seed (without a scenario). (range [0, 2.14748e+09]; read-only)
    seed: 1   # a fixed noise sequence (default 0)
    # Integration steps per second [Hz] (without a scenario); an integer multiple of odom_rate.
    #   (range [0.1, 100000]; read-only)
    physics_rate: 200.0
    # Odometry messages per second [Hz] (with a scenario: its control_rate). (range [0.1, 10000];
    #   read-only)
    odom_rate: 50.0
    # Lockstep: stop after this long [s], 0 for never (without a scenario). (range [0, 1e+07];
    #   read-only)
    duration: 0.0
    # Own the clock and step only when the controller answers. (read-only)
    lockstep: false
    # Lockstep: the first /clock value [s] (ROS time 0 means "no clock yet"). (range (0, 1e+09];
    #   read-only)
    clock_start: 1.0
    # Lockstep: publish the first step only once odom has this many subscribers (the controller,
    #   plus any recorder or listener that must not miss the start). (range [1, 1000]; read-only)
    lockstep_subscribers: 1
    # Lockstep: publish the first step only once /clock has this many subscribers (every node on
    #   sim time: by default the trajectory publisher and the controller), so none of them misses
    #   the first time. (range [0, 1000]; read-only)
    lockstep_clock_subscribers: 2
    # Lockstep: also wait until each node named here (a recorder started by hand: [recorder]; or
    #   /ns/name) has subscribed to odom; with subscribe_last [odom] it then hears every topic from
    #   the first step, and need not be counted in the two numbers above. (read-only)
    # lockstep_wait_for: []   # give a list of strings, or leave it out
    # Real time: start (time, odometry, everything published) only once each node named here has
    #   subscribed to odom: a recorder with subscribe_last [odom] then holds the run from its first
    #   message. (read-only)
    # start_wait_for: []   # give a list of strings, or leave it out
    # Lockstep: once the subscribers are there, wait this long [s, wall time] before the first
    #   step, so that their other subscriptions match too. (range [0, 60]; read-only)
    lockstep_settle: 0.5
    # Lockstep: re-send an unanswered step after this long [s, wall time]. (range (0, 60])
    resend_period: 0.5
    # Lockstep: take an unanswered step with zero velocity after this long [s, wall time]. (range
    #   (0, 600])
    lockstep_timeout: 5.0
    # Lockstep: once this many steps in a row went unanswered, the run has stalled (the controller
    #   is gone or answers another topic): say so and end with status 1 instead of stepping on; 0
    #   to step on for ever. (range [0, 1e+06])
    lockstep_max_timeouts: 3
    # Real time: the disturbance schedule starts this long [s] after the first clock reading; give
    #   it the start_delay of the trajectory publisher so both count time from the same instant.
    #   (range [0, 3600]; read-only)
    start_delay: 0.0
    # Real time: a command older than this [s] stops the robot. (range (0, 60])
    cmd_timeout: 0.5
    # Subscribe to geometry_msgs/TwistStamped instead of Twist (required in lockstep). (read-only)
    cmd_vel_stamped: false
    # Odometry frame (REP 105). (read-only)
    frame_id: odom
    # Body frame (REP 105). (read-only)
    child_frame_id: base_link
    # Real over nominal wheel radius (slip, wear; without a scenario): the base moves this much
    #   faster than its encoders say. (range [0.5, 2]; read-only)
    wheel_radius_scale: 1.0
    # Real over nominal track width (without a scenario). (range [0.5, 2]; read-only)
    track_width_scale: 1.0
    # First-order lag of each wheel [s] (without a scenario). (range [0, 10]; read-only)
    actuator_time_constant: 0.0
    # Command dead time [s] (without a scenario). (range [0, 10]; read-only)
    actuator_dead_time: 0.0
    # Wheel acceleration limit [rad/s^2], 0 for none (without a scenario). (range [0, 1e+06]; read-
    #   only)
    max_wheel_acceleration: 0.0
    # Odometry pose: truth (plus noise) or encoders (dead-reckoned; without a scenario). (one of
    #   truth, encoders; read-only)
    odometry_pose: truth
    # Odometry twist: truth (plus noise) or encoders (without a scenario). (one of truth, encoders;
    #   read-only)
    odometry_twist: truth
    # Encoder ticks per wheel turn, 0 for exact (without a scenario). (range [0, 1e+07]; read-only)
    encoder_resolution: 0
    # Odometry delivered this long after it was sampled [s] (without a scenario). (range [0, 1];
    #   read-only)
    odometry_latency: 0.0
    # The base clock minus the controller clock [s]; stamps carry it (without a scenario; lockstep:
    #   <= 0). (range [-10, 10]; read-only)
    clock_offset: 0.0
    # Rate of the localization pose [Hz], 0 for none (without a scenario). (range [0, 1000]; read-
    #   only)
    localization_rate: 0.0
    # Latency of the localization pose [s] (without a scenario). (range [0, 5]; read-only)
    localization_latency: 0.0
    # Localization noise on x and y [m] (without a scenario). (range [0, 10]; read-only)
    localization_position_std: 0.0
    # Localization noise on heading [rad] (without a scenario). (range [0, 3.14159]; read-only)
    localization_heading_std: 0.0
    # What moves the base: kinematic (the unicycle with its lag, scale and noise: the paper's
    #   model) or mujoco (a body with mass on tyres, wheel servos with a torque limit). (without a
    #   scenario) (one of kinematic, mujoco; read-only)
    physics.engine: kinematic
    # mujoco: the base, burger (TurtleBot3 Burger class, about 1 kg), heavy (20 kg, a caster at the
    #   back; give it its wheel radius and track) or the path of an MJCF file (.xml). (without a
    #   scenario) (read-only)
    physics.model: burger
    # mujoco: the chassis mass without the wheels [kg]; 0: the model's. (without a scenario) (range
    #   [0, 1000]; read-only)
    physics.mass: 0.0
    # mujoco: the chassis's centre of mass moved forward [m] from the model's. (without a scenario)
    #   (range [-1, 1]; read-only)
    physics.com_x: 0.0
    # mujoco: the chassis's centre of mass moved left [m] from the model's. (without a scenario)
    #   (range [-1, 1]; read-only)
    physics.com_y: 0.0
    # mujoco: an extra mass [kg] at (payload_x, payload_y). (without a scenario) (range [0, 1000];
    #   read-only)
    physics.payload: 0.0
    # mujoco: the payload ahead of the axle [m]. (without a scenario) (range [-1, 1]; read-only)
    physics.payload_x: 0.0
    # mujoco: the payload left of the centre [m]. (without a scenario) (range [-1, 1]; read-only)
    physics.payload_y: 0.0
    # mujoco: sliding friction of tyre on floor. (without a scenario) (range (0, 5]; read-only)
    physics.friction: 0.9
    # mujoco: the rolling caster's drag per speed [N s/m]. (without a scenario) (range [0, 1000];
    #   read-only)
    physics.caster_drag: 1.0
    # mujoco: each wheel servo's torque limit [N m]; 0: the model's. (without a scenario) (range
    #   [0, 1000]; read-only)
    physics.torque_limit: 0.0
    # mujoco: the wheel servos' proportional gain [N m s/rad]; 0: the model's. (without a scenario)
    #   (range [0, 10000]; read-only)
    physics.servo_gain: 0.0
    # mujoco: the wheel servos' integral time [s]; 0: the model's. (without a scenario) (range [0,
    #   100]; read-only)
    physics.servo_integral_time: 0.0
    # mujoco: the floor's slope [rad]. (without a scenario) (range [0, 0.5]; read-only)
    physics.slope: 0.0
    # mujoco: the downhill direction in the odom frame [rad]. (without a scenario) (range
    #   [-3.14159, 3.14159]; read-only)
    physics.slope_heading: 0.0
    # mujoco: the true left wheel radius [m]; 0: the nominal one (times a model_uncertainty scale).
    #   (without a scenario) (range [0, 10]; read-only)
    physics.wheel_radius_left: 0.0
    # mujoco: the true right wheel radius [m]; 0: the nominal one. (without a scenario) (range [0,
    #   10]; read-only)
    physics.wheel_radius_right: 0.0
    # mujoco: the true track [m]; 0: the nominal one. (without a scenario) (range [0, 10]; read-
    #   only)
    physics.track_width: 0.0
    # mujoco, an MJCF file: the left wheel's hinge (driven by a velocity actuator). (without a
    #   scenario) (read-only)
    physics.left_joint: left_wheel_joint
    # mujoco, an MJCF file: the right wheel's hinge. (without a scenario) (read-only)
    physics.right_joint: right_wheel_joint
    # mujoco, an MJCF file: the body with the free joint. (without a scenario) (read-only)
    physics.chassis: chassis
    # Host one base per namespace listed (robot1/odom, robot1/cmd_vel, ...), stepping together in
    #   lockstep under one /clock; empty: one base on the node's own topics. (read-only)
    # robots: []   # give a list of strings, or leave it out
    # With robots: one scenario per robot, in order; empty: every robot runs scenario. The
    #   scenarios must share a control_rate (one clock). (read-only)
    # robot_scenarios: []   # give a list of strings, or leave it out
