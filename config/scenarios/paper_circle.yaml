name: paper_circle
description: Circular trajectory of the paper's Fig. 3b with disturbances at 5 s and 20 s.
trajectory:
  type: circle
  radius: 1.0
  period: 20.0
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
  # calibrated with `ddt calibrate paper_circle` (rank 1); see docs/results.md
  # t = 5 s: a push, +0.06 m/s and +0.04 rad/s for 0.5 s
  - {type: velocity, start: 5.0, duration: 0.5, linear: 0.06, angular: 0.04}
  # from t = 20 s the real base is not the model: track 4 % wider than assumed
  - {type: model_uncertainty, start: 20.0, wheel_radius_scale: 1.0, track_width_scale: 1.04}
  # t = 20 s: a second push, turning the other way
  - {type: velocity, start: 20.0, duration: 0.5, linear: 0.0, angular: -0.02}
noise: {position_std: 0.001, heading_std: 0.002}
seed: 1
