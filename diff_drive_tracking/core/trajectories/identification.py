"""
A run made for identifying a base: steps and chirps in speed and in yaw rate, in a square.

``ddt identify`` fits the dead time, the lag and the gain of each axis from what was
commanded and what the odometry shows (:mod:`..identification`); it needs commands that
change, quickly and over a range. :class:`Identification` is a reference that makes the
controller send such commands while the robot stays inside a square of side ``square``
centred on where it starts (axes along its start heading), within the given limits:

1. from rest, the speed in steps between levels from 0.2 to 0.8 of ``max_speed``, each
   reached as fast as ``max_acceleration`` allows and held for 0.8 s, then a chirp of
   the speed (0.3 to 2.5 Hz); all along a loop of constant curvature, so the robot comes
   round instead of running away;
2. at half that speed, the yaw rate in steps about the loop's, then a chirp of it;
3. back to rest, where the reference ends.

It starts and stops on a straight stretch: where the speed is zero the yaw rate of a curve
is 0 / 0, and a spline through a curve that starts at rest has a yaw rate that runs off
there.

The yaw rate and the wheels stay within ``max_yaw_rate`` and ``max_speed`` (a wheel's rim
moves at |v| + |omega| track_width / 2), the yaw acceleration within
``max_angular_acceleration``. The run lasts about 30 s; the speed and yaw rate profiles are
integrated into a path sampled every 20 ms, and the reference is the C2 spline through it
(:class:`.sampled.SampledReference`, whose derivatives are exact). Where the loop would
leave the square it is drawn tighter.
"""

from dataclasses import dataclass
import math
from typing import ClassVar, Dict, List, Tuple

import numpy as np

from .reference import ReferenceSample, Time
from .sampled import SampledReference, TimedPoint

LEVELS = (0.8, 0.25, 0.8, 0.5, 0.2, 0.8, 0.4)   # of max_speed: the speed's steps
HOLD = 0.8            # [s] each level held this long
CHIRP = 6.0           # [s] each chirp
CHIRP_BAND = (0.3, 2.5)   # [Hz]
YAW_LEVELS = (1.0, -1.0, 0.5, -0.5, 1.0, 0.0)   # of the yaw rate's room about the loop's
YAW_RAMP = 0.25       # [s] least time of a yaw rate step
MARGIN = 0.8          # every limit is used up to this share of it
SPACING = 0.02        # [s] the path's samples
STEP = 0.001          # [s] integration step of the profiles
LOOP = 0.22           # the loop's radius, as a share of the square's side
SHRINK = 0.85         # the loop drawn tighter by this when the path leaves the square
STRAIGHT = 0.3        # [s] straight from the start, then the loop bends in over as long


def _ramp(a: float, b: float, duration: float, t: np.ndarray) -> np.ndarray:
    """Return a raised-cosine step from a to b over ``duration`` [s], at times t from 0."""
    s = np.clip(t / duration, 0.0, 1.0)
    return a + (b - a) * 0.5 * (1.0 - np.cos(math.pi * s))


def _ramp_time(change: float, acceleration: float) -> float:
    """Return how long a raised-cosine step of ``change`` takes at peak ``acceleration``."""
    return max(0.5 * math.pi * abs(change) / acceleration, 0.05)


def _chirp(duration: float, amplitude, t: np.ndarray) -> np.ndarray:
    """Return a sine sweeping CHIRP_BAND over ``duration``, times ``amplitude(f)``, faded."""
    f0, f1 = CHIRP_BAND
    f = f0 + (f1 - f0) * t / duration
    phase = 2.0 * math.pi * (f0 * t + 0.5 * (f1 - f0) * t * t / duration)
    fade = np.clip(np.minimum(t, duration - t) / 0.5, 0.0, 1.0)
    fade = 0.5 * (1.0 - np.cos(math.pi * fade))
    return amplitude(f) * fade * np.sin(phase)


