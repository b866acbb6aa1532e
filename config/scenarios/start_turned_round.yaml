name: start_turned_round
description: >-
  The robot starts at rest 0.5 m off a 1 m circle and facing the wrong way (turned by pi
  from the reference's heading). Default controller.
trajectory:
  type: circle
  radius: 1.0
  period: 40.0
duration: 30.0
control_rate: 50.0
physics_rate: 200.0
initial: {x: 1.5, y: 0.0, theta: -1.5708, speed: 0.0}
controller:
  law: ff_fb
  max_linear_speed: 0.3
  max_angular_speed: 2.84
  max_linear_acceleration: 1.0
robot: {wheel_radius: 0.033, track_width: 0.160, max_wheel_speed: 12.0}
noise: {position_std: 0.001, heading_std: 0.002}
seed: 44
