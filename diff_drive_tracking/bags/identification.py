"""
``ddt identify``: a base's dead time, lag and gain per axis, fitted from a recorded run.

:func:`identify_bag` reads the commands (``cmd_vel``, Twist or TwistStamped) and the
odometry (``odom``) of a bag, and, where the bag has a pose that does not come from the
wheels (a simulator's ``ground_truth``, else a ``localization`` source), that pose too. It
hands them to the core's fit (:mod:`..core.identification`):

- a command counts from the instant the recorder received it (its log time), which is
  when the controller sent it but for the transport (well under a millisecond here); a
  TwistStamped's stamp is not used, since controllers stamp it differently (ours with the
  odometry it answers in lockstep);
- the odometry counts at its header stamps, the instants it describes on the base's
  clock: the dead time found is then what the controller's latency compensation needs,
  from its own clock to the base's stamps.

:func:`format_identification` prints the table, :func:`controller_overrides` the
controller's parameters, :func:`write_overrides` a parameter file of them.
"""

from dataclasses import dataclass
import math
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np
import yaml

from . import bag
from .analysis import topic_role
from ..boundary import conversions as conv
from ..core import identification as ident

LOCALIZATION_TYPE = 'geometry_msgs/msg/PoseWithCovarianceStamped'
COMMAND_TYPES = ('geometry_msgs/msg/Twist', 'geometry_msgs/msg/TwistStamped')
ODOMETRY_TYPE = 'nav_msgs/msg/Odometry'


@dataclass(frozen=True)
class BagIdentification:
    """A bag's run identified: the data of each axis and what the fit found."""

    path: Path
    topics: Dict[str, str]                     # role -> the topic it was read from
    linear: ident.AxisData
    angular: ident.AxisData
    result: ident.BaseIdentification
    truth_source: str = ''                     # the topic of the true pose, if any
    refused: int = 0                           # messages with NaN or Inf, left out


def _topics(info: bag.BagInfo, namespace: str) -> Dict[str, str]:
    """Return role -> topic of the run (under ``namespace``), checking types and counts."""
    prefix = '/' + namespace.strip('/') if namespace.strip('/') else ''
    found: Dict[str, List[str]] = {}
    for topic, meta in info.topics.items():
        if prefix and not topic.startswith(prefix + '/'):
            continue
        name = topic.strip('/')
        role = topic_role(topic)
        if name == 'localization' or name.endswith('/localization'):
            role = 'localization'
        if role not in ('cmd_vel', 'odom', 'ground_truth', 'localization') or not meta.count:
            continue
        allowed = {'cmd_vel': COMMAND_TYPES, 'localization': (LOCALIZATION_TYPE,)}.get(
            role, (ODOMETRY_TYPE,))
        if meta.msgtype not in allowed:
            msg = (f'bag {str(info.path)!r}: topic {topic!r} has type {meta.msgtype or "(none)"};'
                   f' as the {role} topic it must be {" or ".join(allowed)}')
            raise bag.BagError(msg)
        found.setdefault(role, []).append(topic)
    for role, topics in found.items():
        if len(topics) > 1:
            msg = (f'bag {str(info.path)!r} has several {role} topics '
                   f'({", ".join(sorted(topics))}); give --namespace to pick one robot')
            raise bag.BagError(msg)
    for role in ('cmd_vel', 'odom'):
        if role not in found:
            msg = (f'bag {str(info.path)!r}: no {role} messages'
                   + (f' under {prefix}' if prefix else '') + '; identification needs the '
                   'commands (cmd_vel) and the odometry (odom)')
            raise bag.BagError(msg)
    return {role: topics[0] for role, topics in found.items()}


def _series(times: List[int], values: List) -> Tuple[np.ndarray, List]:
    """Return times [s] increasing strictly (the last value of a repeated time kept)."""
    order: Dict[int, object] = {}
    for t, value in zip(times, values):
        order[t] = value
    stamps = sorted(order)
    return np.array(stamps, dtype=float) / conv.NANOSECONDS, [order[t] for t in stamps]


def identify_bag(path, *, namespace: str = '', window: float = ident.WINDOW
                 ) -> BagIdentification:
    """
    Read a bag and identify its base (see the module doc).

    :param namespace: the robot's namespace, in a bag of several
    :param window: [s] the stretch each displacement is taken over
    :raises bag.BagError: if the bag cannot be read or holds no run to identify
    """
    info = bag.bag_info(path)
    topics = _topics(info, namespace)
    by_topic = {topic: role for role, topic in topics.items()}
    truth_role = 'ground_truth' if 'ground_truth' in topics else \
        ('localization' if 'localization' in topics else '')
    read = [topics[r] for r in ('cmd_vel', 'odom')] + ([topics[truth_role]] if truth_role else [])
    commands: Tuple[List[int], List] = ([], [])
    odometry: Tuple[List[int], List] = ([], [])
    truth: Tuple[List[int], List] = ([], [])
    refused = 0
    for topic, msgtype, log_time, data in bag.read_messages(info.path, read):
        try:
            msg = bag.deserialize(data, msgtype, topic)
        except bag.BagError as error:
            raise bag.BagError(f'bag {str(info.path)!r}: {error}') from None
        role = by_topic[topic]
        try:
            if role == 'cmd_vel':
                twist = conv.twist_from_command(msg)
                commands[0].append(log_time)
                commands[1].append((twist.v, twist.omega))
            elif role in ('odom', 'ground_truth'):
                target = odometry if role == 'odom' else truth
                target[0].append(conv.header_stamp_nanoseconds(msg))
                target[1].append(tuple(conv.pose_from_odometry(msg)))
            else:
                truth[0].append(conv.header_stamp_nanoseconds(msg))
                truth[1].append(tuple(conv.pose_from_pose_with_covariance(msg)))
        except conv.MessageError:
            refused += 1
    command_t, command_values = _series(*commands)
    stamps, poses = _series(*odometry)
    try:
        linear, angular = ident.axis_data(command_t, command_values, stamps, poses)
        true_axes = None
        if truth_role and len(truth[0]) > 2:
            true_t, true_poses = _series(*truth)
            true_axes = ident.axis_data(command_t, command_values, true_t, true_poses)
        result = ident.identify(linear, angular, truth=true_axes, window=window)
    except ident.IdentificationError as error:
        msg = f'bag {str(info.path)!r}: no run to identify: {error}'
        raise bag.BagError(msg) from None
    return BagIdentification(info.path, topics, linear, angular, result,
                             topics.get(truth_role, '') if true_axes else '', refused)