@dataclass(frozen=True)
class Identification:
    """Steps and chirps in speed and yaw rate inside a square (see the module doc)."""

    square: float = 2.0                    # [m] side of the square the run stays in
    max_speed: float = 0.22                # [m/s] the base's (and a wheel rim's) limit
    max_yaw_rate: float = 2.0              # [rad/s]
    max_acceleration: float = 0.5          # [m/s^2]
    max_angular_acceleration: float = 3.0  # [rad/s^2]
    track_width: float = 0.16              # [m] for the wheels' limit

    UNITS: ClassVar[Dict[str, str]] = {'square': 'm', 'max_speed': 'm/s',
                                       'max_yaw_rate': 'rad/s', 'max_acceleration': 'm/s^2',
                                       'max_angular_acceleration': 'rad/s^2',
                                       'track_width': 'm'}

    def __post_init__(self):
        for name in self.UNITS:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                msg = f'{name} must be > 0 {self.UNITS[name]}, got {value!r}'
                raise ValueError(msg)
        radius = LOOP * self.square
        while True:
            t, v, omega = self._profiles(radius)
            points, extent = self._path(t, v, omega)
            if extent <= 0.5 * self.square or radius < 1e-3 * self.square:
                break
            radius *= SHRINK
        object.__setattr__(self, '_reference', SampledReference(points,
                                                                start_velocity=(0.0, 0.0)))
        object.__setattr__(self, 'duration', float(t[-1]))
        object.__setattr__(self, 'loop_radius', radius)
        object.__setattr__(self, 'extent', extent)

    # --- the profiles ---------------------------------------------------------------------

    def _profiles(self, radius: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return times [s], speed [m/s] and yaw rate [rad/s] of the whole run."""
        half_track = 0.5 * self.track_width
        curvature = 1.0 / radius
        # the fastest speed whose wheels stay within the limit on the loop
        top = MARGIN * min(self.max_speed / (1.0 + curvature * half_track),
                           self.max_yaw_rate / curvature)
        accel = MARGIN * self.max_acceleration
        pieces: List[Tuple[np.ndarray, np.ndarray]] = []   # (speed, extra yaw rate)

        def add(speed: np.ndarray, extra=None) -> None:
            pieces.append((speed, np.zeros_like(speed) if extra is None else extra))

        def steps(levels, start: float) -> float:
            speed = start
            for level in levels:
                target = level * top / LEVELS[0]
                ramp = _ramp_time(target - speed, accel)
                add(_ramp(speed, target, ramp, np.arange(0.0, ramp, STEP)))
                add(np.full(int(round(HOLD / STEP)), target))
                speed = target
            return speed

        speed = steps(LEVELS, 0.0)
        # the speed's chirp about the middle of its room, its acceleration within the limit
        centre = 0.5 * top
        ramp = _ramp_time(centre - speed, accel)
        add(_ramp(speed, centre, ramp, np.arange(0.0, ramp, STEP)))
        room = 0.45 * top
        chirp_t = np.arange(0.0, CHIRP, STEP)
        add(centre + _chirp(CHIRP, lambda f: np.minimum(room, accel / (2.0 * math.pi * f)),
                            chirp_t))
        # the yaw rate's steps and chirp about the loop's, at the middle speed
        cruise = centre
        base_rate = cruise * curvature
        rate_room = max(MARGIN * min(self.max_yaw_rate, (self.max_speed - cruise) / half_track)
                        - base_rate, 0.0)
        yaw_accel = MARGIN * self.max_angular_acceleration
        extra = 0.0
        for level in YAW_LEVELS:
            target = level * rate_room
            ramp = max(_ramp_time(target - extra, yaw_accel), YAW_RAMP)
            ramp_t = np.arange(0.0, ramp, STEP)
            add(np.full(len(ramp_t), cruise), _ramp(extra, target, ramp, ramp_t))
            add(np.full(int(round(HOLD / STEP)), cruise),
                np.full(int(round(HOLD / STEP)), target))
            extra = target
        add(np.full(len(chirp_t), cruise),
            _chirp(CHIRP, lambda f: np.minimum(rate_room, yaw_accel / (2.0 * math.pi * f)),
                   chirp_t))
        ramp = _ramp_time(cruise, accel)
        add(_ramp(cruise, 0.0, ramp, np.arange(0.0, ramp + 0.5 * STEP, STEP)))
        speed = np.concatenate([p[0] for p in pieces])
        t = np.arange(len(speed)) * STEP
        # straight where it starts and stops: a curve at rest is a yaw rate of 0 / 0
        bend = np.minimum(np.clip((t - STRAIGHT) / STRAIGHT, 0.0, 1.0),
                          np.clip((t[-1] - ramp - t) / ramp, 0.0, 1.0))
        bend = 0.5 * (1.0 - np.cos(math.pi * bend))
        omega = speed * curvature * bend + np.concatenate([p[1] for p in pieces])
        return t, speed, omega

    @staticmethod
    def _path(t: np.ndarray, v: np.ndarray, omega: np.ndarray
              ) -> Tuple[List[TimedPoint], float]:
        """Integrate the profiles from the origin; return the sampled path and its extent."""
        # midpoint rule on a 1 ms grid: the heading, then the position
        theta = np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * STEP)])
        mid = 0.5 * (theta[1:] + theta[:-1])
        speed = 0.5 * (v[1:] + v[:-1])
        x = np.concatenate([[0.0], np.cumsum(speed * np.cos(mid) * STEP)])
        y = np.concatenate([[0.0], np.cumsum(speed * np.sin(mid) * STEP)])
        every = int(round(SPACING / STEP))
        index = np.arange(0, len(t), every)
        if index[-1] != len(t) - 1:
            index = np.append(index, len(t) - 1)
        points = [TimedPoint(float(t[i]), float(x[i]), float(y[i]), float(theta[i]))
                  for i in index]
        extent = float(max(np.max(np.abs(x)), np.max(np.abs(y))))
        return points, extent

    def sample(self, t: Time) -> ReferenceSample:
        """Return the reference at time(s) t [s] (at rest before 0 and after the end)."""
        return self._reference.sample(t)
