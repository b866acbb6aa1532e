# ddt benchmark: the suites, and the gains of every law, fixed for all of them.
# Every law was tuned by the same procedure on the training scenario, which is in no suite:
#   ddt tune benchmark_training --law L      (L = fb, ff_fb, kanayama, pure_pursuit)
# and its best parameters were copied here (ff has no gains). README, "The benchmark".
training: benchmark_training
laws:
  ff: {}
  fb: {gain_source: poles, natural_frequency_x: 1.7, damping_x: 1.4,
       natural_frequency_y: 1.7, damping_y: 1.4}
  ff_fb: {gain_source: poles, natural_frequency_x: 1.7, damping_x: 1.19,
          natural_frequency_y: 1.7, damping_y: 1.19}
  kanayama: {kanayama_kx: 6.40181, kanayama_ky: 59.5, kanayama_kth: 20.0}
  pure_pursuit: {lookahead_time: 4.25411}
suites:
  default:
    - paper_circle          # the paper's circle: pushes at 5 and 20 s, a wider track
    - paper_infinity        # the paper's figure-eight
    - start_offset          # starting 0.3 m off and turned 0.5 rad, at rest
    - push                  # shoved 10 cm and 0.3 rad at 15 s, pushed along at 30 s
    - wrong_wheel_radius    # wheels 10 % smaller than the controller believes
    - line_reverse          # stop and reverse through zero speed
    - turtlebot_encoders    # a realistic base: lag, dead time, encoder odometry, latency
    - three_point_turn      # an untimed path (waypoints), timed by the time law
  quick:
    - paper_circle
    - line_reverse
  # transients the integral action must not wind up on
  transients:
    - kicked_line           # kicked 0.2 m sideways on a line
    - kicks_circle          # kicked 0.1, 0.2 and 0.3 m on a slipping base
    - localization_jump     # the localization corrects the pose by 0.2 m
    - start_turned_round    # starting 0.5 m off and facing the wrong way
    - late_start            # the reference 1 s along at the first odometry
    - unmodelled_lag        # lag and dead time the controller is not told of
  # 60 cases nobody tuned for: the held-out scenario family (studies/family.py), drawn with
  # another seed than the training family that ddt tune --family tunes on
  robust: {family: 60, seed: 7919}