# --- what it prints and writes --------------------------------------------------------------

def _plus_minus(value: float, std: float, scale: float, digits: int) -> str:
    return f'{scale * value:.{digits}f} +- {scale * std:.{digits}f}'


def format_identification(run: BagIdentification) -> str:
    """Return the table ``ddt identify`` prints: per axis, and what the controller gets."""
    r = run.result
    span = run.linear.stamps[-1] - run.linear.stamps[0]
    lines = [f'bag {run.path}: {len(run.linear.command)} commands and {len(run.linear.stamps)} '
             f'odometry messages over {span:.1f} s'
             + (f'; true pose from {run.truth_source}' if run.truth_source else ''),
             f'{"axis":<9}{"dead time [ms]":>17}{"time constant [ms]":>21}{"gain":>17}'
             f'{"fit":>8}{"peak speed":>22}{"peak acceleration":>26}']
    for fit, top in zip(r.fits, r.reached):
        unit = ident.UNITS[fit.axis]
        peak = f'{_plus_minus(top.speed, top.speed_std, 1.0, 3)} {unit}'
        accel = (f'{_plus_minus(top.acceleration, top.acceleration_std, 1.0, 2)} '
                 f'{ident.ACCELERATION_UNITS[fit.axis]}')
        if not fit.excited:
            lines.append(f'{fit.axis:<9}  not excited enough to fit: {fit.reason}')
            lines.append(f'{"":<9}{"":>63}{peak:>22}{accel:>26}')
            continue
        lines.append(f'{fit.axis:<9}{_plus_minus(fit.dead_time, fit.dead_time_std, 1e3, 1):>17}'
                     f'{_plus_minus(fit.time_constant, fit.time_constant_std, 1e3, 1):>21}'
                     f'{_plus_minus(fit.gain, fit.gain_std, 1.0, 3):>17}{fit.fit:>8.3f}'
                     f'{peak:>22}{accel:>26}')
    scales = [s for s in r.scales if s is not None]
    if scales:
        lines.append('speed scale (true over reported): ' + ', '.join(
            f'{s.axis} {_plus_minus(s.scale, s.scale_std, 1.0, 4)}' for s in scales))
    try:
        overrides = controller_overrides(run)
    except ident.IdentificationError as error:
        lines.append(f'no parameters for the controller: {error}')
    else:
        lines.append('controller: ' + ', '.join(f'{k} {v}' for k, v in overrides.items())
                     + ' (the excited axes combined)')
    if run.refused:
        lines.append(f'{run.refused} messages held NaN or Inf and were left out')
    return '\n'.join(lines)


def controller_overrides(run: BagIdentification) -> Dict[str, object]:
    """
    Return the controller's parameters that the identification gives.

    :raises IdentificationError: when no axis was excited enough to fit
    """
    dead_time, time_constant = run.result.controller_values()
    return {'latency_compensation': True,
            'actuator_dead_time': round(dead_time, 4),
            'actuator_time_constant': round(time_constant, 4)}


def write_overrides(run: BagIdentification, path) -> Path:
    """
    Write the controller's parameters as a ROS 2 parameter file keyed ``/**/controller``.

    :raises IdentificationError: when no axis was excited enough to fit
    :raises OSError: if the file cannot be written
    """
    path = Path(path)
    values = controller_overrides(run)
    header = (f'# ddt identify {run.path}: the dead time and lag of the base, for the\n'
              '# latency compensation of the controller. Give it after the shipped file:\n'
              '#   ros2 run diff_drive_tracking controller --ros-args --params-file '
              'controller.yaml --params-file ' + path.name + '\n')
    document = {'/**/controller': {'ros__parameters': values}}
    path.write_text(header + yaml.safe_dump(document, sort_keys=False), encoding='utf-8')
    return path


def as_json(run: BagIdentification) -> Dict[str, object]:
    """Return the identification as plain values (``ddt identify --json``)."""
    r = run.result
    try:
        overrides: Optional[Dict[str, object]] = controller_overrides(run)
    except ident.IdentificationError:
        overrides = None
    return {'bag': str(run.path), 'topics': run.topics, 'true_pose': run.truth_source or None,
            'axes': {f.axis: {**{k: (None if isinstance(v, float) and math.isnan(v) else v)
                                 for k, v in f.as_dict().items()},
                              'peak_speed': top.speed, 'peak_speed_std': top.speed_std,
                              'peak_acceleration': top.acceleration,
                              'peak_acceleration_std': top.acceleration_std}
                     for f, top in zip(r.fits, r.reached)},
            'speed_scales': {s.axis: {'scale': s.scale, 'scale_std': s.scale_std}
                             for s in r.scales if s is not None},
            'controller': overrides, 'refused': run.refused}
