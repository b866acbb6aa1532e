name: kicked_line
description: >-
  A straight line from rest at 0.2 m/s on a TurtleBot-class base; at 8 s the robot is
  kicked 0.2 m sideways (a collision, a localization correction). The kick winds an
  unconditional integral action up for tens of seconds; the test of the defaults holds the
  error within three times the noise 3 s after it, with no overshoot beyond 20 % of the
  kick. Default controller.
trajectory:
  type: line
  profile: trapezoid
  speed: 0.2
  length: 5.0
  max_acceleration: 0.5
duration: 28.0
control_rate: 50.0
physics_rate: 200.0
initial: {speed: 0.0}
controller:
  law: ff_fb
  max_linear_speed: 0.3
  max_angular_speed: 2.84
  max_linear_acceleration: 1.0
robot: {wheel_radius: 0.033, track_width: 0.160, max_wheel_speed: 12.0}
disturbances:
  - {type: pose_kick, time: 8.0, x: 0.0, y: 0.2, theta: 0.0}
noise: {position_std: 0.001, heading_std: 0.002}
seed: 41
