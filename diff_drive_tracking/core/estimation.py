"""
The state the law works on: a filtered pose and a speed consistent with it, predicted ahead.

The paper's law takes X = [x, xdot, y, ydot] (eq. 9). On a real base the pose and the
speed come from different places: the speed from the wheel encoders, the pose from the
same encoders (dead reckoning) or from a localization source. When the wheels slip or their
radius is not the model's, the encoder speed is not the speed at which the pose moves, and
the velocity term k2 (xdot_d - xdot) of eq. (12) then holds a steady position error of
about (speed error) k2 / k1 along the track. Two parts remove that:

- :class:`SpeedScaleFilter`, an extended Kalman filter on [x, y, theta, s_v, s_w]. It
  dead-reckons with the measured twist scaled by s_v and s_w (how fast the base really
  moves per unit of reported speed), and corrects with every pose measurement. The scales
  are what makes the pose move as measured; the speed it gives for X is s_v times the
  measured speed, so X agrees with the pose. A pose that jumps beyond the innovation gate
  (the robot was pushed or re-localized) resets the pose and keeps the scales. Poses that
  arrive late (localization latency) are fused at the instant they describe, and the
  twists since then are replayed.
- :func:`predict`, the latency compensation: the state at the odometry stamp is moved
  forward to the instant the new command will act (now plus the actuator dead time),
  using the commands already sent, through a first-order model of the wheels' lag.

:class:`EstimatorConfig` says which source the law's speed comes from: ``odometry`` (the
paper: the measured twist), ``estimate`` (the filter) or ``commanded`` (the last command).
"""

from collections import deque
from dataclasses import dataclass
import math
from typing import Deque, List, NamedTuple, Optional, Sequence, Tuple

import numpy as np

from .model import Pose2D, Twist2D, unicycle_step, wrap_angle
from .schema import check_fields, parameter

SPEED_SOURCES = ('odometry', 'estimate', 'commanded')
POSE_SOURCES = ('odometry', 'localization')
HISTORY = 200           # filter states kept for late poses (4 s at 50 Hz)
PREDICTION_STEP = 0.005  # [s] longest integration step of the latency prediction


@dataclass(frozen=True)
class EstimatorConfig:
    """What the law's state is made of; the defaults are the paper's (raw odometry)."""

    # the paper's state (raw odometry); the node's defaults for a real base are
    # core.defaults' REAL_BASE. Each field states its range and meaning once
    speed_source: str = parameter(
        'odometry', 'Where the speed in X (eq. 9) comes from: estimate (a filter that makes '
        'it agree with the pose; wheel odometry that slips or has a wrong wheel radius '
        'otherwise holds a steady position error), odometry (the raw twist, the paper) or '
        'commanded (the last command).', choices=SPEED_SOURCES)
    pose_source: str = parameter(
        'odometry', 'Where the pose comes from: odometry, or localization '
        '(geometry_msgs/PoseWithCovarianceStamped on "localization", e.g. AMCL or motion '
        'capture, fused with the odometry twist, late poses at their own stamp). With '
        'localization the robot holds still until the first pose.', choices=POSE_SOURCES,
        read_only=True)
    latency_compensation: bool = parameter(
        False, 'Predict the state from the odometry stamp to when the new command acts '
        '(now plus actuator_dead_time) with the commands already sent; off, the command '
        'answers a state that is already old.')
    actuator_dead_time: float = parameter(
        0.0, 'Command dead time of the base [s] (bus, firmware); the prediction looks this '
        'far ahead. Too large overshoots.', 0.0, 1.0, unit='s')
    actuator_time_constant: float = parameter(
        0.0, "First-order lag of the base's speed [s], as the prediction models it.", 0.0,
        2.0, unit='s')
    actuator_identification: bool = parameter(
        False, 'With latency_compensation: identify the dead time and the lag from the '
        'commands sent and the odometry while tracking, starting from actuator_dead_time '
        'and actuator_time_constant and moving from them at most 50 ms/s and 100 ms/s, '
        'within [0, 0.3] s and [0, 0.5] s (the values in force are on /diagnostics and '
        'tracking_error); off, the configured values hold.')
    # the speed-scale filter (speed_source estimate, pose_source localization)
    scale_drift: float = parameter(
        0.01, 'How fast the speed scales may change [1/sqrt(s)]; too small and a changing '
        'slip is followed slowly, too large and noise moves them.', 0.0, 10.0,
        unit='1/sqrt(s)', group='estimator')
    initial_scale_std: float = parameter(
        0.2, 'Prior spread of the speed scales around 1.', 0.0, 10.0, group='estimator')
    pose_std: float = parameter(
        0.01, 'Pose noise [m] assumed when a message has no covariance.', 0.0, 100.0,
        unit='m', group='estimator')
    heading_std: float = parameter(
        0.01, 'Heading noise [rad] assumed when a message has no covariance.', 0.0, 10.0,
        unit='rad', group='estimator')
    twist_std: float = parameter(
        0.01, 'Twist noise [m/s, rad/s] assumed when a message has no covariance.', 0.0,
        100.0, unit='m/s, rad/s', group='estimator')
    slip_std: float = parameter(
        0.002, 'Unmodelled pose wander [m/sqrt(s)].', 0.0, 10.0, unit='m/sqrt(s)',
        group='estimator')
    gate: float = parameter(
        8.0, 'A pose further than this many standard deviations from the prediction resets '
        'the pose (a push, a re-localization).', 1.0, 1e3, group='estimator')
    max_dead_reckoning: float = parameter(
        1.0, 'pose_source localization: once the robot has travelled this far [m] on '
        'odometry alone since the last pose (localization stopped, or lost), it is stopped '
        'until a pose comes. AMCL publishes only after update_min_d of travel: keep this '
        'above it.', 0.0, 1e6, exclusive_minimum=True, unit='m', group='estimator')

    def __post_init__(self):
        check_fields(self)

    @property
    def filtered(self) -> bool:
        """Return whether the law's pose and speed come from the filter."""
        return self.speed_source == 'estimate' or self.pose_source == 'localization'


