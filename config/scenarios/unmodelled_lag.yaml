name: unmodelled_lag
description: >-
  A figure-eight on a worn base: 80 ms of speed lag and 40 ms of command dead time that the
  controller is not told of, wheels 5 % small, and a push at 15 s. Default controller.
trajectory:
  type: figure_eight
  amplitude_x: 1.2
  amplitude_y: 0.6
  period: 45.0
duration: 45.0
control_rate: 50.0
physics_rate: 1000.0
initial: {speed: 0.0}
controller:
  law: ff_fb
  max_linear_speed: 0.3
  max_angular_speed: 2.84
  max_linear_acceleration: 1.0
robot: {wheel_radius: 0.033, track_width: 0.160, max_wheel_speed: 12.0}
actuators: {time_constant: 0.08, dead_time: 0.04}
disturbances:
  - {type: model_uncertainty, start: 0.0, wheel_radius_scale: 0.95, track_width_scale: 1.0}
  - {type: velocity, start: 15.0, duration: 0.5, linear: 0.08, angular: 0.4}
noise: {position_std: 0.002, heading_std: 0.002}
seed: 46
