"""
References built from samples: time-stamped poses, or poses with a time law of our own.

:class:`SampledReference` passes a C2 curve through time-stamped points (x, y, optional
yaw, t): one cubic spline per axis in time (``scipy.interpolate.CubicSpline``, whose
derivatives are exact), so velocity, acceleration and jerk exist everywhere and the
feedforward of eq. (11) is the spline's second derivative. Two consecutive points at the
same place are a *dwell*: the reference stands there between their stamps, and the curve
is split around it, each piece ending and starting at rest.

A pose's yaw says which way the robot faces. Where it faces away from the direction of
travel, that stretch is driven in reverse (``direction`` -1: the reference heading is the
travel direction turned by pi, the speed negative); the speed passes through zero at each
cusp, which the spline does by itself since the points crowd together there.

:func:`time_law` times untimed poses (a planner's output): it smooths the polyline into an
arc-length spline, limits the speed along it by the maximum speed, the lateral
acceleration (v^2 kappa) and the yaw rate (v kappa), and runs a forward pass from the
robot's current speed and a backward pass to rest at the end (and at every cusp) within
the tangential acceleration. The result is a list of timed points for
:class:`SampledReference`.
"""

from dataclasses import dataclass
import math
from typing import List, NamedTuple, Optional, Sequence, Tuple

import numpy as np
from scipy.interpolate import CubicSpline

from .reference import MOVING, ReferenceSample, Time

SAME_PLACE = 1e-9   # [m] two points closer than this are one place (a dwell)
MAX_COORDINATE = 1e6   # [m] farther is no place a robot drives to (and overflows the splines)
MAX_PROFILE_POINTS = 500_000   # a time law's samples: 10 km at its 2 cm spacing
REVERSE_ALIGNMENT = 0.5   # cos(yaw - travel) beyond which a yaw says forward or reverse


class SampleError(ValueError):
    """Samples that make no reference: too few, stamps out of order, not finite."""


class TimedPoint(NamedTuple):
    """One point of a reference: where, when (if timed), and (optionally) facing where."""

    t: Optional[float]             # [s]; None in untimed poses
    x: float                       # [m]
    y: float                       # [m]
    yaw: Optional[float] = None    # [rad] the robot's heading there, if given


def _check_points(points: Sequence[TimedPoint], timed: bool) -> None:
    if len(points) < 2:
        msg = f'a reference needs at least 2 points, got {len(points)}'
        raise SampleError(msg)
    for i, p in enumerate(points):
        values = (p.x, p.y) + ((p.t,) if timed else ()) + \
            (() if p.yaw is None else (p.yaw,))
        if not all(math.isfinite(v) for v in values):
            msg = f'point {i} holds a value that is not finite: {tuple(p)}'
            raise SampleError(msg)
        if max(abs(p.x), abs(p.y)) > MAX_COORDINATE:
            msg = f'point {i} lies beyond {MAX_COORDINATE:g} m: ({p.x:g}, {p.y:g})'
            raise SampleError(msg)
    if timed:
        for i in range(1, len(points)):
            if not points[i].t > points[i - 1].t:
                what = 'repeats' if points[i].t == points[i - 1].t else 'goes back from'
                msg = (f'stamps must increase: point {i} at {points[i].t:g} s {what} '
                       f'point {i - 1} at {points[i - 1].t:g} s')
                raise SampleError(msg)


class _Piece(NamedTuple):
    """A spline between two stops, or a dwell (no spline: standing at ``point``)."""

    t0: float
    t1: float
    spline: Optional[CubicSpline] = None
    point: Optional[Tuple[float, float]] = None     # a dwell's place
    knots: Optional[np.ndarray] = None              # a spline's stamps
    direction: float = 1.0                          # a spline's sense: +1 or -1


