name: burger_circle
description: >-
  The shipped trajectory (config/trajectory_publisher.yaml: the 1 m circle at 0.16 m/s, two
  laps) from rest on a TurtleBot3 Burger-class base in MuJoCo: 1 kg on two tyres and a ball
  caster, wheel servos with a 1.5 N m torque limit, odometry from 4096-tick encoders with
  the nominal geometry, as a base driver reports it. The controller's defaults.
trajectory:
  type: circle
  radius: 1.0
  period: 40.0
duration: 80.0
control_rate: 50.0
physics_rate: 1000.0
initial: {speed: 0.0}
controller:
  max_linear_speed: 0.22
  max_angular_speed: 2.84
  max_linear_acceleration: 1.0
robot: {wheel_radius: 0.033, track_width: 0.160, max_wheel_speed: 6.67}
physics: {engine: mujoco, model: burger}
odometry: {pose: encoders, twist: encoders, encoder_resolution: 4096}
seed: 41
