name: push
description: >-
  A figure-eight on a TurtleBot-class base; at 15 s the robot is shoved 10 cm sideways and
  turned 0.3 rad (a collision), at 30 s pushed along for 1 s. Default controller.
trajectory:
  type: figure_eight
  amplitude_x: 1.0
  amplitude_y: 0.5
  period: 50.0
duration: 45.0
control_rate: 50.0
physics_rate: 200.0
controller:
  law: ff_fb
  max_linear_speed: 0.22
  max_angular_speed: 2.84
  max_linear_acceleration: 1.0
robot: {wheel_radius: 0.033, track_width: 0.160, max_wheel_speed: 6.67}
disturbances:
  - {type: pose_kick, time: 15.0, x: 0.07, y: -0.07, theta: 0.3}
  - {type: velocity, start: 30.0, duration: 1.0, linear: 0.05, angular: 0.0}
noise: {position_std: 0.001, heading_std: 0.002}
seed: 22
