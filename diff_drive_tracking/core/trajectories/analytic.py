"""
Analytic reference trajectories: closed-form curves with exact derivatives.

Every trajectory here maps time t [s] to a planar point and its first three time
derivatives in closed form (no finite differences), returned as a
:class:`~.reference.ReferenceSample`.

The paper's Fig. 3 uses a circle and a figure-eight ("infinity"); a straight line is added
for commissioning a real base. Times may be scalars or numpy arrays.
"""

from dataclasses import dataclass
import math
from typing import ClassVar, Dict, Tuple

import numpy as np

from .reference import ReferenceSample, Time


def _direction_sign(direction: str) -> float:
    if direction == 'ccw':
        return 1.0
    if direction == 'cw':
        return -1.0
    msg = f"direction must be 'ccw' or 'cw', got {direction!r}"
    raise ValueError(msg)


def _validate(obj, positive: Tuple[str, ...], finite: Tuple[str, ...]) -> None:
    """Raise ValueError naming the first field that is not > 0 or not finite."""
    for name in positive:
        value = getattr(obj, name)
        if not (math.isfinite(value) and value > 0.0):
            msg = f'{name} must be > 0 {obj.UNITS[name]}, got {value!r}'
            raise ValueError(msg)
    for name in finite:
        value = getattr(obj, name)
        if not math.isfinite(value):
            msg = f'{name} must be a finite number [{obj.UNITS[name]}], got {value!r}'
            raise ValueError(msg)


@dataclass(frozen=True)
class Circle:
    """A circle at constant speed: p(t) = c + R [cos phi, sin phi], phi = phi0 + s w t."""

    radius: float = 1.0            # [m]
    period: float = 20.0           # [s] time for one lap
    center_x: float = 0.0          # [m]
    center_y: float = 0.0          # [m]
    phase: float = 0.0             # [rad] angle of the start point seen from the centre
    direction: str = 'ccw'         # 'ccw' or 'cw'

    UNITS: ClassVar[Dict[str, str]] = {'radius': 'm', 'period': 's', 'center_x': 'm',
                                       'center_y': 'm', 'phase': 'rad'}

    def __post_init__(self):
        _validate(self, ('radius', 'period'), ('center_x', 'center_y', 'phase'))
        _direction_sign(self.direction)

    def sample(self, t: Time) -> ReferenceSample:
        """Return the reference at time(s) t [s]."""
        t = np.asarray(t, dtype=float)
        w = _direction_sign(self.direction) * 2.0 * math.pi / self.period
        phi = self.phase + w * t
        c, s = np.cos(phi), np.sin(phi)
        r = self.radius
        return ReferenceSample(
            t=t[()],
            x=(self.center_x + r * c)[()], y=(self.center_y + r * s)[()],
            vx=(-r * w * s)[()], vy=(r * w * c)[()],
            ax=(-r * w ** 2 * c)[()], ay=(-r * w ** 2 * s)[()],
            jx=(r * w ** 3 * s)[()], jy=(-r * w ** 3 * c)[()],
        )


@dataclass(frozen=True)
class FigureEight:
    """
    A figure-eight (1:2 Lissajous curve), the paper's "infinity" trajectory.

    p(t) = c + [a sin(phi), b sin(2 phi)], phi = phi0 + s w t. The speed never vanishes:
    xdot = 0 needs cos(phi) = 0, where |ydot| = 2 b w.
    """

    amplitude_x: float = 1.0       # [m] half-width a
    amplitude_y: float = 0.5       # [m] half-height b of each lobe
    period: float = 30.0           # [s] time for the whole eight
    center_x: float = 0.0          # [m]
    center_y: float = 0.0          # [m]
    phase: float = 0.0             # [rad] phi at t = 0
    direction: str = 'ccw'         # 'ccw' starts into the upper-right lobe, 'cw' reverses it

    UNITS: ClassVar[Dict[str, str]] = {'amplitude_x': 'm', 'amplitude_y': 'm', 'period': 's',
                                       'center_x': 'm', 'center_y': 'm', 'phase': 'rad'}

    def __post_init__(self):
        _validate(self, ('amplitude_x', 'amplitude_y', 'period'),
                  ('center_x', 'center_y', 'phase'))
        _direction_sign(self.direction)

    def sample(self, t: Time) -> ReferenceSample:
        """Return the reference at time(s) t [s]."""
        t = np.asarray(t, dtype=float)
        w = _direction_sign(self.direction) * 2.0 * math.pi / self.period
        phi = self.phase + w * t
        a, b = self.amplitude_x, self.amplitude_y
        s1, c1 = np.sin(phi), np.cos(phi)
        s2, c2 = np.sin(2.0 * phi), np.cos(2.0 * phi)
        return ReferenceSample(
            t=t[()],
            x=(self.center_x + a * s1)[()], y=(self.center_y + b * s2)[()],
            vx=(a * w * c1)[()], vy=(2.0 * b * w * c2)[()],
            ax=(-a * w ** 2 * s1)[()], ay=(-4.0 * b * w ** 2 * s2)[()],
            jx=(-a * w ** 3 * c1)[()], jy=(-8.0 * b * w ** 3 * c2)[()],
        )


