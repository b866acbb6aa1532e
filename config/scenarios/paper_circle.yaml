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
robot:
  wheel_radius: 0.05
  track_width: 0.30
  max_wheel_speed: 20.0
disturbances:
  # a push that turns the robot: +0.04 rad/s yaw rate for 0.5 s at t = 5 s
  - {type: velocity, start: 5.0, duration: 0.5, linear: 0.0, angular: 0.04}
  # from t = 20 s the real base is not the model: wheels 1 % smaller, track 2 % wider
  - {type: model_uncertainty, start: 20.0, wheel_radius_scale: 0.99, track_width_scale: 1.02}
noise: {position_std: 0.001, heading_std: 0.002}
seed: 1
