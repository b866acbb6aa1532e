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
    'integral_time': 4.0,              # [s] integral action on the position error
    'saturation': 'curvature',         # scale v and omega together, wheels included
    'turn_gain': 5.0,                  # [1/s] the heading loop at low speed, bounded
    'direction': 'reference',          # drive the reference's way round, never backwards
}

PAPER = {
    'speed_source': 'odometry',
    'latency_compensation': False,
    'integral_time': 0.0,
    'saturation': 'independent',
    'turn_gain': 0.0,
    'direction': 'free',
}
