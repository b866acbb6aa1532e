"""
A run's analysis from its messages, live or read back from a bag: one implementation.

:class:`RunRecord` takes the messages of a run by the role of their topic (ground truth,
odometry, the two reference halves, commands, tracking error) through the conversion
module, and computes the core's metrics (eq. 17 and the rest of
:func:`~diff_drive_tracking.core.metrics.tracking_metrics`): the live
:class:`~diff_drive_tracking.studies.harness.RunCollector` feeds it from subscriptions, and
:func:`analyze_bag` feeds it from a bag, so both report the same numbers from the same
messages.

A run that recorded its wheels (``joint_states``: the simulator's, or a base driver's) also
gives their rates and torques, and with the ground truth the slip: each wheel's rate times
its nominal radius against the ground speed where it touches the floor.

The actual pose is the ground truth when the run has it (simulation), else the odometry (a
real base). The reference is taken at every such stamp inside the reference's time span
(exactly, in lockstep, where the stamps coincide); times are counted from the first
reference sample, the trajectory's own clock, as in the scenario files.
"""

from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import yaml

from . import bag
from ..boundary import conversions as conv
from ..core.laws import Law, LAW_LABELS
from ..core.metrics import error_components, ErrorComponents, tracking_metrics, TrackingMetrics
from ..core.model import DiffDriveGeometry, Pose2D, Twist2D
from ..core.scenario import Scenario, scenario_from_dict, ScenarioError
from ..core.supervision import references_at
from ..core.trajectories import ReferenceSample

# topic roles, longest first: a topic takes the first role its name ends with
ROLES = ('reference/odom', 'reference/accel', 'reference/path', 'ground_truth',
         'tracking_error', 'joint_states', 'cmd_vel', 'odom', 'clock')


# the message types each role may have
ODOMETRY = ('nav_msgs/msg/Odometry',)
ROLE_TYPES = {
    'reference/odom': ODOMETRY, 'ground_truth': ODOMETRY, 'odom': ODOMETRY,
    'reference/accel': ('geometry_msgs/msg/AccelStamped',),
    'reference/path': ('nav_msgs/msg/Path',),
    'tracking_error': ('std_msgs/msg/Float64MultiArray',),
    'cmd_vel': ('geometry_msgs/msg/Twist', 'geometry_msgs/msg/TwistStamped'),
    'clock': ('rosgraph_msgs/msg/Clock',),
    'joint_states': ('sensor_msgs/msg/JointState',),
}

# the roles RunRecord takes (the clock and the Path add nothing to the metrics)
RECORD_ROLES = ('reference/odom', 'reference/accel', 'ground_truth', 'tracking_error',
                'cmd_vel', 'odom', 'joint_states')
WHEEL_JOINTS = ('left_wheel_joint', 'right_wheel_joint')   # the simulator's names


def topic_role(topic: str) -> Optional[str]:
    """Return the role of a topic by the end of its name (``/robot/odom`` is odometry)."""
    name = topic.strip('/')
    for role in ROLES:
        if name == role or name.endswith('/' + role):
            return role
    return None


def aligned(stamps: np.ndarray, poses: np.ndarray, references: List[ReferenceSample]
            ) -> Tuple[np.ndarray, np.ndarray, List[ReferenceSample]]:
    """
    Pair each actual pose inside the reference's time span with the reference at its stamp.

    :param stamps: stamps of the actual poses [s], shape (n,)
    :param poses: actual poses (x, y, theta), shape (n, 3)
    :param references: the received reference samples, oldest first
    :return: trajectory times [s] (from the first reference sample), the poses kept, and
        the reference at each
    """
    start, end = references[0].t, references[-1].t
    keep = (stamps >= start) & (stamps <= end)
    stamps, poses = stamps[keep], poses[keep]
    return stamps - start, poses, references_at(references, stamps)


def run_metrics(stamps: np.ndarray, poses: np.ndarray,
                references: List[ReferenceSample], *,
                window_start: Optional[float] = None) -> TrackingMetrics:
    """
    Compute a run's metrics from the actual poses and the received reference.

    :param stamps: stamps of the actual poses [s], shape (n,)
    :param poses: actual poses (x, y, theta), shape (n, 3)
    :param references: the received reference samples, oldest first
    :param window_start: leave out what comes before this trajectory time [s]
    :raises ValueError: if no pose lies inside the reference's time span
    """
    t, poses, refs = aligned(stamps, poses, references)
    return tracking_metrics(t, poses[:, 0], poses[:, 1], poses[:, 2],
                            np.array([r.x for r in refs]), np.array([r.y for r in refs]),
                            np.array([r.heading for r in refs]), window_start=window_start)


