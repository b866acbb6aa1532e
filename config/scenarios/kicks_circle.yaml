name: kicks_circle
description: >-
  A 1 m circle at 0.16 m/s on a base whose wheels slip (0.92x), kicked three times: 0.1 m
  at 10 s, 0.2 m at 20 s, 0.3 m at 30 s, each in another direction. Default controller.
trajectory:
  type: circle
  radius: 1.0
  period: 40.0
duration: 45.0
control_rate: 50.0
physics_rate: 200.0
initial: {speed: 0.0}
controller:
  law: ff_fb
  max_linear_speed: 0.3
  max_angular_speed: 2.84
  max_linear_acceleration: 1.0
robot: {wheel_radius: 0.033, track_width: 0.160, max_wheel_speed: 12.0}
actuators: {time_constant: 0.03}
disturbances:
  - {type: model_uncertainty, start: 0.0, wheel_radius_scale: 0.92, track_width_scale: 1.0}
  - {type: pose_kick, time: 10.0, x: 0.1, y: 0.0, theta: 0.1}
  - {type: pose_kick, time: 20.0, x: -0.1, y: 0.173, theta: -0.2}
  - {type: pose_kick, time: 30.0, x: 0.0, y: -0.3, theta: 0.3}
noise: {position_std: 0.002, heading_std: 0.002}
seed: 42