class SampledReference:
    """A C2 reference through time-stamped points (see the module doc)."""

    def __init__(self, points: Sequence[TimedPoint], *,
                 start_velocity: Optional[Tuple[float, float]] = None):
        """
        Build the reference.

        :param points: at least 2, stamps strictly increasing
        :param start_velocity: (vx, vy) [m/s] at the first point; None: at rest when the
            first two points are a dwell or the path is timed from rest, else the
            spline's own (not-a-knot)
        :raises SampleError: naming the point and what is wrong
        """
        points = [TimedPoint(*p) for p in points]
        _check_points(points, timed=True)
        self.points = tuple(points)
        self.start = points[0].t              # [s]
        self.end = points[-1].t               # [s]
        self.duration = self.end - self.start
        self._pieces = self._split(points, start_velocity)
        self._headings = self._heading_table()

    # --- construction ---------------------------------------------------------------------

    def _split(self, points: List[TimedPoint],
               start_velocity: Optional[Tuple[float, float]]) -> Tuple[_Piece, ...]:
        """
        Cut the points into pieces at dwells and at cusps; each piece is one spline.

        A cusp is where the path turns back (consecutive steps point more than 90 degrees
        apart): the pieces on both sides end and start there at rest, so the speed passes
        through zero and the heading does not swing round.
        """
        pieces: List[_Piece] = []
        run = [points[0]]

        def close() -> None:
            if len(run) > 1:
                first = start_velocity if not pieces else (0.0, 0.0)
                pieces.append(self._piece(run, first))

        for i, p in enumerate(points[1:], start=1):
            last = run[-1]
            if math.hypot(p.x - last.x, p.y - last.y) <= SAME_PLACE:
                close()
                pieces.append(_Piece(last.t, p.t, point=(last.x, last.y)))
                run[:] = [p]
                continue
            run.append(p)
            if i + 1 < len(points):
                after = points[i + 1]
                step = (p.x - last.x, p.y - last.y)
                following = (after.x - p.x, after.y - p.y)
                if step[0] * following[0] + step[1] * following[1] < 0.0:
                    close()       # a cusp at p
                    run[:] = [p]
        close()
        return tuple(pieces)

    @staticmethod
    def _piece(run: List[TimedPoint], start_velocity) -> _Piece:
        """Return the spline through a run, at rest at its end (a stop, a cusp or the last)."""
        t = np.array([p.t for p in run])
        xy = np.array([[p.x, p.y] for p in run])
        if start_velocity is None:
            start = 'not-a-knot' if len(run) > 3 else (1, np.zeros(2))
        else:
            start = (1, np.asarray(start_velocity, dtype=float))
        spline = CubicSpline(t, xy, bc_type=(start, (1, np.zeros(2))))
        # which way the robot faces: forward unless the yaws say it faces away
        votes = 0.0
        for i in range(len(run) - 1):
            v = spline(0.5 * (t[i] + t[i + 1]), 1)
            yaws = [p.yaw for p in (run[i], run[i + 1]) if p.yaw is not None]
            if yaws and math.hypot(*v) > MOVING:
                travel = math.atan2(v[1], v[0])
                facing = math.atan2(sum(math.sin(a) for a in yaws),
                                    sum(math.cos(a) for a in yaws))
                votes += _vote(math.cos(facing - travel))
        direction = -1.0 if votes < 0.0 else 1.0
        return _Piece(t[0], t[-1], spline, knots=t, direction=direction)

    def _heading_table(self) -> Tuple[np.ndarray, np.ndarray]:
        """
        Return the start times and headings of every knot interval, for standing still.

        Each heading is that of the interval's chord (turned by pi in reverse): robust
        where the spline itself barely moves (a start from rest, a cusp, a dwell).
        """
        starts, headings = [], []
        for piece in self._pieces:
            if piece.spline is None:
                continue
            xy = piece.spline(piece.knots)
            for i in range(len(piece.knots) - 1):
                dx, dy = (xy[i + 1] - xy[i]) * piece.direction
                starts.append(piece.knots[i])
                headings.append(math.atan2(dy, dx))
        if not starts:
            yaws = [p.yaw for p in self.points if p.yaw is not None]
            return np.array([self.start]), np.array([yaws[0] if yaws else 0.0])
        return np.array(starts), np.array(headings)

    # --- evaluation -----------------------------------------------------------------------

    def _evaluate(self, t: np.ndarray):
        """Return x, y, vx, vy, ax, ay, jx, jy and the direction at times t (arrays)."""
        t = np.clip(np.asarray(t, dtype=float), self.start, self.end)
        out = np.zeros((8, t.size))
        direction = np.ones(t.size)
        for piece in self._pieces:
            inside = (t >= piece.t0) & (t <= piece.t1)
            if not inside.any():
                continue
            ti = t[inside]
            if piece.spline is None:
                out[0, inside], out[1, inside] = piece.point
                continue
            for order in range(4):
                values = piece.spline(ti, order)
                out[2 * order, inside], out[2 * order + 1, inside] = values[:, 0], values[:, 1]
            direction[inside] = piece.direction
        return (*out, direction)

    def sample(self, t: Time) -> ReferenceSample:
        """
        Return the reference at time(s) t [s].

        Before the start and after the end it stands at the first and the last point.
        """
        if np.ndim(t) == 0:
            return self._sample_one(float(t))
        times = np.atleast_1d(np.asarray(t, dtype=float))
        x, y, vx, vy, ax, ay, jx, jy, direction = self._evaluate(times)
        beyond = (times < self.start) | (times > self.end)
        for array in (vx, vy, ax, ay, jx, jy):
            array[beyond] = 0.0
        table_t, table_heading = self._headings
        interval = np.maximum(np.searchsorted(table_t, times, side='right') - 1, 0)
        rest = table_heading[interval]
        return ReferenceSample(times, x, y, vx, vy, ax, ay, jx, jy, direction, rest)

    def _sample_one(self, t: float) -> ReferenceSample:
        """
        Return :meth:`sample` of one time, the same values without the masks over arrays.

        A controller following a Path asks for one time every cycle: the array form cost
        about 0.3 ms a call here. Each piece's spline is evaluated as the array form does
        (the same call, so the same bits), a later piece overwriting an earlier one at a
        shared stamp as there.
        """
        clipped = min(max(t, self.start), self.end)
        values = [0.0] * 8      # x, y, vx, vy, ax, ay, jx, jy
        direction = 1.0
        for piece in self._pieces:
            if not piece.t0 <= clipped <= piece.t1:
                continue
            if piece.spline is None:
                values[0], values[1] = piece.point
                continue
            for order in range(4):
                value = piece.spline(clipped, order)
                values[2 * order], values[2 * order + 1] = float(value[0]), float(value[1])
            direction = piece.direction
        if t < self.start or t > self.end:
            values[2:] = [0.0] * 6
        table_t, table_heading = self._headings
        interval = int(np.searchsorted(table_t, t, side='right')) - 1
        rest = float(table_heading[max(interval, 0)])
        return ReferenceSample(t, *values, direction, rest)