LINE_PROFILES = ('constant', 'trapezoid', 'stop', 'reverse')


@dataclass(frozen=True)
class Line:
    """
    A straight line from (start_x, start_y) along heading, with a speed profile.

    ``constant``: at ``speed`` for ever (the commissioning line). The others cover
    ``length`` from rest to rest within ``max_acceleration``: ``trapezoid`` once; ``stop``
    with a stop of ``dwell`` seconds half-way; ``reverse`` out and back to the start in
    reverse (the robot keeps facing along heading).
    """

    speed: float = 0.2             # [m/s] (the cruise speed of a profile)
    heading: float = 0.0           # [rad] direction of travel in the odom frame
    start_x: float = 0.0           # [m]
    start_y: float = 0.0           # [m]
    profile: str = 'constant'      # constant | trapezoid | stop | reverse
    length: float = 2.0            # [m] profiles only
    max_acceleration: float = 0.5  # [m/s^2] profiles only
    dwell: float = 2.0             # [s] stop only

    UNITS: ClassVar[Dict[str, str]] = {'speed': 'm/s', 'heading': 'rad', 'start_x': 'm',
                                       'start_y': 'm', 'length': 'm',
                                       'max_acceleration': 'm/s^2', 'dwell': 's'}

    def __post_init__(self):
        _validate(self, ('speed', 'length', 'max_acceleration', 'dwell'),
                  ('heading', 'start_x', 'start_y'))
        if self.profile not in LINE_PROFILES:
            msg = f'profile must be one of {", ".join(LINE_PROFILES)}, got {self.profile!r}'
            raise ValueError(msg)
        object.__setattr__(self, '_profile', None if self.profile == 'constant'
                           else self._profiled())

    def _at(self, distance: float) -> Tuple[float, float]:
        return (self.start_x + distance * math.cos(self.heading),
                self.start_y + distance * math.sin(self.heading))

    def _profiled(self):
        from .sampled import SampledReference, time_law, TimedPoint
        limits = {'max_speed': self.speed, 'max_acceleration': self.max_acceleration,
                  'max_lateral_acceleration': 1.0, 'max_angular_speed': 1.0}
        half = 0.5 * self.length
        if self.profile == 'trapezoid':
            legs = [(0.0, self.length)]
        elif self.profile == 'stop':
            legs = [(0.0, half), (half, self.length)]
        else:
            legs = [(0.0, self.length), (self.length, 0.0)]
        points = []
        for leg, (a, b) in enumerate(legs):
            start = points[-1].t if points else 0.0
            if leg and self.profile == 'stop':
                start += self.dwell
                points.append(TimedPoint(start, *self._at(a), self.heading))
            stretch = time_law([TimedPoint(None, *self._at(a), self.heading),
                                TimedPoint(None, *self._at(b), self.heading)],
                               start_time=start, **limits)
            points += stretch[1:] if points else stretch
        return SampledReference(points, start_velocity=(0.0, 0.0))

    def sample(self, t: Time) -> ReferenceSample:
        """Return the reference at time(s) t [s]."""
        if self._profile is not None:
            return self._profile.sample(t)
        t = np.asarray(t, dtype=float)
        vx = self.speed * math.cos(self.heading)
        vy = self.speed * math.sin(self.heading)
        zero = np.zeros_like(t)
        return ReferenceSample(
            t=t[()], x=(self.start_x + vx * t)[()], y=(self.start_y + vy * t)[()],
            vx=(zero + vx)[()], vy=(zero + vy)[()],
            ax=zero[()], ay=zero[()], jx=zero[()], jy=zero[()],
        )
