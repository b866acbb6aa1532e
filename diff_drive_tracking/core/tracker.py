"""
One control cycle of the controller node, without ROS: supervision, state, law.

:class:`Tracker` keeps what persists between cycles (the law's memory, for the paper's law
the speed integrator of eq. 16; the state estimate; the commands sent lately; the last
command; the running RMSE) and turns the latest inputs into one command, the same way for
every law of :mod:`.laws`:

1. :func:`.supervision.input_status` decides whether to track;
2. if tracking, the law's state is formed (:mod:`.estimation`): the measured pose and
   speed as they come (the paper), or the filtered pose with a speed consistent with it,
   and, with latency compensation, moved forward to the instant the command will act;
3. the reference is taken at that instant (:func:`.supervision.reference_at`) and the
   configured law (:func:`.laws.make_law`) runs one step;
4. at the end of the trajectory :func:`.supervision.ramp_to_rest` brings the robot to
   rest; on any other status the command is zero and the law starts afresh from the
   measured state when tracking resumes.

The tracking error and its running RMSE are those of the measured odometry against the
reference at the odometry stamp, whatever the law's state is made of.
"""

from collections import deque
from dataclasses import dataclass, field
import math
from typing import Any, Callable, Deque, NamedTuple, Optional, Sequence, Tuple

import numpy as np

from .demand import DemandCheck
from .estimation import CommandRecord, predict, SpeedScaleFilter
from .laws import ControllerConfig, make_law, MeasuredState, Preview, TrackingLaw
from .metrics import error_components, ErrorComponents, RunningRmse
from .model import Pose2D, Twist2D
from .online_identification import OnlineIdentifier
from .supervision import input_status, ramp_to_rest, reference_at, Status
from .trajectories import ReferenceSample

COMMAND_HISTORY = 2.0   # [s] commands kept for the latency prediction


def _finite(*values: float) -> bool:
    """Return whether every value is a finite number."""
    return all(map(math.isfinite, values))


class Odometry(NamedTuple):
    """A valid odometry sample."""

    stamp: float            # [s]
    state: MeasuredState
    omega: float = 0.0      # [rad/s] the reported yaw rate
    pose_variance: Optional[Tuple[float, float, float]] = None   # from the message
    twist_variance: Optional[Tuple[float, float]] = None


class CycleOutput(NamedTuple):
    """What one cycle decided."""

    command: Twist2D
    status: Status
    error: Optional[ErrorComponents]    # None unless tracking
    reference: Optional[ReferenceSample] = None   # at the odometry stamp, when tracking


class Ready(NamedTuple):
    """What a configuration decides for every cycle, worked out once (the hot path)."""

    config: ControllerConfig
    law: TrackingLaw
    filtered: bool              # the law's state comes from the filter
    as_measured: bool           # the law's state is the odometry as it is (the paper's)
    max_dead_reckoning: float   # [m]
    previews: bool = False      # the law looks ahead (it is given a Preview)

    @classmethod
    def of(cls, config: ControllerConfig) -> 'Ready':
        """Return what ``config`` decides."""
        est = config.estimator
        as_measured = not (est.filtered or est.latency_compensation or
                           est.speed_source == 'commanded')
        law = make_law(config)
        return cls(config, law, est.filtered, as_measured, est.max_dead_reckoning,
                   getattr(law, 'previews', False))