def _distinct_places(points: List[TimedPoint], spacing: float) -> List[TimedPoint]:
    """
    Return the points without repeated places (a time law stops only at cusps and the end).

    :raises SampleError: on too few points, all at one place, or a path too long to sample
    """
    _check_points(points, timed=False)
    kept = [points[0]]
    for p in points[1:]:
        if math.hypot(p.x - kept[-1].x, p.y - kept[-1].y) > SAME_PLACE:
            kept.append(p)
    if len(kept) < 2:
        msg = 'the poses do not go anywhere: every point is at the same place'
        raise SampleError(msg)
    length = sum(math.hypot(b.x - a.x, b.y - a.y) for a, b in zip(kept, kept[1:]))
    if length / spacing > MAX_PROFILE_POINTS:
        msg = (f'the path is {length / 1e3:.3g} km long; a time law samples it every '
               f'{spacing:g} m, so at most {MAX_PROFILE_POINTS * spacing / 1e3:g} km')
        raise SampleError(msg)
    return kept


def _speed_profile(kappa: np.ndarray, ds: np.ndarray, speed0: float, max_speed: float,
                   max_acceleration: float, max_lateral_acceleration: float,
                   max_angular_speed: float) -> np.ndarray:
    """Return the speed at each resampled point of one stretch: limits, then a_max both ways."""
    limit = np.full(kappa.size, max_speed)
    curved = np.abs(kappa) > 1e-12
    limit[curved] = np.minimum(limit[curved], np.minimum(
        np.sqrt(max_lateral_acceleration / np.abs(kappa[curved])),
        max_angular_speed / np.abs(kappa[curved])))
    v = limit.copy()
    v[0] = min(speed0, limit[0])
    for i in range(1, v.size):           # forward: accelerate within a_max
        v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2.0 * max_acceleration * ds[i - 1]))
    v[-1] = 0.0                          # rest at the end of every stretch
    for i in reversed(range(v.size - 1)):  # backward: brake within a_max
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2.0 * max_acceleration * ds[i]))
    return v


