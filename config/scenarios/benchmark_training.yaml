name: benchmark_training
description: >-
  The scenario every law of `ddt benchmark` is tuned on (and no suite scenario): a larger,
  slower figure-eight on a TurtleBot-class base, starting at rest 0.15 m beside the start
  and turned 0.4 rad away, wheels 5 % small, a push at 10 s and a shove at 25 s, odometry
  noise. Default controller.
trajectory:
  type: figure_eight
  amplitude_x: 1.2
  amplitude_y: 0.6
  period: 60.0
duration: 40.0
control_rate: 50.0
physics_rate: 200.0
initial: {x: 0.0, y: -0.15, theta: 0.4, speed: 0.0}
controller:
  law: ff_fb
  max_linear_speed: 0.22
  max_angular_speed: 2.84
  max_linear_acceleration: 1.0
robot: {wheel_radius: 0.033, track_width: 0.160, max_wheel_speed: 6.67}
disturbances:
  - {type: model_uncertainty, start: 0.0, wheel_radius_scale: 0.95, track_width_scale: 1.0}
  - {type: velocity, start: 10.0, duration: 0.5, linear: 0.0, angular: 0.1}
  - {type: pose_kick, time: 25.0, x: -0.05, y: 0.05, theta: -0.2}
noise: {position_std: 0.002, heading_std: 0.003}
seed: 30
