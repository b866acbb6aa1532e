# ddt benchmark: the suites, and the laws they race, each with its tuned parameters
# (tuned: core/defaults.py TUNED, where the tuning command is; the same for every suite).
# A law's entry may instead give its parameters, or be {} for its scenario's own.
# docs/benchmark.md.
training: the training family (16 scenarios, seed 2025)
laws:
  ff: {}
  fb: tuned
  ff_fb: tuned
  kanayama: tuned
  pure_pursuit: tuned
  mpc: tuned
  rpp: tuned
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
  # 30 bases whose lag (0.02 to 0.2 s) and dead time (0 to 80 ms) nobody told the
  # controller, and nothing else (studies/family.py, the lagging family)
  lagging: {family: 30, seed: 4111, kind: lagging}
  # 30 bases with mass in MuJoCo (studies/family.py, the physics family): 1 to 30 kg, wheel
  # servos from ample torque to 1.3 times the need, friction 0.3 to 1, slopes to 5 degrees,
  # lag, dead time, payloads off centre, wheel radii within 2 %; held out: nobody tunes on it
  physics: {family: 30, seed: 6007, kind: physics}
