name: lagging_base
description: >-
  The shipped 1 m circle at 0.16 m/s from rest on a base whose speed lags by 100 ms after a
  dead time of 40 ms, neither of which the controller is told of (actuator_dead_time and
  actuator_time_constant 0): the defaults identify them while they track.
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
  max_linear_speed: 0.22
  max_angular_speed: 2.84
  max_linear_acceleration: 1.0
robot: {wheel_radius: 0.033, track_width: 0.160, max_wheel_speed: 6.67}
actuators: {time_constant: 0.1, dead_time: 0.04}
noise: {position_std: 0.001, heading_std: 0.001}
seed: 44