def time_law(points: Sequence[TimedPoint], *, max_speed: float, max_acceleration: float,
             max_lateral_acceleration: float, max_angular_speed: float,
             start_speed: float = 0.0, start_time: float = 0.0,
             spacing: float = 0.02) -> List[TimedPoint]:
    """
    Time untimed poses along their arc length (see the module doc).

    :param points: the poses (their t is ignored); yaw, where given, marks reverse stretches
    :param max_speed: |v| limit [m/s], > 0
    :param max_acceleration: tangential acceleration limit [m/s^2], > 0
    :param max_lateral_acceleration: v^2 kappa limit [m/s^2], > 0
    :param max_angular_speed: v kappa limit [rad/s], > 0
    :param start_speed: the robot's current speed [m/s] (its magnitude is used)
    :param start_time: the stamp of the first point [s]
    :param spacing: arc-length step of the profile [m]
    :return: timed points every ``spacing`` along the path, at rest at the end
    :raises SampleError: on too few points, a zero-length path or a bad limit
    """
    for name, value in (('max_speed', max_speed), ('max_acceleration', max_acceleration),
                        ('max_lateral_acceleration', max_lateral_acceleration),
                        ('max_angular_speed', max_angular_speed), ('spacing', spacing)):
        if not (math.isfinite(value) and value > 0.0):
            msg = f'{name} must be a finite number > 0, got {value!r}'
            raise SampleError(msg)
    kept = _distinct_places([TimedPoint(*p) for p in points], spacing)
    stretches = _direction_stretches(kept)
    timed: List[TimedPoint] = []
    t = start_time
    speed0 = min(abs(start_speed), max_speed)
    for stretch, reverse in stretches:
        xs, ys, kappa = _resample(stretch, spacing, reverse)
        ds = np.hypot(np.diff(xs), np.diff(ys))
        v = _speed_profile(kappa, ds, speed0, max_speed, max_acceleration,
                           max_lateral_acceleration, max_angular_speed)
        yaw_offset = math.pi if reverse else 0.0
        for i in range(xs.size):
            if i or not timed:
                heading = math.atan2(ys[min(i + 1, xs.size - 1)] - ys[max(i - 1, 0)],
                                     xs[min(i + 1, xs.size - 1)] - xs[max(i - 1, 0)])
                yaw = math.remainder(heading + yaw_offset, 2.0 * math.pi)
                timed.append(TimedPoint(t, float(xs[i]), float(ys[i]), yaw))
            if i < xs.size - 1:
                mean = 0.5 * (v[i] + v[i + 1])
                # at rest at both ends (a stretch shorter than the spacing): accelerate
                # over its first half and brake over the second
                t += ds[i] / mean if mean > 0.0 else 2.0 * math.sqrt(ds[i] / max_acceleration)
        speed0 = 0.0                         # every later stretch starts at a cusp
    return timed


def _vote(alignment: float) -> float:
    """
    Return +1 (forward), -1 (reverse) or 0 (no say) for cos(yaw - travel direction).

    Only a yaw clearly facing away (more than 120 degrees from the travel direction) makes
    a reverse stretch, and only one clearly along it a forward one: a planner that leaves
    every orientation at the identity, whatever the direction, is then driven forward
    wherever its path turns by less than 120 degrees from +x.
    """
    if alignment < -REVERSE_ALIGNMENT:
        return -1.0
    return 1.0 if alignment > REVERSE_ALIGNMENT else 0.0


def _direction_stretches(points: List[TimedPoint]) -> List[Tuple[List[TimedPoint], bool]]:
    """
    Split poses where the yaw turns from facing the travel direction to facing away.

    :return: each stretch's poses (the pose between two stretches ends one and starts the
        next) and whether it is driven in reverse
    """
    reverse = []
    for i in range(len(points) - 1):
        a, b = points[i], points[i + 1]
        travel = math.atan2(b.y - a.y, b.x - a.x)
        yaws = [p.yaw for p in (a, b) if p.yaw is not None]
        facing = travel if not yaws else math.atan2(sum(math.sin(y) for y in yaws),
                                                    sum(math.cos(y) for y in yaws))
        reverse.append(_vote(math.cos(facing - travel)) < 0.0)
    stretches, start = [], 0
    for i in range(1, len(reverse) + 1):
        if i == len(reverse) or reverse[i] != reverse[i - 1]:
            stretches.append((points[start:i + 1], reverse[i - 1]))
            start = i
    return stretches


