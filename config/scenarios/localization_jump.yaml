name: localization_jump
description: >-
  Encoder odometry that drifts, with localization at 10 Hz and 100 ms late; at 12 s the
  localization corrects the pose by 0.2 m (the robot had been kicked, and only the
  localization sees it). Default controller.
trajectory:
  type: circle
  radius: 1.0
  period: 40.0
duration: 40.0
control_rate: 50.0
physics_rate: 1000.0
initial: {speed: 0.0}
controller:
  law: ff_fb
  pose_source: localization
  max_linear_speed: 0.22
  max_angular_speed: 2.84
  max_linear_acceleration: 1.0
  actuator_time_constant: 0.05
robot: {wheel_radius: 0.033, track_width: 0.160, max_wheel_speed: 6.67}
actuators: {time_constant: 0.05}
odometry: {pose: encoders, twist: encoders, encoder_resolution: 4096}
localization: {rate: 10.0, latency: 0.1, position_std: 0.003, heading_std: 0.003}
disturbances:
  - {type: model_uncertainty, start: 0.0, wheel_radius_scale: 0.95, track_width_scale: 0.88}
  - {type: pose_kick, time: 12.0, x: 0.12, y: 0.16, theta: 0.0}
seed: 43
