name: circle_undisturbed
description: The paper circle with no disturbance, no uncertainty and no noise (FB lag baseline).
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
seed: 0
