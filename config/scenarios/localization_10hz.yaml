name: localization_10hz
description: >-
  A base whose wheels slip (the ground moves 5 % less and turns 8 % more than the encoders
  say), so its dead-reckoned odometry drifts, with a separate localization source (AMCL- or
  motion-capture-like: true pose plus 3 mm / 3 mrad noise) at 10 Hz and 100 ms latency.
  The controller takes the odometry's twist and the localization's pose. Default controller.
trajectory:
  type: circle
  radius: 1.0
  period: 40.0
duration: 60.0
control_rate: 50.0
physics_rate: 1000.0
initial: {speed: 0.0}
controller:
  law: ff_fb
  pose_source: localization
  max_linear_speed: 0.22
  max_angular_speed: 2.84
  max_linear_acceleration: 1.0
  actuator_dead_time: 0.0
  actuator_time_constant: 0.05
robot:
  wheel_radius: 0.033
  track_width: 0.160
  max_wheel_speed: 6.67
actuators:
  time_constant: 0.05             # [s]
  max_wheel_acceleration: 20.0    # [rad/s^2]
odometry:
  pose: encoders
  twist: encoders
  encoder_resolution: 4096
  encoder_noise_std: 0.001
  latency: 0.004
  jitter_std: 0.002
localization:
  rate: 10.0                      # [Hz]
  latency: 0.1                    # [s]
  position_std: 0.003             # [m]
  heading_std: 0.003              # [rad]
disturbances:
  # slip: the real base moves 0.95x and turns 1.08x what its wheels report
  - {type: model_uncertainty, start: 0.0, wheel_radius_scale: 0.95, track_width_scale: 0.8796}
seed: 11