class Estimate(NamedTuple):
    """The filter's state at one instant."""

    t: float              # [s]
    pose: Pose2D
    scale_v: float        # true speed / reported speed
    scale_omega: float    # true yaw rate / reported yaw rate


def _variances(given: Optional[Sequence[float]], stds: Sequence[float]) -> np.ndarray:
    """Use a message's variances when it gives usable ones, else the configured ones."""
    if given is not None and all(math.isfinite(v) and v > 0.0 for v in given):
        return np.array(given, dtype=float)
    return np.array(stds, dtype=float) ** 2


class _Entry(NamedTuple):
    t: float
    state: np.ndarray      # [x, y, theta, s_v, s_w]
    cov: np.ndarray        # 5x5
    twist: Twist2D         # reported twist used from this instant on
    twist_var: np.ndarray  # (2,)


class SpeedScaleFilter:
    """EKF on [x, y, theta, s_v, s_w] (see the module doc)."""

    def __init__(self, config: EstimatorConfig):
        self.config = config
        self._history: Deque[_Entry] = deque(maxlen=HISTORY)
        self.resets = 0     # poses that jumped beyond the gate

    @property
    def started(self) -> bool:
        """Return whether a first pose has been taken."""
        return bool(self._history)

    @property
    def finite(self) -> bool:
        """Return whether the newest state and its covariance are finite numbers."""
        e = self._history[-1]
        return bool(np.isfinite(e.state).all() and np.isfinite(e.cov).all())

    @property
    def estimate(self) -> Estimate:
        """Return the newest state of the filter (call after the first pose)."""
        e = self._history[-1]
        return Estimate(e.t, Pose2D(e.state[0], e.state[1], e.state[2]), e.state[3],
                        e.state[4])

    def speed(self, reported: Twist2D) -> Twist2D:
        """Return the true twist the filter sees behind a reported one."""
        e = self._history[-1]
        return Twist2D(e.state[3] * reported.v, e.state[4] * reported.omega)

    # --- the filter steps -----------------------------------------------------------------

    def _predict(self, state: np.ndarray, cov: np.ndarray, twist: Twist2D,
                 twist_var: np.ndarray, dt: float) -> Tuple[np.ndarray, np.ndarray]:
        x, y, theta, sv, sw = state
        v, w = twist
        pose = unicycle_step(Pose2D(x, y, theta), Twist2D(sv * v, sw * w), dt)
        mid = theta + 0.5 * sw * w * dt
        c, s = math.cos(mid), math.sin(mid)
        jac = np.eye(5)
        jac[0, 2], jac[1, 2] = -sv * v * dt * s, sv * v * dt * c
        jac[0, 3], jac[1, 3] = v * dt * c, v * dt * s
        jac[0, 4], jac[1, 4] = (-sv * v * dt * s * 0.5 * w * dt, sv * v * dt * c * 0.5 * w * dt)
        jac[2, 4] = w * dt
        noise_in = np.array([[sv * dt * c, 0.0], [sv * dt * s, 0.0], [0.0, sw * dt],
                             [0.0, 0.0], [0.0, 0.0]])
        q = noise_in @ np.diag(twist_var) @ noise_in.T
        drift = self.config.scale_drift ** 2 * dt
        slip = self.config.slip_std ** 2 * dt
        q += np.diag([slip, slip, 0.0, drift, drift])
        new = np.array([pose.x, pose.y, theta + sw * w * dt, sv, sw])
        return new, jac @ cov @ jac.T + q

    def _correct(self, state: np.ndarray, cov: np.ndarray, pose: Pose2D,
                 var: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        innovation = np.array([pose.x - state[0], pose.y - state[1],
                               wrap_angle(pose.theta - state[2])])
        s = cov[:3, :3] + np.diag(var)
        s_inv = np.linalg.inv(s)
        if float(innovation @ s_inv @ innovation) > self.config.gate ** 2:
            # a jump (a push, a re-localization): take the pose, keep the scales
            self.resets += 1
            new = state.copy()
            new[:3] = (pose.x, pose.y, pose.theta)
            fresh = np.zeros((5, 5))
            fresh[:3, :3] = np.diag(var)
            fresh[3:, 3:] = cov[3:, 3:]
            return new, fresh
        gain = cov[:, :3] @ s_inv
        new = state + gain @ innovation
        keep = np.eye(5)
        keep[:, :3] -= gain
        # Joseph form: stays symmetric and positive
        new_cov = keep @ cov @ keep.T + gain @ np.diag(var) @ gain.T
        return new, new_cov

    # --- inputs ---------------------------------------------------------------------------

    def add_odometry(self, t: float, pose: Optional[Pose2D], twist: Twist2D,
                     pose_var: Optional[Sequence[float]] = None,
                     twist_var: Optional[Sequence[float]] = None) -> None:
        """
        Take one odometry message: its twist moves the filter to t, its pose corrects it.

        :param t: the message stamp [s]
        :param pose: its pose, or None when the pose comes from elsewhere (localization)
        :param twist: its twist (v, omega), as the base reports it
        :param pose_var: its pose variances (x, y, yaw), None or non-positive: configured
        :param twist_var: its twist variances (v, omega), likewise
        """
        c = self.config
        t_var = _variances(twist_var, (c.twist_std, c.twist_std))
        if not self._history:
            if pose is None:
                return      # nothing to start from until a first pose arrives
            state = np.array([pose.x, pose.y, pose.theta, 1.0, 1.0])
            cov = np.diag([*_variances(pose_var, (c.pose_std, c.pose_std, c.heading_std)),
                           c.initial_scale_std ** 2, c.initial_scale_std ** 2])
            self._history.append(_Entry(t, state, cov, twist, t_var))
            return
        last = self._history[-1]
        if t <= last.t:
            return      # not newer: nothing to do
        # the twist of a message describes the period that led to it
        state, cov = self._predict(last.state, last.cov, twist, t_var, t - last.t)
        if pose is not None:
            p_var = _variances(pose_var, (c.pose_std, c.pose_std, c.heading_std))
            state, cov = self._correct(state, cov, pose, p_var)
        self._history.append(_Entry(t, state, cov, twist, t_var))

    def add_pose(self, t: float, pose: Pose2D,
                 variance: Optional[Sequence[float]] = None) -> None:
        """
        Fuse a pose that describes instant t [s], also one older than the newest state.

        The states since t are recomputed from the twists they were predicted with.
        """
        c = self.config
        var = _variances(variance, (c.pose_std, c.pose_std, c.heading_std))
        if not self._history:
            state = np.array([pose.x, pose.y, pose.theta, 1.0, 1.0])
            cov = np.diag([*var, c.initial_scale_std ** 2, c.initial_scale_std ** 2])
            self._history.append(_Entry(t, state, cov, Twist2D(0.0, 0.0), var[:2] * 0.0))
            return
        entries = list(self._history)
        index = next((i for i in range(len(entries) - 1, -1, -1) if entries[i].t <= t), None)
        if index is None:
            return      # older than everything kept: too late to use
        base = entries[index]
        later = entries[index + 1:]
        # the twist that moved the filter from base towards the next state
        twist, t_var = (later[0].twist, later[0].twist_var) if later else \
            (base.twist, base.twist_var)
        state, cov = base.state, base.cov
        if t > base.t:
            state, cov = self._predict(state, cov, twist, t_var, t - base.t)
        state, cov = self._correct(state, cov, pose, var)
        rebuilt: List[_Entry] = [_Entry(t, state, cov, twist, t_var)]
        for entry in later:
            previous = rebuilt[-1]
            state, cov = self._predict(previous.state, previous.cov, entry.twist,
                                       entry.twist_var, entry.t - previous.t)
            rebuilt.append(_Entry(entry.t, state, cov, entry.twist, entry.twist_var))
        for _ in range(len(entries) - index - 1):
            self._history.pop()
        self._history.extend(rebuilt)


class CommandRecord(NamedTuple):
    """A command as the controller sent it."""

    t: float           # [s] when it was sent (controller clock)
    command: Twist2D


def _unseen(commands: Sequence[CommandRecord], dead: float,
            t_from: float) -> List[CommandRecord]:
    """Return the commands that act after t_from, oldest first (they are the last sent)."""
    unseen = []
    for record in reversed(commands):
        if record.t + dead <= t_from + 1e-12:
            break
        unseen.append(record)
    unseen.reverse()
    return unseen


def predict(pose: Pose2D, reported: Twist2D, t_from: float, t_to: float,
            commands: Sequence[CommandRecord], config: EstimatorConfig,
            scale: Tuple[float, float] = (1.0, 1.0),
            actuators: Optional[Tuple[float, float]] = None,
            gains: Tuple[float, float] = (1.0, 1.0)) -> Tuple[Pose2D, Twist2D]:
    """
    Move a measured state from t_from to t_to [s] with the commands already sent.

    The measurement already shows what the commands acting before t_from did; only those
    that start acting after it (sent less than ``actuator_dead_time`` before t_from, or
    later) change the speed: it relaxes from the reported one towards each such command
    (times ``gains``: what the odometry will report of it) with ``actuator_time_constant``
    (at once when 0). The true speed is the reported one
    times ``scale`` (the filter's speed scales); the pose integrates the true speed along
    exact arcs, in steps of at most PREDICTION_STEP.

    :param pose: the pose at t_from
    :param reported: the reported twist at t_from (what the wheels do)
    :param t_from: the measurement's instant [s]
    :param t_to: the instant the next command will act [s]
    :param commands: the commands sent, in the order sent (their times increasing)
    :param config: dead time and time constant of the base
    :param scale: (s_v, s_w), true over reported speed
    :param actuators: (dead time, time constant) [s] in force instead of the configured
        ones (identified while tracking)
    :param gains: what the odometry reports of a command held long enough, per unit of
        it (v, omega): 1 for wheel odometry, the slip where the twist is the ground's
    :return: the pose and the reported twist at t_to
    """
    t, wheels = t_from, reported
    if actuators is None:
        tau, dead = config.actuator_time_constant, config.actuator_dead_time
    else:
        dead, tau = actuators
    unseen = _unseen(commands, dead, t_from)
    times = [c.t + dead for c in unseen]     # when each acts, in order
    acting, index = None, 0     # the command acting at t; the next one to act
    while t < t_to - 1e-12:
        # one pass over the commands for the whole prediction, not one per step (at 1 kHz
        # with a dead time of 0.1 s, a hundred steps each scanning a hundred commands)
        while index < len(times) and times[index] <= t + 1e-12:
            sent = unseen[index].command
            acting, index = Twist2D(gains[0] * sent.v, gains[1] * sent.omega), index + 1
        t_next = min(t_to, t + PREDICTION_STEP)
        if index < len(times):
            t_next = min(t_next, times[index])
        dt = t_next - t
        target = acting if acting is not None else wheels
        if tau > 0.0:
            decay = math.exp(-dt / tau)
            mean = Twist2D(*(g + (w - g) * tau / dt * (1.0 - decay)
                             for w, g in zip(wheels, target)))
            wheels = Twist2D(*(g + (w - g) * decay for w, g in zip(wheels, target)))
        else:
            mean = wheels = target
        pose = unicycle_step(pose, Twist2D(scale[0] * mean.v, scale[1] * mean.omega), dt)
        t = t_next
    return pose, wheels
