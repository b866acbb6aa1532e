name: wrong_wheel_radius
description: >-
  The base's wheels are 10 % smaller than the controller believes (worn tyres, a wrong
  parameter), from the start: every command drives 10 % short. A 1 m circle on a
  TurtleBot-class base, default controller, truth-based odometry pose.
trajectory:
  type: circle
  radius: 1.0
  period: 40.0
duration: 40.0
control_rate: 50.0
physics_rate: 200.0
initial: {speed: 0.0}
controller:
  law: ff_fb
  max_linear_speed: 0.22
  max_angular_speed: 2.84
  max_linear_acceleration: 1.0
robot: {wheel_radius: 0.033, track_width: 0.160, max_wheel_speed: 6.67}
disturbances:
  - {type: model_uncertainty, start: 0.0, wheel_radius_scale: 0.9, track_width_scale: 1.0}
noise: {position_std: 0.001, heading_std: 0.002}
seed: 23
