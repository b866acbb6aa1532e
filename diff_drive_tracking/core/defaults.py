"""
The controller settings a user gets without asking: what works best on a real base.

The dataclasses of :mod:`.laws` and :mod:`.estimation` default to the paper's law as
written (state from the raw odometry, no integral action, limits clamped one by one), so
that the mathematics reads like the paper and the tests of eqs. (9)-(16) test exactly it.
A user, though, runs a real base, whose wheel odometry disagrees with its pose, whose
wheels lag and saturate: the scenario files and the controller node start from these
values instead (each one documented with its parameter), and the paper's scenarios set
``PAPER`` explicitly so that Table 1 still reproduces.
"""

REAL_BASE = {
    'speed_source': 'estimate',        # X's speed from the filter, consistent with the pose
    'latency_compensation': True,      # predict the state to when the command acts
    'actuator_identification': True,   # with the base's dead time and lag identified
    #                                    (it feeds the latency compensation, which PAPER
    #                                    switches off: there it does not run)
    'integral_time': 4.0,              # [s] integral action on the position error
    'saturation': 'curvature',         # scale v and omega together, wheels included
    'turn_gain': 5.0,                  # [1/s] the heading loop at low speed, bounded
    'direction': 'reference',          # end facing the reference's way, not backwards
}

# the closed-loop poles of eq. (13) for a real base, the same on both axes: what the tuning
# over the randomized scenario family found (docs/robustness.md):
#   ddt tune --family 16 --law ff_fb --optimizer tpe --trials 48
# (best: natural frequency 3.774 rad/s, damping 1.020; rounded here). Stiffer than the
# paper's 2 rad/s, so that a kick or a late start is recovered from in about 2 s.
REAL_BASE_POLES = {
    'natural_frequency_x': 3.77,       # [rad/s] k1 = wn^2 = 14.2 1/s^2
    'damping_x': 1.02,                 # k2 = 2 zeta wn = 7.69 1/s
    'natural_frequency_y': 3.77,       # [rad/s]
    'damping_y': 1.02,
}

PAPER = {
    'speed_source': 'odometry',
    'latency_compensation': False,
    'integral_time': 0.0,
    'saturation': 'independent',
    'turn_gain': 0.0,
    'direction': 'free',
}