@dataclass
class Tracker:
    """The controller's state between cycles."""

    config: ControllerConfig
    period: float                   # [s] nominal control period
    timeout: float                  # [s] input timeout
    memory: Optional[Any] = None    # the law's memory; None until tracking (re)starts
    command: Twist2D = Twist2D(0.0, 0.0)
    last_stamp: Optional[float] = None
    rmse: RunningRmse = field(default_factory=RunningRmse)
    commands: Deque[CommandRecord] = field(default_factory=deque)
    estimator: Optional[SpeedScaleFilter] = None
    _observed: Optional[float] = None   # stamp of the last odometry given to the filter
    identifier: Optional[OnlineIdentifier] = None   # actuator_identification: in force
    demand: DemandCheck = field(default_factory=DemandCheck)   # what the reference asked
    dead_reckoned: float = 0.0          # [m] odometry travel since the last localization pose
    _ready: Optional['Ready'] = None    # what ``config`` decides, built again when it changes

    # --- inputs ---------------------------------------------------------------------------

    def _filter(self) -> SpeedScaleFilter:
        """Return the state estimate, made when first needed (the current odometry is fed)."""
        if self.estimator is None:
            self.estimator = SpeedScaleFilter(self.config.estimator)
            self._observed = None
        elif self.estimator.config is not self.config.estimator:
            # retuned (a parameter change): the state stays, the new noise acts from now on
            self.estimator.config = self.config.estimator
        return self.estimator

    def reconfigure(self, config: ControllerConfig, timeout: Optional[float] = None) -> None:
        """
        Take a new configuration (a run-time parameter change) between two cycles.

        What the next cycle needs stays usable: the state estimate keeps its state under
        new noise settings, and is dropped when the law's state stops coming from it (so
        that switching it on again starts from the odometry of then, not from a stale
        estimate); the law's memory is kept for the same law, and for another law (whose
        memory has another shape) tracking starts afresh from the measured state.

        :param config: the new configuration
        :param timeout: the new input timeout [s], None to keep it
        """
        old = self.config
        self.config = config
        if timeout is not None:
            self.timeout = timeout
        self._adopt(old)

    def _adopt(self, old: ControllerConfig) -> None:
        """Carry the state kept under ``old`` over to ``self.config`` (see reconfigure)."""
        if old.law is not self.config.law:
            self.memory = None
        est, before = self.config.estimator, old.estimator
        if not (est.actuator_identification and est.latency_compensation):
            self.identifier = None
        elif self.identifier is not None and (
                (est.actuator_dead_time, est.actuator_time_constant) !=
                (before.actuator_dead_time, before.actuator_time_constant)):
            # values set now are in force now; what the sums learnt is kept
            self.identifier.configure(est.actuator_dead_time, est.actuator_time_constant)
        if not self.config.estimator.filtered:
            self.estimator, self._observed = None, None
        elif self.estimator is not None and \
                self.estimator.config.pose_source != self.config.estimator.pose_source:
            # poses from elsewhere now: what was fused is of another source
            self.estimator, self._observed = None, None
        if self.estimator is None:
            self.dead_reckoned = 0.0    # the travel since a pose of an estimate now gone
        self._ready = None

    def observe_odometry(self, odometry: Odometry) -> None:
        """Give one odometry message to the state estimate (once per stamp)."""
        if not self.config.estimator.filtered or odometry.stamp == self._observed or \
                not _finite(odometry.stamp, *odometry.state.pose, odometry.state.v,
                            odometry.omega):
            return      # nothing new, or a value no estimate can take (refused)
        from_localization = self.config.estimator.pose_source == 'localization'
        if from_localization and self._observed is not None:
            delta = odometry.stamp - self._observed
            if 0.0 < delta <= self.timeout:
                self.dead_reckoned += abs(odometry.state.v) * delta
        self._observed = odometry.stamp
        self._filtering(lambda f: f.add_odometry(
            odometry.stamp, None if from_localization else odometry.state.pose,
            Twist2D(odometry.state.v, odometry.omega), odometry.pose_variance,
            odometry.twist_variance))

    def observe_fix(self, stamp: float, pose: Pose2D,
                    variance: Optional[Sequence[float]] = None) -> None:
        """Give one localization pose, stamped with the instant it describes [s]."""
        if self.config.estimator.pose_source == 'localization' and _finite(stamp, *pose):
            self._filtering(lambda f: f.add_pose(stamp, pose, variance))
            self.dead_reckoned = 0.0

    def _filtering(self, update: Callable[[SpeedScaleFilter], None]) -> None:
        """
        Run one update of the state estimate; drop the estimate if the update broke it.

        Finite but extreme inputs (a pose of 1e308 m) can overflow the filter's arithmetic:
        the estimate is then dropped rather than left holding NaN, and the next pose starts
        it again (until then the robot is held, as before the first pose).
        """
        estimate = self._filter()
        try:
            with np.errstate(all='ignore'):
                update(estimate)
            broken = estimate.started and not estimate.finite
        except (ValueError, ArithmeticError):     # LinAlgError is a ValueError
            broken = True
        if broken:
            self.estimator, self._observed = None, None

    # --- the cycle ------------------------------------------------------------------------

    def _law_state(self, now: float, odometry: Odometry) -> Tuple[MeasuredState, float]:
        """Return the state the law works on and the instant [s] it belongs to."""
        est = self.config.estimator
        pose, t_state = odometry.state.pose, odometry.stamp
        reported = Twist2D(odometry.state.v, odometry.omega)
        scale = (1.0, 1.0)
        if est.filtered:
            estimate = self._filter().estimate
            pose, t_state = estimate.pose, max(estimate.t, odometry.stamp)
            scale = (estimate.scale_v, estimate.scale_omega)
        if est.latency_compensation:
            dead, tau = self.actuators
            gains = self.identifier.gains if self.identifier is not None else (1.0, 1.0)
            t_target = max(now, t_state) + dead
            pose, reported = predict(pose, reported, t_state, t_target, self.commands, est,
                                     scale, (dead, tau), gains)
            t_state = t_target
        if est.speed_source == 'estimate':
            speed = scale[0] * reported.v
        elif est.speed_source == 'commanded':
            speed = self.command.v
        else:
            speed = reported.v
        return MeasuredState(pose, speed), t_state

    def _prepared(self) -> Ready:
        """Return what the configuration decides, worked out again when it changes."""
        if self._ready is None or self._ready.config is not self.config:
            if self._ready is not None:
                self._adopt(self._ready.config)    # ``config`` was assigned directly
            self._ready = Ready.of(self.config)
        return self._ready

    @property
    def actuators(self) -> Tuple[float, float]:
        """Return the dead time and time constant [s] in force: identified, or configured."""
        if self.identifier is not None:
            return self.identifier.dead_time, self.identifier.time_constant
        est = self.config.estimator
        return est.actuator_dead_time, est.actuator_time_constant

    def _identify(self, odometry: Optional[Odometry]) -> None:
        """Give the identifier the odometry of this cycle (made at the first, when asked)."""
        est = self.config.estimator
        if not (est.actuator_identification and est.latency_compensation) or odometry is None:
            return
        if self.identifier is None:
            self.identifier = OnlineIdentifier(est.actuator_dead_time,
                                               est.actuator_time_constant)
        pose = odometry.state.pose
        if _finite(odometry.stamp, *pose):
            self.identifier.odometry(odometry.stamp, pose.x, pose.y, pose.theta)

    @property
    def in_force(self) -> Optional[ControllerConfig]:
        """Return the configuration the last cycle ran with (None before the first)."""
        return None if self._ready is None else self._ready.config

    def _waiting_for_pose(self) -> bool:
        return self.config.estimator.filtered and not self._filter().started

    def step(self, now: float, odometry: Optional[Odometry],
             references: Sequence[ReferenceSample], end_time: Optional[float], *,
             dt: Optional[float] = None, start_time: Optional[float] = None,
             reference_fn: Optional[Callable[[float], ReferenceSample]] = None,
             trajectory_known: bool = True,
             preview: Optional[Callable[[], Optional[Preview]]] = None) -> CycleOutput:
        """
        Run one cycle and return the command to publish.

        :param now: the controller clock [s]
        :param odometry: the latest valid odometry, None if none yet
        :param references: received reference samples, oldest first
        :param end_time: the last reference stamp [s] if known
        :param start_time: the first reference stamp [s] if known
        :param dt: integration step [s]; None uses the odometry stamp difference when it is
            in (0, timeout], else the nominal period
        :param reference_fn: the whole reference as a function of time (a followed plan);
            when given, ``references`` is not used and the reference is never stale
        :param trajectory_known: False holds zero (a reference stream without its Path)
        :param preview: gives the reference over the trajectory, asked only for a law that
            looks ahead (:attr:`.laws.TrackingLaw.previews`); None, or None from it, gives
            that law the present reference extrapolated (:meth:`.laws.Preview.of_sample`)
        :return: the command, the status and, when tracking, the error at the stamp
        """
        ready = self._prepared()
        if odometry is not None and ready.filtered:
            self.observe_odometry(odometry)
        self._identify(odometry)
        status = self._status(ready, now, odometry, references, end_time, start_time,
                              reference_fn is not None, trajectory_known)
        dt = self._step_length(odometry, dt)
        if status is Status.TRACKING:
            return self._track(ready, now, odometry, references, reference_fn, preview, dt)
        if status is Status.FINISHED:
            self.command = ramp_to_rest(self.command.v, self.config.max_linear_acceleration,
                                        dt)
        else:
            self.command = Twist2D(0.0, 0.0)
        self.memory = None
        self._remember(now, self.command)
        return CycleOutput(self.command, status, None, None)

    def _status(self, ready, now: float, odometry: Optional[Odometry],
                references: Sequence[ReferenceSample], end_time: Optional[float],
                start_time: Optional[float], followed: bool,
                trajectory_known: bool) -> Status:
        """Return what the inputs allow this cycle (:func:`.supervision.input_status`)."""
        if followed:
            reference_stamp = now     # a followed plan is never stale
        else:
            reference_stamp = references[-1].t if references else None
        status = input_status(now, odometry.stamp if odometry else None, reference_stamp,
                              self.timeout, end_time, start_time,
                              trajectory_known=trajectory_known)
        if status is Status.TRACKING and ready.filtered and self._waiting_for_pose():
            return Status.NO_POSE
        if status is Status.TRACKING and self.dead_reckoned > ready.max_dead_reckoning:
            return Status.STALE_POSE      # the pose is odometry alone: it drifts unbounded
        return status

    def _step_length(self, odometry: Optional[Odometry], dt: Optional[float]) -> float:
        """Return the integration step: given, the odometry's stamp difference, or the period."""
        if dt is None:
            dt = self.period
            if odometry is not None and self.last_stamp is not None:
                delta = odometry.stamp - self.last_stamp
                if 0.0 < delta <= self.timeout:
                    dt = delta
        if odometry is not None:
            self.last_stamp = odometry.stamp
        return dt

    def _track(self, ready, now: float, odometry: Odometry,
               references: Sequence[ReferenceSample],
               reference_fn: Optional[Callable[[float], ReferenceSample]],
               preview: Optional[Callable[[], Optional[Preview]]], dt: float) -> CycleOutput:
        """Run the law on the state and the reference, and measure the error at the stamp."""
        try:
            if ready.as_measured:
                measured, t_state = odometry.state, odometry.stamp
            else:
                measured, t_state = self._law_state(now, odometry)
            if reference_fn is None:
                reference = reference_at(references, t_state)
            else:
                reference = reference_fn(t_state)
            out = self._law_step(ready, measured, reference, dt, preview)
            v, omega = out.command
            finite = math.isfinite(v) and math.isfinite(omega)
        except (ValueError, OverflowError, ZeroDivisionError):
            finite = False      # a non-finite input, or arithmetic that overflowed
        if not finite:
            # the law checks what it produces: no NaN ever leaves, the robot stops
            self.command, self.memory = Twist2D(0.0, 0.0), None
            self._remember(now, self.command)
            return CycleOutput(self.command, Status.LAW_FAILED, None)
        self.memory = out.memory
        self.command = out.command
        pose = odometry.state.pose
        if t_state == odometry.stamp:
            at_stamp = reference
        elif reference_fn is None:
            at_stamp = reference_at(references, odometry.stamp)
        else:
            at_stamp = reference_fn(odometry.stamp)
        error = error_components(pose.x, pose.y, pose.theta, at_stamp.x, at_stamp.y,
                                 at_stamp.heading)
        self.rmse.add(float(error.x), float(error.y))
        self._remember(now, self.command)
        return CycleOutput(self.command, Status.TRACKING, error, at_stamp)

    def _law_step(self, ready, measured: MeasuredState, reference: ReferenceSample,
                  dt: float, preview: Optional[Callable[[], Optional[Preview]]]):
        """Return the law's step from its memory (started from ``measured`` if it has none)."""
        law = ready.law
        if self.memory is None:
            # the law starts from the measured state (the paper's: its speed)
            self.memory = law.start(measured)
        if ready.previews:
            ahead = preview() if preview is not None else None
            with np.errstate(over='ignore', invalid='ignore'):
                return law.step(measured, reference, self.memory, dt,
                                ahead or Preview.of_sample(reference))
        if type(reference.x) is float and type(measured.pose.x) is float:
            return law.step(measured, reference, self.memory, dt)   # plain floats
        # numpy scalars warn where floats overflow quietly; the caller's check catches either
        with np.errstate(over='ignore', invalid='ignore'):
            return law.step(measured, reference, self.memory, dt)

    def reset(self) -> None:
        """
        Start afresh after the clock went back (a /clock reset, an NTP step).

        The law's memory, the last odometry stamp and the commands sent belong to a time
        that is now in the future: they are dropped (the commands are kept in the order of
        their times, and the prediction walks them so). The state estimate and the running
        RMSE stay.
        """
        self.memory, self.last_stamp = None, None
        self.commands.clear()
        if self.identifier is not None:
            # its sums belong to the time before; the values it holds stay in force
            self.identifier = OnlineIdentifier(*self.actuators)

    def hold(self, now: float, status: Status) -> CycleOutput:
        """Command zero for a reason found outside the inputs' stamps (``status``)."""
        self.command, self.memory = Twist2D(0.0, 0.0), None
        self._remember(now, self.command)
        return CycleOutput(self.command, status, None)

    def _remember(self, now: float, command: Twist2D) -> None:
        """Keep the commands of the last COMMAND_HISTORY seconds for the prediction."""
        self.commands.append(CommandRecord(now, command))
        if self.identifier is not None:
            self.identifier.command(now, command.v, command.omega)
        while self.commands and self.commands[0].t < now - COMMAND_HISTORY:
            self.commands.popleft()
