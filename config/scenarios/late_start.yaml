name: late_start
description: >-
  The reference has run 1 s when the first odometry arrives (slow discovery, a late
  driver): the robot waits at rest at the circle's start, 0.16 m behind it. Wheels 0.95x.
  Default controller.
trajectory:
  type: circle
  radius: 1.0
  period: 40.0
  phase: 0.15707963          # 2 pi x 1 s / 40 s: the reference 1 s along
duration: 30.0
control_rate: 50.0
physics_rate: 200.0
initial: {x: 1.0, y: 0.0, theta: 1.5708, speed: 0.0}
controller:
  law: ff_fb
  max_linear_speed: 0.3
  max_angular_speed: 2.84
  max_linear_acceleration: 1.0
robot: {wheel_radius: 0.033, track_width: 0.160, max_wheel_speed: 12.0}
disturbances:
  - {type: model_uncertainty, start: 0.0, wheel_radius_scale: 0.95, track_width_scale: 1.0}
noise: {position_std: 0.001, heading_std: 0.002}
seed: 45
