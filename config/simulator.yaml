# simulator: a kinematic stand-in for a TurtleBot3-sized base, in real time.
#   ros2 run diff_drive_tracking simulator --ros-args --params-file config/simulator.yaml
/**/simulator:   # any namespace (-r __ns:=/robot1): a bare name would apply only at the root
  ros__parameters:
    scenario: ''                  # a scenario file or name overrides the robot section below
    initial_x: 1.0                # [m] on the default circle's start point
    initial_y: 0.0
    initial_theta: 1.5707963267948966   # [rad]
    initial_speed: 0.0            # [m/s]
    wheel_radius: 0.033           # [m]
    track_width: 0.160            # [m]
    max_wheel_speed: 6.67         # [rad/s] about 0.22 m/s at the rim
    position_noise_std: 0.001     # [m]
    heading_noise_std: 0.002      # [rad]
    seed: 1
    physics_rate: 200.0           # [Hz]
    odom_rate: 50.0               # [Hz]
    cmd_timeout: 0.5              # [s]
    lockstep: false
    cmd_vel_stamped: false
    frame_id: odom
    child_frame_id: base_link
