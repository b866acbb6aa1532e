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

# The parameters of every law, each tuned by the same procedure and budget on the training
# family of randomized scenarios (studies/family.py, seed 2025), which no suite holds:
#   ddt tune --family 16 --law L --optimizer tpe --trials 48 --jobs 2
# (docs/benchmark.md; ff has none). This is their one statement: ddt benchmark races them
# (config/benchmark.yaml names them `tuned`), and the controller's defaults for the paper's
# law and for mpc are them as shipped (three significant digits, :func:`shipped`). rpp
# was tuned in Nav2's desired_linear_vel, lookahead_time and min_lookahead_dist, the rest
# Nav2's defaults, which are also its node defaults.
TUNED = {
    'fb': {'gain_source': 'poles', 'natural_frequency_x': 4.21784, 'damping_x': 1.16311,
           'natural_frequency_y': 4.21784, 'damping_y': 1.16311},
    'ff_fb': {'gain_source': 'poles', 'natural_frequency_x': 3.77374, 'damping_x': 1.02005,
              'natural_frequency_y': 3.77374, 'damping_y': 1.02005},
    'kanayama': {'kanayama.kx': 4.61163, 'kanayama.ky': 38.8776, 'kanayama.kth': 11.0361},
    'pure_pursuit': {'pure_pursuit.lookahead_time': 1.00191},
    'mpc': {'mpc.position_weight': 9517.78, 'mpc.heading_weight': 0.945116,
            'mpc.yaw_rate_weight': 0.993303},
    'rpp': {'rpp.desired_linear_vel': 0.275068, 'rpp.lookahead_time': 3.70112,
            'rpp.min_lookahead_dist': 0.142948},
}


def shipped(value: float) -> float:
    """Return a tuned value as a default states it: to three significant digits."""
    return float(f'{value:.3g}')


# the closed-loop poles of eq. (13) for a real base, the same on both axes: the paper's
# law's tuned poles (3.77 rad/s, damping 1.02: k1 = wn^2 = 14.2 1/s^2, k2 = 2 zeta wn =
# 7.69 1/s). Stiffer than the paper's 2 rad/s, so that a kick or a late start is
# recovered from in about 2 s.
REAL_BASE_POLES = {name: shipped(TUNED['ff_fb'][name]) for name in (
    'natural_frequency_x', 'damping_x', 'natural_frequency_y', 'damping_y')}

PAPER = {
    'speed_source': 'odometry',
    'latency_compensation': False,
    'integral_time': 0.0,
    'saturation': 'independent',
    'turn_gain': 0.0,
    'direction': 'free',
}
