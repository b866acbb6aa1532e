# controller: FF+FB tracking for a real or simulated diff-drive base.
#   ros2 run diff_drive_tracking controller --ros-args --params-file config/controller.yaml
# Topics (remap as your robot needs): odom, reference/odom, reference/accel,
# reference/path in; cmd_vel, tracking_error out.
/**/controller:   # any namespace (-r __ns:=/robot1): a bare name would apply only at the root
  ros__parameters:
    law: ff_fb                    # ff | fb | ff_fb (eq. 12)
    gain_source: poles            # poles | gains | lqr
    natural_frequency_x: 3.77     # [rad/s] k1 = wn^2, k2 = 2 zeta wn (tuned on the family)
    damping_x: 1.02
    natural_frequency_y: 3.77     # [rad/s] k3, k4 likewise
    damping_y: 1.02
    # gain_source lqr: per axis k_p = sqrt(q_position / r), k_v = sqrt(q_velocity / r + 2 k_p)
    lqr_q_position_x: 4.0         # [1/m^2]
    lqr_q_velocity_x: 0.0         # [s^2/m^2]
    lqr_r_x: 1.0                  # [s^4/m^2]
    lqr_q_position_y: 4.0
    lqr_q_velocity_y: 0.0
    lqr_r_y: 1.0
    min_speed: 0.05               # [m/s] zero-speed guard of eq. 16
    max_linear_speed: 0.22        # [m/s] TurtleBot3 Burger limit
    max_angular_speed: 2.84       # [rad/s] TurtleBot3 Burger limit
    max_linear_acceleration: 1.0  # [m/s^2]
    control_rate: 50.0            # [Hz]
    trigger: timer                # timer | odometry
    input_timeout: 0.5            # [s] older odometry or reference stops the robot
    cmd_vel_stamped: false        # true for ros2_control's diff_drive_controller on Jazzy
    base_frame_id: base_link
    odometry_reliability: best_effort  # hears reliable and sensor-data (best-effort) odometry
    # a real base (README, "Accuracy on a real base")
    speed_source: estimate        # estimate | odometry | commanded: the speed in X (eq. 9)
    pose_source: odometry         # odometry | localization (topic 'localization', e.g. AMCL)
    latency_compensation: true    # predict the state to when the command acts
    actuator_dead_time: 0.0       # [s] the base's command dead time, if known
    actuator_time_constant: 0.0   # [s] the base's speed lag, if known
    integral_time: 4.0            # [s] integral action on the position error; 0 off
    integral_limit: 0.5           # [m/s^2]
    integral_band: 0.02           # [m] integrate only this near the reference (no windup)
    saturation: curvature         # curvature | independent
    turn_gain: 5.0                # [1/s] the heading loop at low speed; 0 off (the paper)
    direction: reference          # reference: never the reference backwards | free
    wheel_radius: 0.033           # [m] TurtleBot3 Burger
    track_width: 0.160            # [m]
    max_wheel_speed: 6.67         # [rad/s] 0.22 m/s at the rim; 0 for no wheel limit
