name: three_point_turn
description: >-
  A three-point turn from untimed waypoints: forward into a left arc, back out in reverse
  along a right arc, forward to finish facing the other way; the time law times it within
  TurtleBot limits, from rest to rest.
trajectory:
  type: waypoints
  max_speed: 0.2
  max_acceleration: 0.4
  max_lateral_acceleration: 0.3
  max_angular_speed: 1.5
  points:
    - {x: 0.0, y: 0.0, yaw: 0.0}
    - {x: 0.5, y: 0.1, yaw: 0.4}
    - {x: 0.8, y: 0.45, yaw: 1.3}
    # reverse: backing down and to the right while turning to face left
    - {x: 0.85, y: 0.1, yaw: 2.3}
    # forward again, away to the left
    - {x: 0.5, y: 0.2, yaw: 2.8}
    - {x: 0.0, y: 0.3, yaw: 3.1}
duration: 25.0
control_rate: 50.0
physics_rate: 200.0
controller:
  law: ff_fb
  max_linear_speed: 0.22
  max_angular_speed: 2.84
  max_linear_acceleration: 1.0
robot: {wheel_radius: 0.033, track_width: 0.160, max_wheel_speed: 6.67}
noise: {position_std: 0.001, heading_std: 0.002}
seed: 4