def _resample(points: List[TimedPoint], spacing: float, reverse: bool):
    """
    Return x, y and the curvature every ``spacing`` along a smooth curve through points.

    Where an end point has a yaw, the curve leaves or arrives along it (turned by pi in
    reverse): at a cusp the two stretches then share one tangent, so the heading is
    continuous through the stop and the robot need not turn on the spot.
    """
    xy = np.array([[p.x, p.y] for p in points])
    chord = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))))
    ends = []
    for p, (a, b) in ((points[0], points[:2]), (points[-1], points[-2:])):
        lead = math.atan2(b.y - a.y, b.x - a.x)      # the chord at that end, along the path
        tangent = None if p.yaw is None else p.yaw + (math.pi if reverse else 0.0)
        if tangent is None or math.cos(tangent - lead) < REVERSE_ALIGNMENT:
            # natural: no bending at a free end, nor where the yaw is far from the path
            # (an identity orientation a planner did not fill)
            ends.append((2, np.zeros(2)))
        else:
            ends.append((1, np.array([math.cos(tangent), math.sin(tangent)])))
    spline = CubicSpline(chord, xy, bc_type=tuple(ends))
    count = max(2, int(math.ceil(chord[-1] / spacing)) + 1)
    s = np.linspace(0.0, chord[-1], count)
    p, d1, d2 = spline(s), spline(s, 1), spline(s, 2)
    speed = np.hypot(d1[:, 0], d1[:, 1])
    kappa = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.maximum(speed, 1e-12) ** 3
    return p[:, 0], p[:, 1], kappa


def timed_reference(points: Sequence[TimedPoint], *, max_speed: float,
                    max_acceleration: float, max_lateral_acceleration: float,
                    max_angular_speed: float, start_speed: float = 0.0,
                    start_time: float = 0.0) -> SampledReference:
    """
    Return the reference that drives untimed poses by :func:`time_law`.

    It leaves the first pose at ``start_speed`` along the path (at rest when 0) and ends
    at rest on the last.
    """
    timed = time_law(points, max_speed=max_speed, max_acceleration=max_acceleration,
                     max_lateral_acceleration=max_lateral_acceleration,
                     max_angular_speed=max_angular_speed, start_speed=start_speed,
                     start_time=start_time)
    first, second = timed[0], timed[1]
    chord = math.atan2(second.y - first.y, second.x - first.x)
    speed = min(abs(start_speed), max_speed)
    return SampledReference(timed, start_velocity=(speed * math.cos(chord),
                                                   speed * math.sin(chord)))


LIMIT_UNITS = {'max_speed': 'm/s', 'max_acceleration': 'm/s^2',
               'max_lateral_acceleration': 'm/s^2', 'max_angular_speed': 'rad/s',
               'start_speed': 'm/s'}


@dataclass(frozen=True)
class Waypoints:
    """
    A reference through waypoints.

    It follows their stamps when every point has one; else :func:`time_law` times them
    within the limits, from ``start_speed`` to rest.
    """

    points: Tuple[TimedPoint, ...]
    max_speed: float = 0.3                   # [m/s]
    max_acceleration: float = 0.5            # [m/s^2] along the path
    max_lateral_acceleration: float = 0.5    # [m/s^2] v^2 kappa
    max_angular_speed: float = 1.5           # [rad/s] v kappa
    start_speed: float = 0.0                 # [m/s] the robot's speed at the first point

    def __post_init__(self):
        for name, unit in LIMIT_UNITS.items():
            value = getattr(self, name)
            low_ok = value >= 0.0 if name == 'start_speed' else value > 0.0
            if not (math.isfinite(value) and low_ok):
                relation = '>= 0' if name == 'start_speed' else '> 0'
                msg = f'{name} must be {relation} {unit}, got {value!r}'
                raise ValueError(msg)
        points = tuple(TimedPoint(*p) for p in self.points)
        object.__setattr__(self, 'points', points)
        try:
            if all(p.t is not None for p in points):
                reference = SampledReference(points)
            else:
                reference = timed_reference(
                    points, max_speed=self.max_speed, max_acceleration=self.max_acceleration,
                    max_lateral_acceleration=self.max_lateral_acceleration,
                    max_angular_speed=self.max_angular_speed, start_speed=self.start_speed)
        except SampleError as error:
            msg = f'points {error}'
            raise ValueError(msg) from None
        object.__setattr__(self, '_reference', reference)

    @property
    def reference(self) -> SampledReference:
        """Return the timed reference the waypoints make."""
        return self._reference

    @property
    def duration(self) -> float:
        """Return the time from the first point to rest at the last [s]."""
        return self._reference.end

    def sample(self, t: Time) -> ReferenceSample:
        """Return the reference at time(s) t [s]."""
        return self._reference.sample(t)