@dataclass
class RunRecord:
    """The messages of one run that its metrics and figures need, keyed by stamp [ns]."""

    truth: Dict[int, Pose2D] = field(default_factory=dict)
    odometry: Dict[int, Pose2D] = field(default_factory=dict)
    references: Dict[int, ReferenceSample] = field(default_factory=dict)
    commands: Dict[int, Twist2D] = field(default_factory=dict)   # stamp, else receive time
    errors: Dict[float, Dict[str, float]] = field(default_factory=dict)
    # the ground truth's twist, and the wheels: (rate left, right [rad/s], torque left,
    # right [N m]; nan where the message has none)
    ground: Dict[int, Twist2D] = field(default_factory=dict)
    wheels: Dict[int, Tuple[float, float, float, float]] = field(default_factory=dict)
    wheel_joints: Tuple[str, str] = WHEEL_JOINTS    # the wheels' joint names, left, right
    refused: int = 0          # messages that could not be used (NaN, Inf)
    unnamed_wheels: int = 0   # joint_states that named no wheels (another robot's joints)
    _assembler: conv.ReferenceAssembler = field(default_factory=conv.ReferenceAssembler)

    def add(self, role: str, msg, receive_ns: Optional[int] = None) -> None:
        """
        Take one message of a topic of the given role (see :data:`ROLES`).

        :param receive_ns: its receive time [ns]; the key of an unstamped command
        """
        try:
            if role == 'ground_truth':
                stamp = conv.header_stamp_nanoseconds(msg)
                self.truth[stamp] = conv.pose_from_odometry(msg)
                self.ground[stamp] = conv.twist_from_odometry(msg)
            elif role == 'odom':
                self.odometry[conv.header_stamp_nanoseconds(msg)] = conv.pose_from_odometry(msg)
            elif role in ('reference/odom', 'reference/accel'):
                sample = self._assembler.add(role.split('/')[1], msg)
                if sample is not None:
                    self.references[conv.seconds_to_nanoseconds(sample.t)] = sample
            elif role == 'cmd_vel':
                stamp = conv.command_stamp_nanoseconds(msg)
                key = stamp if stamp is not None else receive_ns
                if key is not None:
                    self.commands[key] = conv.twist_from_command(msg)
            elif role == 'tracking_error':
                values = conv.tracking_error_from_message(msg)
                self.errors[values['stamp']] = values
            elif role == 'joint_states':
                names = self._wheel_names(list(msg.name))
                if names is None:
                    self.unnamed_wheels += 1
                    return
                joints = conv.wheels_from_joint_state(msg, names)
                (_, rate_l, torque_l), (_, rate_r, torque_r) = (joints[n] for n in names)
                self.wheels[conv.header_stamp_nanoseconds(msg)] = (rate_l, rate_r, torque_l,
                                                                   torque_r)
        except conv.MessageError:
            self.refused += 1

    def _wheel_names(self, names: List[str]) -> Optional[Tuple[str, str]]:
        """Return the wheels' joints in ``names``: as configured, else the one left and right."""
        if all(name in names for name in self.wheel_joints):
            return self.wheel_joints
        left = [name for name in names if 'left' in name.lower()]
        right = [name for name in names if 'right' in name.lower()]
        return (left[0], right[0]) if len(left) == 1 and len(right) == 1 else None

    @property
    def source(self) -> str:
        """Return where the actual pose comes from: 'ground_truth' or 'odometry'."""
        return 'ground_truth' if self.truth else 'odometry'

    def actual(self) -> Tuple[np.ndarray, np.ndarray]:
        """Return the actual poses: stamps [s] (n,) and (x, y, theta) (n, 3), by stamp."""
        poses = self.truth or self.odometry
        stamps = sorted(poses)
        return (np.array(stamps, dtype=float) / conv.NANOSECONDS,
                np.array([poses[s] for s in stamps], dtype=float).reshape(-1, 3))

    def reference_samples(self) -> List[ReferenceSample]:
        """Return the reference samples, oldest first."""
        return [self.references[s] for s in sorted(self.references)]

    def metrics(self, window_start: Optional[float] = None) -> TrackingMetrics:
        """
        Compute the run's metrics: the actual pose against the reference (eq. 17).

        :param window_start: leave out what comes before this trajectory time [s] (the
            steady state after a start-up transient)
        :raises ValueError: if the run has no reference or no pose inside its span
        """
        references = self.reference_samples()
        if not references:
            msg = 'the run has no reference samples (reference/odom + reference/accel)'
            raise ValueError(msg)
        stamps, poses = self.actual()
        return run_metrics(stamps, poses, references, window_start=window_start)

    def errors_over_time(self) -> Tuple[np.ndarray, ErrorComponents]:
        """Return trajectory times [s] and the error of the actual pose at each (figures)."""
        references = self.reference_samples()
        if not references:
            return np.zeros(0), error_components(*[np.zeros(0)] * 6)
        t, poses, refs = aligned(*self.actual(), references)
        return t, error_components(poses[:, 0], poses[:, 1], poses[:, 2],
                                   np.array([r.x for r in refs]),
                                   np.array([r.y for r in refs]),
                                   np.array([r.heading for r in refs]))

    def positions_over_time(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return trajectory times [s], the actual (x, y) and the reference (x, y) at each."""
        references = self.reference_samples()
        if not references:
            return np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2))
        t, poses, refs = aligned(*self.actual(), references)
        return t, poses[:, :2], np.array([[r.x, r.y] for r in refs], dtype=float).reshape(-1, 2)

    def commands_over_time(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return trajectory times [s], v [m/s] and omega [rad/s] of the commands."""
        references = self.reference_samples()
        stamps = sorted(self.commands)
        if not references or not stamps:
            return np.zeros(0), np.zeros(0), np.zeros(0)
        start, end = references[0].t, references[-1].t
        t = np.array(stamps, dtype=float) / conv.NANOSECONDS
        keep = (t >= start) & (t <= end)
        v = np.array([self.commands[s].v for s in stamps])
        omega = np.array([self.commands[s].omega for s in stamps])
        return t[keep] - start, v[keep], omega[keep]

    def wheels_over_time(self, geometry: DiffDriveGeometry
                         ) -> Optional[Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
        """
        Return the wheels over the run, None if it recorded none (or no reference).

        :param geometry: the nominal geometry: the radius and track the slip is taken with
        :return: trajectory times [s] (n,), torques [N m] (n, 2; nan where not reported),
            and each wheel's rate times the nominal radius and the ground speed where it
            touches the floor [m/s] (n, 2 each; the latter nan without the ground truth),
            left then right
        """
        references = self.reference_samples()
        if not self.wheels or not references:
            return None
        stamps = sorted(self.wheels)
        t = np.array(stamps, dtype=float) / conv.NANOSECONDS
        keep = (t >= references[0].t) & (t <= references[-1].t)
        values = np.array([self.wheels[s] for s in stamps], dtype=float)[keep]
        t = t[keep]
        rolled = values[:, :2] * geometry.wheel_radius
        ground = np.full_like(rolled, np.nan)
        if self.ground:
            truth = sorted(self.ground)
            truth_t = np.array(truth, dtype=float) / conv.NANOSECONDS
            v = np.interp(t, truth_t, [self.ground[s].v for s in truth])
            omega = np.interp(t, truth_t, [self.ground[s].omega for s in truth])
            half = 0.5 * geometry.track_width * omega
            ground = np.column_stack([v - half, v + half])
        return t - references[0].t, values[:, 2:], rolled, ground

    def last_error(self) -> Optional[Dict[str, float]]:
        """Return the controller's last published tracking error, if any."""
        return self.errors[max(self.errors)] if self.errors else None

    def actuators(self) -> Optional[Tuple[Tuple[float, float], Tuple[float, float]]]:
        """
        Return the dead time and lag [s] the controller used, first and last, if it said.

        None for a bag whose tracking_error does not carry them (an older controller).
        """
        if not self.errors:
            return None
        first, last = self.errors[min(self.errors)], self.errors[max(self.errors)]
        if 'actuator_dead_time' not in first or 'actuator_dead_time' not in last:
            return None
        return tuple((e['actuator_dead_time'], e['actuator_time_constant'])
                     for e in (first, last))


# --- bags -------------------------------------------------------------------------------

@dataclass(frozen=True)
class BagRun:
    """An analysed bag: what ran, and what was measured."""

    path: Path
    scenario: Optional[str]            # scenario name, if the recorder was told
    law: Optional[Law]
    event_times: Tuple[float, ...]     # [s] disturbance onsets, from the embedded scenario
    record: RunRecord
    metrics: TrackingMetrics
    counts: Dict[str, int]             # messages per topic
    geometry: Optional[DiffDriveGeometry] = None   # the base, from the embedded scenario
    lost_messages: str = ''            # what the recorder says the middleware lost, if any
    torque_limit: Optional[float] = None   # [N m] per wheel, of a physics base the bag names

    @property
    def label(self) -> str:
        """Return a short name of the run: scenario and law, else the bag's name."""
        if self.scenario and self.law:
            return f'{self.scenario} {LAW_LABELS[self.law]}'
        return self.path.name


def _embedded_scenario(custom: Dict[str, str]) -> Optional[Scenario]:
    """Return the scenario the recorder kept in the bag, None if none or unreadable."""
    text = custom.get('scenario_yaml')
    if not text:
        return None
    try:
        return scenario_from_dict(yaml.safe_load(text), source='bag')
    except (ScenarioError, yaml.YAMLError):
        return None


def analyze_bag(path) -> BagRun:
    """
    Read a bag and compute its run's metrics with :class:`RunRecord`.

    :raises bag.BagError: if the bag cannot be read, or holds no usable run
    """
    info = bag.bag_info(path)
    scenario = _embedded_scenario(info.custom_data)
    physics = scenario.physics if scenario is not None and scenario.physics.physical else None
    record = RunRecord(wheel_joints=(physics.left_joint, physics.right_joint)
                       if physics is not None else WHEEL_JOINTS)
    roles = {topic: topic_role(topic) for topic in info.topics}
    used = [topic for topic, role in roles.items() if role in RECORD_ROLES]
    for topic in used:
        expected = ROLE_TYPES[roles[topic]]
        if info.topics[topic].msgtype not in expected:
            msg = (f'bag {str(info.path)!r}: topic {topic!r} has type '
                   f'{info.topics[topic].msgtype or "(none)"}; as the {roles[topic]} topic '
                   f'it must be {" or ".join(expected)}')
            raise bag.BagError(msg)
    if any(roles[topic] == 'ground_truth' and info.topics[topic].count for topic in used):
        # the actual pose is the ground truth: the odometry would only be decoded
        used = [topic for topic in used if roles[topic] != 'odom']
    for topic, msgtype, log_time, data in bag.read_messages(info.path, used):
        try:
            message = bag.deserialize(data, msgtype, topic)
        except bag.BagError as error:
            raise bag.BagError(f'bag {str(info.path)!r}: {error}') from None
        record.add(roles[topic], message, log_time)
    try:
        metrics = record.metrics()
    except ValueError as error:
        msg = f'bag {str(info.path)!r}: no run to analyse: {error}'
        raise bag.BagError(msg) from None
    law_text = info.custom_data.get('law')
    return BagRun(info.path, info.custom_data.get('scenario'),
                  Law(law_text) if law_text in {law.value for law in Law} else None,
                  scenario.disturbances.event_times if scenario else (), record, metrics,
                  {name: topic.count for name, topic in info.topics.items()},
                  scenario.robot if scenario else None, info.custom_data.get('lost_messages', ''),
                  physics.wheel_torque_limit if physics is not None else None)


def format_runs(runs: Sequence[BagRun]) -> str:
    """Return analysed runs as one table: RMSE per axis (eq. 17), position, max, heading."""
    table = [f'{"run":<28}{"rmse x":>9}{"rmse y":>9}{"position":>10}{"max":>9}'
             f'{"heading":>9}']
    for run in runs:
        m = run.metrics
        table.append(f'{run.label:<28}{m.rmse_x:>9.4f}{m.rmse_y:>9.4f}'
                     f'{m.rmse_position:>10.4f}{m.max_position_error:>9.4f}'
                     f'{m.rmse_heading:>9.4f}')
    return '\n'.join(table) + '\n(metres, radians; eq. 17 per axis)'
