"""
The trajectory publisher's parameters (the schema).

The analytic trajectory types take their fields as ``trajectory.<field>`` parameters, one
row per field of any type, generated from the types' dataclasses with their units; a
scenario (waypoints, path files and all the rest) replaces them.
"""

from dataclasses import fields, MISSING

from ..schema import Spec
from ..trajectories import TRAJECTORY_TYPES

# the analytic types take their fields as parameters; waypoints come from a scenario
PARAMETER_TYPES = {kind: cls for kind, cls in TRAJECTORY_TYPES.items() if kind != 'waypoints'}
TEXT_FIELDS = {'direction': 'ccw or cw', 'profile': 'constant, trapezoid, stop or reverse'}
MAX_PATH_POSES = 1_000_000   # the published Path, at most (duration / path_period)


def _trajectory_specs():
    """One ``trajectory.<field>`` parameter per field of any analytic trajectory type."""
    specs = {}
    for kind, cls in PARAMETER_TYPES.items():
        for f in fields(cls):
            if f.name in specs or f.default is MISSING:
                continue
            unit = cls.UNITS.get(f.name) or TEXT_FIELDS.get(f.name, '')
            specs[f.name] = Spec(f'trajectory.{f.name}', f.default,
                                 f'{f.name} of the trajectory ({unit}); used by the types '
                                 f'that have it (docs/scenarios.md).', read_only=True,
                                 unit=cls.UNITS.get(f.name, ''))
    return tuple(specs.values())


# Every parameter is read once at start-up, so all are read-only.
SPECS = (
    Spec('scenario', '', 'Scenario file or name in config/scenarios; when set, the '
         'trajectory and duration come from it and trajectory.* is ignored.', read_only=True),
    Spec('trajectory.type', 'circle', 'Trajectory type (waypoints and path files: give a '
         'scenario).', choices=tuple(PARAMETER_TYPES), read_only=True),
    *_trajectory_specs(),
    Spec('duration', 60.0, 'How long the reference runs [s] (ignored with a scenario).',
         0.0, 1e6, read_only=True, exclusive_minimum=True, unit='s'),
    Spec('publish_rate', 50.0, 'Reference samples per second [Hz]; at least the '
         'controller rate, or the controller waits or extrapolates.', 0.1, 1000.0,
         read_only=True, unit='Hz'),
    Spec('path_period', 0.1, 'Time between the poses of the published Path [s]; at most '
         f'{MAX_PATH_POSES} poses in all.', 0.001, 10.0, read_only=True, unit='s'),
    Spec('start_time', -1.0, 'Trajectory time origin on the node clock [s]; negative: the '
         'first nonzero clock reading plus start_delay.', maximum=1e11, read_only=True, unit='s'),
    Spec('start_delay', 0.0, 'With a negative start_time: wait this long [s] after the first '
         'clock reading, so that the loop is up before the reference moves.', 0.0, 3600.0,
         read_only=True, unit='s'),
    Spec('frame_id', 'odom', 'Frame of the reference poses (REP 105).', read_only=True),
    Spec('child_frame_id', 'base_link', 'Frame of the reference twist (REP 105).',
         read_only=True),
    Spec('anchor', 'robot', 'robot: wait for the first odometry on "odom" and move and turn '
         'the trajectory to start at its pose, heading included; fixed: the trajectory as '
         'given (a robot placed elsewhere starts off it).', choices=('robot', 'fixed'),
         read_only=True),
)
