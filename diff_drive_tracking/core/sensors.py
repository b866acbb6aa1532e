"""
What a real base reports, and when: wheel-encoder odometry, a localization source, timing.

- :class:`OdometrySource`: where the odometry's pose and twist come from. ``truth`` is the
  paper's ideal sensor (the true state, plus :class:`~.disturbance.OdometryNoise`).
  ``encoders`` is a real base's wheel odometry: the wheel rates are measured from encoder
  ticks (a resolution and a noise), turned into a twist with the *nominal* geometry (what
  the base believes its wheels to be), and the pose is dead-reckoned from that twist, so it
  drifts whenever the real base differs from the model. The encoder noise is on each
  reading of a wheel's angle; like the ticks, it does not add up over time (a rate is the
  difference of two readings). The odometry is sampled every
  control period, stamped on the base's clock (``clock_offset``) and delivered after a
  ``latency`` plus a random ``jitter``.
- :class:`Localization`: a separate pose source such as AMCL or motion capture: the true
  pose plus noise, sampled at its own rate and delivered after its latency, stamped with
  the time it describes.
- :class:`EncoderOdometry`: the base's own dead reckoning from encoder ticks.
"""

from dataclasses import dataclass
import math
from typing import Optional, Tuple

import numpy as np

from .model import DiffDriveGeometry, Pose2D, Twist2D, unicycle_step

SOURCES = ('truth', 'encoders')


def _check_range(name: str, value: float, low: float, high: float, unit: str) -> None:
    if not (low <= value <= high):
        msg = f'{name} must be in [{low:g}, {high:g}] {unit}, got {value!r}'
        raise ValueError(msg)


@dataclass(frozen=True)
class OdometrySource:
    """The base's odometry: its sources, encoder model and timing; defaults are ideal."""

    pose: str = 'truth'                 # truth | encoders (dead-reckoned)
    twist: str = 'truth'                # truth | encoders (nominal geometry)
    encoder_resolution: int = 0         # [ticks/rev] 0: the exact wheel angle
    encoder_noise_std: float = 0.0      # [rad] on each reading of a wheel angle
    latency: float = 0.0                # [s] from sampling to delivery
    jitter_std: float = 0.0             # [s] extra delivery delay, |N(0, std)|
    clock_offset: float = 0.0           # [s] base clock minus controller clock

    def __post_init__(self):
        for name in ('pose', 'twist'):
            if getattr(self, name) not in SOURCES:
                msg = f'{name} must be one of {", ".join(SOURCES)}, got {getattr(self, name)!r}'
                raise ValueError(msg)
        _check_range('encoder_resolution', self.encoder_resolution, 0, 10 ** 7, 'ticks/rev')
        _check_range('encoder_noise_std', self.encoder_noise_std, 0.0, 1.0, 'rad')
        _check_range('latency', self.latency, 0.0, 1.0, 's')
        _check_range('jitter_std', self.jitter_std, 0.0, 0.1, 's')
        _check_range('clock_offset', self.clock_offset, -10.0, 10.0, 's')

    @property
    def uses_encoders(self) -> bool:
        """Return whether any part of the odometry comes from the encoders."""
        return 'encoders' in (self.pose, self.twist)

    def delivery_delay(self, rng: Optional[np.random.Generator], period: float) -> float:
        """
        Return how long after its sampling one odometry message arrives [s].

        The latency plus a half-normal jitter (one draw from ``rng`` when jitter is on),
        kept below one period so that messages never overtake each other.
        """
        delay = self.latency
        if self.jitter_std > 0.0:
            delay += abs(float(rng.standard_normal())) * self.jitter_std
        return min(delay, 0.9 * period)


@dataclass(frozen=True)
class Localization:
    """A pose source apart from odometry: true pose plus noise, at a rate, with latency."""

    rate: float = 0.0              # [Hz] 0: none
    latency: float = 0.0           # [s] from the instant the pose describes to its arrival
    position_std: float = 0.0      # [m] on x and y each
    heading_std: float = 0.0       # [rad]

    def __post_init__(self):
        _check_range('rate', self.rate, 0.0, 1000.0, 'Hz')
        _check_range('latency', self.latency, 0.0, 5.0, 's')
        _check_range('position_std', self.position_std, 0.0, 10.0, 'm')
        _check_range('heading_std', self.heading_std, 0.0, math.pi, 'rad')

    @property
    def enabled(self) -> bool:
        """Return whether this source publishes at all."""
        return self.rate > 0.0

    def measure(self, pose: Pose2D, rng: np.random.Generator) -> Pose2D:
        """Return the true pose with this source's noise (3 draws from ``rng``)."""
        n = rng.standard_normal(3)
        return Pose2D(pose.x + self.position_std * n[0], pose.y + self.position_std * n[1],
                      pose.theta + self.heading_std * n[2])

    def variance(self, floor: float) -> Tuple[float, float, float]:
        """Return the variances of x, y [m^2] and yaw [rad^2], at least ``floor`` each."""
        return tuple(max(v * v, floor) for v in
                     (self.position_std, self.position_std, self.heading_std))


class EncoderOdometry:
    """
    A base's wheel odometry: measured wheel rates -> nominal twist -> dead-reckoned pose.

    :meth:`read` is called once per odometry period with the true wheel angles; the rates
    are the differences of the angle readings over the period (whole ticks, with the
    reading noise), the twist follows from eqs. (4) and (5) with the nominal geometry, and
    the pose integrates that twist (exact arc).
    """

    def __init__(self, source: OdometrySource, geometry: DiffDriveGeometry, pose: Pose2D,
                 angles: Tuple[float, float]):
        self.source = source
        self.geometry = geometry
        self.pose = pose
        self._readings = tuple(self._reading(a) for a in angles)

    def _reading(self, angle: float) -> float:
        """Return the angle [rad] the encoder shows: whole ticks (or exact when 0)."""
        resolution = self.source.encoder_resolution
        if resolution == 0:
            return angle
        per_tick = 2.0 * math.pi / resolution
        return math.floor(angle / per_tick) * per_tick

    def read(self, angles: Tuple[float, float], period: float,
             rng: Optional[np.random.Generator]) -> Tuple[Pose2D, Twist2D]:
        """
        Return the odometry pose and twist after one period [s] of wheel motion.

        :param angles: the true wheel angles (left, right) now [rad]
        :param period: the time since the previous reading [s], > 0
        :param rng: the encoder noise generator (2 draws when the noise is on)
        """
        readings = [self._reading(a) for a in angles]
        if self.source.encoder_noise_std > 0.0:
            noise = rng.standard_normal(2) * self.source.encoder_noise_std
            readings = [reading + n for reading, n in zip(readings, noise)]
        rates = [(now - before) / period for now, before in zip(readings, self._readings)]
        self._readings = tuple(readings)
        twist = self.geometry.body_twist(*rates)
        self.pose = unicycle_step(self.pose, twist, period)
        return self.pose, twist
