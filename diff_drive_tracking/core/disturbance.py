"""
Disturbances and model uncertainty as a schedule of timed events (paper, section 4).

The paper pushes the robot at t = 5 s and t = 20 s and lets its model be wrong, without
giving magnitudes; the scenario files calibrate them (docs/results.md). The kinds of event:

- :class:`VelocityDisturbance`: an additive (v, omega) offset for a duration, e.g. a push
  or a slipping wheel (the kinematic base);
- :class:`Push`: a force and a torque on the chassis for a duration (the physics base);
- :class:`PoseKick`: an instantaneous displacement of the true pose, e.g. a collision;
- :class:`ModelUncertainty`: from a time on, the real wheel radius and track width are
  scaled, so the base no longer moves as the controller's model says;
- :class:`OdometryNoise`: seeded Gaussian noise on the measured pose and twist.
"""

from dataclasses import dataclass, field
import math
from typing import List, Tuple, Union

import numpy as np

from .model import DiffDriveGeometry, Pose2D, Twist2D, wrap_angle


def _check_time(name: str, value: float) -> None:
    if not (value >= 0.0 and math.isfinite(value)):
        msg = f'{name} must be >= 0 s, got {value!r}'
        raise ValueError(msg)


def _check_finite(name: str, value: float) -> None:
    if not math.isfinite(value):
        msg = f'{name} must be a finite number, got {value!r}'
        raise ValueError(msg)


@dataclass(frozen=True)
class VelocityDisturbance:
    """An additive velocity offset acting on the real base during [start, start + duration)."""

    start: float               # [s]
    duration: float            # [s]
    linear: float = 0.0        # [m/s] added to v
    angular: float = 0.0       # [rad/s] added to omega

    def __post_init__(self):
        _check_time('start', self.start)
        if not (self.duration > 0.0 and math.isfinite(self.duration)):
            msg = f'duration must be > 0 s, got {self.duration!r}'
            raise ValueError(msg)
        _check_finite('linear', self.linear)
        _check_finite('angular', self.angular)

    def active(self, t: float) -> bool:
        """Return whether the offset acts at time t [s]."""
        return self.start <= t < self.start + self.duration


@dataclass(frozen=True)
class Push:
    """A force and a torque on the chassis during [start, start + duration) (physics only)."""

    start: float               # [s]
    duration: float            # [s]
    force_x: float = 0.0       # [N] in the odom frame
    force_y: float = 0.0       # [N]
    torque: float = 0.0        # [N m] about the vertical

    def __post_init__(self):
        _check_time('start', self.start)
        if not (self.duration > 0.0 and math.isfinite(self.duration)):
            msg = f'duration must be > 0 s, got {self.duration!r}'
            raise ValueError(msg)
        for name in ('force_x', 'force_y', 'torque'):
            _check_finite(name, getattr(self, name))

    def active(self, t: float) -> bool:
        """Return whether the push acts at time t [s]."""
        return self.start <= t < self.start + self.duration


@dataclass(frozen=True)
class PoseKick:
    """An instantaneous displacement of the true pose at ``time``, in the odom frame."""

    time: float                # [s]
    x: float = 0.0             # [m]
    y: float = 0.0             # [m]
    theta: float = 0.0         # [rad]

    def __post_init__(self):
        _check_time('time', self.time)
        for name in ('x', 'y', 'theta'):
            _check_finite(name, getattr(self, name))

    def apply(self, pose: Pose2D) -> Pose2D:
        """Return the pose after the kick."""
        return Pose2D(pose.x + self.x, pose.y + self.y, wrap_angle(pose.theta + self.theta))


@dataclass(frozen=True)
class ModelUncertainty:
    """From ``start`` to ``end`` the real base's geometry is the nominal one scaled."""

    start: float                       # [s]
    end: float = math.inf              # [s], inf for the rest of the run
    wheel_radius_scale: float = 1.0    # real r / nominal r
    track_width_scale: float = 1.0     # real L / nominal L

    def __post_init__(self):
        _check_time('start', self.start)
        if not self.end > self.start:
            msg = f'end must be > start ({self.start} s), got {self.end!r}'
            raise ValueError(msg)
        for name in ('wheel_radius_scale', 'track_width_scale'):
            value = getattr(self, name)
            if not (0.5 <= value <= 2.0):
                msg = f'{name} must be in [0.5, 2.0], got {value!r}'
                raise ValueError(msg)

    def active(self, t: float) -> bool:
        """Return whether the scaled geometry applies at time t [s]."""
        return self.start <= t < self.end


