name: turtlebot_encoders
description: >-
  A TurtleBot3 Burger-class base with wheel-encoder odometry only: wheels that lag and
  saturate, a command dead time, odometry dead-reckoned from 4096-tick encoders, delivered
  late and with jitter, on a clock a little behind the controller's. Default controller.
trajectory:
  type: figure_eight
  amplitude_x: 1.0
  amplitude_y: 0.5
  period: 50.0
duration: 60.0
control_rate: 50.0
physics_rate: 1000.0
initial: {x: 0.0, y: 0.0, speed: 0.0}
controller:
  law: ff_fb
  max_linear_speed: 0.22          # [m/s] TurtleBot3 Burger
  max_angular_speed: 2.84         # [rad/s]
  max_linear_acceleration: 1.0    # [m/s^2]
  actuator_dead_time: 0.02        # [s] what the controller is told of the base
  actuator_time_constant: 0.03    # [s]
robot:
  wheel_radius: 0.033
  track_width: 0.160
  max_wheel_speed: 6.67           # [rad/s] 0.22 m/s at the rim
actuators:
  time_constant: 0.03             # [s] wheel speed loop of the Dynamixel servos
  dead_time: 0.02                 # [s] serial bus and firmware cycle
  max_wheel_acceleration: 20.0    # [rad/s^2] about 0.66 m/s^2 at the rim
odometry:
  pose: encoders                  # dead-reckoned on the base
  twist: encoders
  encoder_resolution: 4096        # [ticks/rev]
  encoder_noise_std: 0.001        # [rad] on each reading of a wheel angle
  latency: 0.004                  # [s] from sampling to the controller
  jitter_std: 0.002               # [s]
  clock_offset: -0.003            # [s] the base's clock is 3 ms behind
noise: {position_std: 0.001, heading_std: 0.002}   # reported pose jitter (IMU-aided yaw)
seed: 7
