"""
Time-parameterized reference trajectories with exact derivatives.

Every trajectory maps time t [s] to a planar point and its first three time derivatives in
closed form (no finite differences). From these, :class:`ReferenceSample` derives what the
controller and the robot model need: the reference state X_d = [x_d, xdot_d, y_d, ydot_d]
of eq. (9), the feedforward input u_inv = [xdd_d, ydd_d] of eq. (11), and the unicycle
quantities of eq. (1) (heading, linear speed v_d and angular rate omega_d) with their rates.

The paper's Fig. 3 uses a circle and a figure-eight ("infinity"); a straight line is added
for commissioning a real base. Times may be scalars or numpy arrays.
"""

from dataclasses import dataclass
import math
from typing import ClassVar, Dict, NamedTuple, Tuple, Union

import numpy as np

Time = Union[float, np.ndarray]


class ReferenceSample(NamedTuple):
    """A reference point and its exact time derivatives, in the odom frame."""

    t: Time    # [s]
    x: Time    # [m]
    y: Time    # [m]
    vx: Time   # [m/s]
    vy: Time   # [m/s]
    ax: Time   # [m/s^2]
    ay: Time   # [m/s^2]
    jx: Time   # [m/s^3]
    jy: Time   # [m/s^3]

    @property
    def heading(self) -> Time:
        """Return the reference heading theta_d = atan2(ydot, xdot) [rad]."""
        return np.arctan2(self.vy, self.vx)

    @property
    def speed(self) -> Time:
        """Return the reference linear speed v_d = |pdot| [m/s]."""
        return np.hypot(self.vx, self.vy)

    @property
    def angular_rate(self) -> Time:
        """Return omega_d = (xdot*ydd - ydot*xdd) / v_d^2 [rad/s] (0 where v_d = 0)."""
        v2 = self.vx ** 2 + self.vy ** 2
        cross = self.vx * self.ay - self.vy * self.ax
        return np.divide(cross, v2, out=np.zeros_like(np.asarray(cross, dtype=float)),
                         where=np.asarray(v2) > 0.0)[()]

    @property
    def acceleration(self) -> Time:
        """Return vdot_d = (xdot*xdd + ydot*ydd) / v_d [m/s^2] (0 where v_d = 0)."""
        v = self.speed
        dot = self.vx * self.ax + self.vy * self.ay
        return np.divide(dot, v, out=np.zeros_like(np.asarray(dot, dtype=float)),
                         where=np.asarray(v) > 0.0)[()]

    @property
    def angular_acceleration(self) -> Time:
        """Return omegadot_d, the exact time derivative of omega_d [rad/s^2]."""
        v2 = self.vx ** 2 + self.vy ** 2
        cross = self.vx * self.ay - self.vy * self.ax
        cross_rate = self.vx * self.jy - self.vy * self.jx
        dot = self.vx * self.ax + self.vy * self.ay
        num = cross_rate * v2 - 2.0 * cross * dot
        return np.divide(num, v2 ** 2, out=np.zeros_like(np.asarray(num, dtype=float)),
                         where=np.asarray(v2) > 0.0)[()]

    def shifted(self, dt: float) -> 'ReferenceSample':
        """
        Return the sample moved by dt [s] along its own Taylor expansion.

        Uses the exact derivatives it carries (up to jerk; a sample read from messages has
        zero jerk, so the shift is then second order). This moves a received reference to
        the odometry stamp; nothing is differentiated.
        """
        half, sixth = 0.5 * dt * dt, dt * dt * dt / 6.0
        return ReferenceSample(
            t=self.t + dt,
            x=self.x + self.vx * dt + self.ax * half + self.jx * sixth,
            y=self.y + self.vy * dt + self.ay * half + self.jy * sixth,
            vx=self.vx + self.ax * dt + self.jx * half,
            vy=self.vy + self.ay * dt + self.jy * half,
            ax=self.ax + self.jx * dt, ay=self.ay + self.jy * dt, jx=self.jx, jy=self.jy)

    @property
    def state(self) -> np.ndarray:
        """Return X_d = [x_d, xdot_d, y_d, ydot_d] of eq. (9), shape (4,) or (4, n)."""
        return np.array([self.x, self.vx, self.y, self.vy], dtype=float)

    @property
    def u_inv(self) -> np.ndarray:
        """Return the feedforward input u_inv = [xdd_d, ydd_d] of eq. (11)."""
        return np.array([self.ax, self.ay], dtype=float)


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


@dataclass(frozen=True)
class Line:
    """A straight line at constant speed from (start_x, start_y) along heading."""

    speed: float = 0.2             # [m/s]
    heading: float = 0.0           # [rad] direction of travel in the odom frame
    start_x: float = 0.0           # [m]
    start_y: float = 0.0           # [m]

    UNITS: ClassVar[Dict[str, str]] = {'speed': 'm/s', 'heading': 'rad', 'start_x': 'm',
                                       'start_y': 'm'}

    def __post_init__(self):
        _validate(self, ('speed',), ('heading', 'start_x', 'start_y'))

    def sample(self, t: Time) -> ReferenceSample:
        """Return the reference at time(s) t [s]."""
        t = np.asarray(t, dtype=float)
        vx = self.speed * math.cos(self.heading)
        vy = self.speed * math.sin(self.heading)
        zero = np.zeros_like(t)
        return ReferenceSample(
            t=t[()], x=(self.start_x + vx * t)[()], y=(self.start_y + vy * t)[()],
            vx=(zero + vx)[()], vy=(zero + vy)[()],
            ax=zero[()], ay=zero[()], jx=zero[()], jy=zero[()],
        )


def sample_times(duration: float, spacing: float) -> np.ndarray:
    """
    Return 0, spacing, 2 spacing, ... up to duration [s], always ending exactly at duration.

    These are the times of a published Path's poses, so that its last stamp is the end.
    """
    count = int(math.floor(duration / spacing + 1e-9)) + 1
    times = np.arange(count) * spacing
    return times if times[-1] >= duration else np.append(times, duration)


Trajectory = Union[Circle, FigureEight, Line]

TRAJECTORY_TYPES = {
    'circle': Circle,
    'figure_eight': FigureEight,
    'line': Line,
}