@dataclass(frozen=True)
class OdometryNoise:
    """Standard deviations of the zero-mean Gaussian noise added to measured odometry."""

    position_std: float = 0.0          # [m] on x and y each
    heading_std: float = 0.0           # [rad]
    linear_speed_std: float = 0.0      # [m/s]
    angular_speed_std: float = 0.0     # [rad/s]

    def __post_init__(self):
        for name in ('position_std', 'heading_std', 'linear_speed_std', 'angular_speed_std'):
            value = getattr(self, name)
            if not (value >= 0.0 and math.isfinite(value)):
                msg = f'{name} must be >= 0, got {value!r}'
                raise ValueError(msg)

    def pose_variance(self, floor: float) -> Tuple[float, float, float]:
        """Return the variances of x, y [m^2] and yaw [rad^2], at least ``floor`` each."""
        return tuple(max(v * v, floor) for v in
                     (self.position_std, self.position_std, self.heading_std))

    def twist_variance(self, floor: float) -> Tuple[float, float]:
        """Return the variances of v [m^2/s^2] and omega [rad^2/s^2], at least ``floor``."""
        return tuple(max(v * v, floor) for v in (self.linear_speed_std, self.angular_speed_std))

    def corrupt(self, pose: Pose2D, twist: Twist2D,
                rng: np.random.Generator) -> Tuple[Pose2D, Twist2D]:
        """Return pose and twist with noise drawn from ``rng`` (always 5 draws per call)."""
        n = rng.standard_normal(5)
        noisy_pose = Pose2D(pose.x + self.position_std * n[0],
                            pose.y + self.position_std * n[1],
                            wrap_angle(pose.theta + self.heading_std * n[2]))
        noisy_twist = Twist2D(twist.v + self.linear_speed_std * n[3],
                              twist.omega + self.angular_speed_std * n[4])
        return noisy_pose, noisy_twist


Event = Union[VelocityDisturbance, PoseKick, ModelUncertainty, Push]
NO_OFFSET = Twist2D(0.0, 0.0)
NO_PUSH = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class DisturbanceSchedule:
    """The timed events of one run; an empty schedule is the undisturbed case."""

    events: Tuple[Event, ...] = field(default_factory=tuple)

    def __post_init__(self):
        # each kind on its own, asked at every physics step
        by_kind = {kind: tuple(e for e in self.events if isinstance(e, kind))
                   for kind in (VelocityDisturbance, PoseKick, ModelUncertainty, Push)}
        object.__setattr__(self, '_offsets', by_kind[VelocityDisturbance])
        object.__setattr__(self, '_pushes', by_kind[Push])
        kicks = tuple(sorted(by_kind[PoseKick], key=lambda e: e.time))
        object.__setattr__(self, '_kicks', kicks)
        object.__setattr__(self, '_models', by_kind[ModelUncertainty])
        # (nominal, active events, real geometry) of the last call
        object.__setattr__(self, '_last_geometry', [None, None, None])

    def velocity_offset(self, t: float) -> Twist2D:
        """Return the sum of the velocity offsets active at time t [s]."""
        if not self._offsets:
            return NO_OFFSET
        active = [e for e in self._offsets if e.active(t)]
        return Twist2D(sum(e.linear for e in active), sum(e.angular for e in active))

    def push_force(self, t: float) -> Tuple[float, float, float]:
        """Return the force (f_x, f_y [N]) and torque [N m] of the pushes active at t [s]."""
        if not self._pushes:
            return NO_PUSH
        active = [e for e in self._pushes if e.active(t)]
        return (sum(e.force_x for e in active), sum(e.force_y for e in active),
                sum(e.torque for e in active))

    def kicks(self, t0: float, t1: float) -> List[PoseKick]:
        """Return the pose kicks with t0 <= time < t1 [s], in time order."""
        return [e for e in self._kicks if t0 <= e.time < t1]

    def geometry(self, t: float, nominal: DiffDriveGeometry) -> DiffDriveGeometry:
        """Return the real geometry of the base at time t [s]."""
        if not self._models:
            return nominal
        active = tuple(event for event in self._models if event.active(t))
        last = self._last_geometry
        if last[0] is nominal and last[1] == active:
            return last[2]    # the same events as last step: the same base
        radius_scale, track_scale = 1.0, 1.0
        for event in active:
            radius_scale *= event.wheel_radius_scale
            track_scale *= event.track_width_scale
        real = nominal
        if not (radius_scale == 1.0 and track_scale == 1.0):
            real = DiffDriveGeometry(nominal.wheel_radius * radius_scale,
                                     nominal.track_width * track_scale,
                                     nominal.max_wheel_speed)
        last[:] = (nominal, active, real)
        return real

    def scales_at_start(self) -> Tuple[float, float]:
        """Return the wheel radius and track width scales of the model errors active at 0."""
        radius, track = 1.0, 1.0
        for event in self._models:
            if event.active(0.0):
                radius *= event.wheel_radius_scale
                track *= event.track_width_scale
        return radius, track

    @property
    def event_times(self) -> Tuple[float, ...]:
        """Return the sorted onset times [s] of all events, for marking plots."""
        return tuple(sorted({getattr(e, 'start', getattr(e, 'time', 0.0))
                             for e in self.events}))
