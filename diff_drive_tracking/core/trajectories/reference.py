"""
A reference sample: a point of the reference and its exact time derivatives.

Every kind of reference (the analytic curves of :mod:`.analytic`, and later references
built from samples) produces :class:`ReferenceSample` values. From its position,
velocity, acceleration and jerk the sample derives what the controller and the robot model
need: the reference state X_d = [x_d, xdot_d, y_d, ydot_d] of eq. (9), the feedforward
input u_inv = [xdd_d, ydd_d] of eq. (11), and the unicycle quantities of eq. (1) (heading,
linear speed v_d and angular rate omega_d) with their rates. Fields may be scalars or numpy
arrays (one entry per time).
"""

import math
from typing import NamedTuple, Sequence, Union

import numpy as np

Time = Union[float, np.ndarray]

MOVING = 1e-6   # [m/s] slower than this the reference has no direction of travel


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
    direction: Time = 1.0       # +1 driven forward, -1 in reverse (heading = travel + pi)
    rest_heading: Time = 0.0    # [rad] the heading while the reference stands still

    @property
    def _scalar(self) -> bool:
        """Return whether this is one sample (floats), computed with math, not numpy."""
        return isinstance(self.vx, float) and isinstance(self.vy, float)

    @property
    def _moving(self):
        return np.hypot(self.vx, self.vy) > MOVING

    @property
    def heading(self) -> Time:
        """
        Return the reference heading theta_d [rad].

        atan2(ydot, xdot) driving forward, turned by pi in reverse, and ``rest_heading``
        while the reference stands still.
        """
        d = self.direction
        if self._scalar:
            if math.hypot(self.vx, self.vy) > MOVING:
                return math.atan2(d * self.vy, d * self.vx)
            return float(self.rest_heading)
        moving = np.arctan2(d * np.asarray(self.vy), d * np.asarray(self.vx))
        return np.where(self._moving, moving, self.rest_heading)[()]

    @property
    def speed(self) -> Time:
        """Return the signed reference speed v_d = direction |pdot| [m/s] (< 0 in reverse)."""
        if self._scalar:
            return self.direction * math.hypot(self.vx, self.vy)
        return (self.direction * np.hypot(self.vx, self.vy))[()]

    @property
    def angular_rate(self) -> Time:
        """Return omega_d = (xdot*ydd - ydot*xdd) / v_d^2 [rad/s] (0 where v_d = 0)."""
        v2 = self.vx ** 2 + self.vy ** 2
        cross = self.vx * self.ay - self.vy * self.ax
        if self._scalar:
            return cross / v2 if v2 > 0.0 else 0.0
        return np.divide(cross, v2, out=np.zeros_like(np.asarray(cross, dtype=float)),
                         where=np.asarray(v2) > 0.0)[()]

    @property
    def acceleration(self) -> Time:
        """Return vdot_d, the rate of the signed speed [m/s^2] (0 where v_d = 0)."""
        v = np.hypot(self.vx, self.vy)
        dot = self.direction * (self.vx * self.ax + self.vy * self.ay)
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
        the odometry stamp; nothing is differentiated. A shift across a cusp, where the
        velocity passes through zero and turns back, turns the sense of travel with it:
        the reference keeps its heading instead of swinging round by pi.
        """
        half, sixth = 0.5 * dt * dt, dt * dt * dt / 6.0
        vx = self.vx + self.ax * dt + self.jx * half
        vy = self.vy + self.ay * dt + self.jy * half
        turned = vx * self.vx + vy * self.vy < 0.0
        if isinstance(turned, (bool, np.bool_)):
            direction = -self.direction if turned else self.direction
        else:
            direction = np.where(turned, -np.asarray(self.direction), self.direction)
        return ReferenceSample(
            t=self.t + dt,
            x=self.x + self.vx * dt + self.ax * half + self.jx * sixth,
            y=self.y + self.vy * dt + self.ay * half + self.jy * sixth,
            vx=vx, vy=vy,
            ax=self.ax + self.jx * dt, ay=self.ay + self.jy * dt, jx=self.jx, jy=self.jy,
            direction=direction, rest_heading=self.rest_heading)

    @property
    def state(self) -> np.ndarray:
        """Return X_d = [x_d, xdot_d, y_d, ydot_d] of eq. (9), shape (4,) or (4, n)."""
        return np.array([self.x, self.vx, self.y, self.vy], dtype=float)

    @property
    def u_inv(self) -> np.ndarray:
        """Return the feedforward input u_inv = [xdd_d, ydd_d] of eq. (11)."""
        return np.array([self.ax, self.ay], dtype=float)


def sample_times(duration: float, spacing: float) -> np.ndarray:
    """
    Return 0, spacing, 2 spacing, ... up to duration [s], always ending exactly at duration.

    These are the times of a published Path's poses, so that its last stamp is the end.
    """
    count = int(math.floor(duration / spacing + 1e-9)) + 1
    times = np.arange(count) * spacing
    return times if times[-1] >= duration else np.append(times, duration)


def stacked(samples: Sequence[ReferenceSample]) -> ReferenceSample:
    """Return scalar samples as one sample whose fields are arrays, in their order."""
    return ReferenceSample(*(np.array(values, dtype=float) for values in zip(*samples)))
