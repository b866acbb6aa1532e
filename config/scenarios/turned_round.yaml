name: turned_round
description: >-
  The localization_10hz base (wheels that slip, poses at 10 Hz and 100 ms late) with the
  robot picked up at 10 s and set down turned by 3 rad (a person turning it round, a
  collision): the law must bring it about and back on the circle, driving forwards. Without
  the turn gain it stays near a standstill with omega swinging; with the paper's free
  direction it may follow the circle backwards. Default controller.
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
  pose_source: localization
  max_linear_speed: 0.22
  max_angular_speed: 2.84
  max_linear_acceleration: 1.0
  actuator_dead_time: 0.0
  actuator_time_constant: 0.05
robot:
  wheel_radius: 0.033
  track_width: 0.160
  max_wheel_speed: 6.67
actuators:
  time_constant: 0.05             # [s]
  max_wheel_acceleration: 20.0    # [rad/s^2]
odometry:
  pose: encoders
  twist: encoders
  encoder_resolution: 4096
  encoder_noise_std: 0.001
  latency: 0.004
  jitter_std: 0.002
localization:
  rate: 10.0                      # [Hz]
  latency: 0.1                    # [s]
  position_std: 0.003             # [m]
  heading_std: 0.003              # [rad]
disturbances:
  # slip: the real base moves 0.95x and turns 1.08x what its wheels report
  - {type: model_uncertainty, start: 0.0, wheel_radius_scale: 0.95, track_width_scale: 0.8796}
  # t = 10 s: turned round on the spot
  - {type: pose_kick, time: 10.0, theta: 3.0}
seed: 11
