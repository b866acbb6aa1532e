name: line_reverse
description: >-
  A straight line at 0.3 m/s that stops and comes back in reverse at -0.3 m/s (the robot
  keeps facing forward), from rest to rest; the paper's law through zero speed.
trajectory:
  type: line
  profile: reverse
  speed: 0.3
  length: 2.0
  max_acceleration: 0.5
duration: 18.0
control_rate: 50.0
physics_rate: 200.0
controller:
  law: ff_fb
  max_linear_speed: 0.5
  max_angular_speed: 2.0
  max_linear_acceleration: 1.0
robot: {wheel_radius: 0.033, track_width: 0.160}
noise: {position_std: 0.001, heading_std: 0.002}
seed: 2
