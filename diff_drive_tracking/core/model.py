"""
Unicycle and differential-drive model of the paper's section 2.

- :func:`unicycle_step` integrates eq. (1) / (8) exactly over one step with (v, omega) held
  constant: the robot moves on a circular arc, or on a straight line in the limit omega -> 0,
  where a second-order expansion replaces the exact formula to avoid dividing by omega.
- :class:`DiffDriveGeometry` holds wheel radius r and track width L and maps a body twist to
  wheel angular rates and back (eqs. 2-5 with v_l = r w_l, v_r = r w_r), including the wheel
  speed limit of a real base.
"""

from dataclasses import dataclass
import math
from typing import NamedTuple, Tuple

# Below this |omega * dt| [rad] the arc formula loses digits; use the series instead.
SMALL_TURN = 1e-6


class Pose2D(NamedTuple):
    """A planar pose in the odom frame (REP 103: x forward, y left, theta counter-clockwise)."""

    x: float       # [m]
    y: float       # [m]
    theta: float   # [rad]


class Twist2D(NamedTuple):
    """A body-frame command or velocity of the unicycle."""

    v: float       # [m/s] linear speed along the body x axis
    omega: float   # [rad/s] yaw rate


def wrap_angle(angle: float) -> float:
    """Return angle wrapped to [-pi, pi) [rad]."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def unicycle_step(pose: Pose2D, twist: Twist2D, dt: float) -> Pose2D:
    """
    Integrate eq. (1) exactly over dt [s] with the twist held constant.

    With dtheta = omega dt the exact solution is the arc
    x' = x + v/omega (sin(theta + dtheta) - sin theta),
    y' = y - v/omega (cos(theta + dtheta) - cos theta).
    For |dtheta| below SMALL_TURN the series x' = x + v dt cos(theta + dtheta/2) (and the same
    for y with sin) is used, which is exact to second order and never divides by omega.

    :param pose: the pose at the start of the step
    :param twist: the body twist applied during the step
    :param dt: the step length [s], >= 0
    :return: the pose at the end of the step, theta wrapped to [-pi, pi)
    """
    x, y, theta = pose
    v, omega = twist
    dtheta = omega * dt
    if abs(dtheta) < SMALL_TURN:
        mid = theta + 0.5 * dtheta
        x += v * dt * math.cos(mid)
        y += v * dt * math.sin(mid)
    else:
        radius = v / omega
        x += radius * (math.sin(theta + dtheta) - math.sin(theta))
        y -= radius * (math.cos(theta + dtheta) - math.cos(theta))
    return Pose2D(x, y, wrap_angle(theta + dtheta))


@dataclass(frozen=True)
class DiffDriveGeometry:
    """Wheel radius, track width and wheel speed limit of a differential-drive base."""

    wheel_radius: float = 0.033        # [m] r
    track_width: float = 0.160         # [m] L, distance between the wheel contact points
    max_wheel_speed: float = math.inf  # [rad/s] per wheel; inf for no limit

    def __post_init__(self):
        for name in ('wheel_radius', 'track_width', 'max_wheel_speed'):
            value = getattr(self, name)
            if not value > 0.0 or math.isnan(value):
                msg = f'{name} must be > 0, got {value!r}'
                raise ValueError(msg)

    def wheel_speeds(self, twist: Twist2D) -> Tuple[float, float]:
        """
        Return (w_l, w_r) [rad/s] for a body twist, from eqs. (4) and (5).

        v = (v_r + v_l) / 2 and omega = (v_r - v_l) / L give v_l = v - omega L / 2 and
        v_r = v + omega L / 2; each wheel turns at its tangential speed over r.
        """
        half = 0.5 * self.track_width * twist.omega
        return ((twist.v - half) / self.wheel_radius, (twist.v + half) / self.wheel_radius)

    def body_twist(self, wheel_left: float, wheel_right: float) -> Twist2D:
        """Return the body twist for wheel rates (w_l, w_r) [rad/s], eqs. (4) and (5)."""
        v_l = self.wheel_radius * wheel_left
        v_r = self.wheel_radius * wheel_right
        return Twist2D(0.5 * (v_r + v_l), (v_r - v_l) / self.track_width)

    def limit_wheel_speeds(self, wheel_left: float, wheel_right: float) -> Tuple[float, float]:
        """
        Scale both wheel rates by one factor so that neither exceeds max_wheel_speed.

        Scaling both keeps the ratio v / omega, so the robot stays on the commanded arc and
        only slows down along it.
        """
        peak = max(abs(wheel_left), abs(wheel_right))
        if peak <= self.max_wheel_speed:
            return wheel_left, wheel_right
        scale = self.max_wheel_speed / peak
        return wheel_left * scale, wheel_right * scale

    def realized_twist(self, command: Twist2D, actual: 'DiffDriveGeometry') -> Twist2D:
        """
        Return the twist a base with geometry ``actual`` performs for ``command``.

        The command is turned into wheel rates with this (nominal) geometry, limited, and
        the wheels then move the real base, whose radius and track may differ: that is the
        model uncertainty the controller does not know about.
        """
        wheels = self.limit_wheel_speeds(*self.wheel_speeds(command))
        return actual.body_twist(*wheels)
