"""
Whether the reference asks more than the controller may command, or the base can do.

A reference that is faster, turns harder or accelerates harder than the limits in force
(``max_linear_speed``, ``max_angular_speed``, ``max_linear_acceleration``, the wheels'
``max_wheel_speed``) cannot be tracked: the command is held at the limit and the robot
falls behind, as far as the reference runs away. A base that does not reach what it is
commanded (a weak motor, a speed cap in its driver) does the same below the controller's
limits. :class:`DemandCheck` watches each tracking cycle and says it, once for each kind,
with the numbers; while it went on within the last WARN_HOLD seconds, :attr:`warning`
holds the words for /diagnostics, which then warns.

"What the base was seen to reach" is the largest speed (yaw rate) the odometry reported;
the base counts as short of its command once the command has stayed above that by
SHORT_MARGIN for SHORT_FOR seconds while the reference asked as much (and once it has
reported some of that axis: an odometry whose twist leaves the yaw rate at 0 says nothing).
"""

import math
from typing import Dict, List, Optional

from .model import Twist2D
from .trajectories import ReferenceSample

MARGIN = 1.01           # the reference passes a limit by more than 1 %
SHORT_MARGIN = 1.1      # the command stays 10 % above the largest speed the base reached
SHORT_ABSOLUTE = (0.01, 0.05)   # [m/s, rad/s] and by at least this
SHORT_FOR = 1.0         # [s] for this long
WARN_HOLD = 5.0         # [s] /diagnostics warns this long after the last cycle it happened


class DemandCheck:
    """What the reference asked beyond the limits, and whether it is said (see module doc)."""

    def __init__(self):
        self._said: set = set()
        self._last: Dict[str, float] = {}          # kind -> the last instant it happened
        self._texts: Dict[str, str] = {}
        self._seen = [0.0, 0.0]                    # [m/s, rad/s] the largest reported
        self._short_since: List[Optional[float]] = [None, None]

    @property
    def reached(self) -> Twist2D:
        """Return the largest speed and yaw rate the odometry has reported."""
        return Twist2D(*self._seen)

    def warning(self, now: float) -> str:
        """Return what the reference asked too much of within WARN_HOLD, '' if nothing."""
        return '; '.join(self._texts[kind] for kind, t in self._last.items()
                         if now - t <= WARN_HOLD)

    def check(self, now: float, reference: ReferenceSample, command: Twist2D,
              reported: Twist2D, config) -> List[str]:
        """
        Look at one tracking cycle; return what is to be said now (each kind once).

        :param reference: the reference the cycle tracked (at the odometry stamp)
        :param command: the command it sent
        :param reported: the twist the odometry reported
        :param config: the :class:`~.laws.ControllerConfig` in force
        """
        speed, rate = abs(float(reference.speed)), abs(float(reference.angular_rate))
        accel = abs(float(reference.acceleration))
        geometry = config.geometry
        found = []
        for kind, asked, limit, unit in (
                ('speed', speed, config.max_linear_speed, 'm/s'),
                ('yaw rate', rate, config.max_angular_speed, 'rad/s'),
                ('acceleration', accel, config.max_linear_acceleration, 'm/s^2')):
            if asked > MARGIN * limit:
                found.append((kind, f'the reference asks a {kind} of {asked:.3g} {unit}, beyond '
                                    f'the limit of {limit:.3g} {unit}'))
        if math.isfinite(geometry.max_wheel_speed):
            rim = speed + 0.5 * geometry.track_width * rate
            limit = geometry.max_wheel_speed * geometry.wheel_radius
            if rim > MARGIN * limit:
                found.append(('wheels', f'the reference asks a wheel to move at {rim:.3g} m/s '
                                        f'(speed plus yaw rate times half the track), beyond '
                                        f'the {limit:.3g} m/s of max_wheel_speed'))
        for axis, (asked, sent, got, unit) in enumerate(
                ((speed, abs(command.v), abs(reported.v), 'm/s'),
                 (rate, abs(command.omega), abs(reported.omega), 'rad/s'))):
            if math.isfinite(got):
                self._seen[axis] = max(self._seen[axis], got)
            seen = self._seen[axis]
            above = SHORT_MARGIN * seen + SHORT_ABSOLUTE[axis]
            # (an odometry that never reports the axis, twist 0 all along, says nothing)
            if seen > SHORT_ABSOLUTE[axis] and sent > above and asked > above:
                if self._short_since[axis] is None:
                    self._short_since[axis] = now
                if now - self._short_since[axis] >= SHORT_FOR:
                    name = ('speed', 'yaw rate')[axis]
                    found.append((f'base {name}',
                                  f'the base was seen to reach a {name} of {seen:.3g} {unit} '
                                  f'at most, and the reference asks {asked:.3g} {unit} '
                                  f'(commanded {sent:.3g} {unit} for {SHORT_FOR:g} s)'))
            else:
                self._short_since[axis] = None
        said = []
        for kind, text in found:
            self._last[kind], self._texts[kind] = now, text
            if kind not in self._said:
                self._said.add(kind)
                said.append(f'{text}: the robot falls behind (said once)')
        return said
