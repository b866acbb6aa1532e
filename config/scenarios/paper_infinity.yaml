name: paper_infinity
description: Figure-eight ("infinity") trajectory of the paper's Fig. 3a with disturbances at 5 s and 20 s.
trajectory:
  type: figure_eight
  amplitude_x: 1.0
  amplitude_y: 0.5
  period: 30.0
duration: 30.0
control_rate: 50.0
physics_rate: 200.0
controller:
  law: ff_fb
  poles: {natural_frequency_x: 2.0, damping_x: 1.0, natural_frequency_y: 2.0, damping_y: 1.0}
  # the paper's law as written (the defaults are for a real base; see docs/real_base.md)
  speed_source: odometry
  latency_compensation: false
  integral_time: 0.0
  saturation: independent
  turn_gain: 0.0
  direction: free
robot:
  wheel_radius: 0.05
  track_width: 0.30
  max_wheel_speed: 20.0
disturbances:
  # calibrated with `ddt calibrate paper_infinity` (rank 1); see docs/results.md
  # t = 5 s: a push that turns the robot, +0.06 rad/s for 0.5 s
  - {type: velocity, start: 5.0, duration: 0.5, linear: 0.0, angular: 0.06}
  # from t = 20 s the real base is not the model: wheels 3 % smaller than assumed
  - {type: model_uncertainty, start: 20.0, wheel_radius_scale: 0.97, track_width_scale: 1.0}
  # t = 20 s: a second push, turning the other way
  - {type: velocity, start: 20.0, duration: 0.5, linear: 0.0, angular: -0.04}
noise: {position_std: 0.001, heading_std: 0.002}
seed: 1
