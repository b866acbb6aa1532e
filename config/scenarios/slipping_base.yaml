name: slipping_base
description: >-
  The base on which the plain law fell apart: its odometry pose is good (truth plus 3 mm /
  3 mrad noise, as from a localization-corrected driver) but its twist comes from the
  wheels, and the ground moves only 0.9x the linear and 1.1x the angular speed they report;
  the wheels lag by 50 ms. The default 1 m circle at 0.16 m/s, from rest. Default controller.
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
  max_linear_speed: 0.22
  max_angular_speed: 2.84
  max_linear_acceleration: 1.0
robot:
  wheel_radius: 0.033
  track_width: 0.160
  max_wheel_speed: 6.67
actuators:
  time_constant: 0.05             # [s]
odometry:
  pose: truth                     # plus the noise below
  twist: encoders
  encoder_resolution: 4096
disturbances:
  # the ground: 0.9x the reported speed (radius 0.9), 1.1x the yaw rate (0.9 / 0.8182)
  - {type: model_uncertainty, start: 0.0, wheel_radius_scale: 0.9, track_width_scale: 0.8182}
noise: {position_std: 0.003, heading_std: 0.003}
seed: 3
