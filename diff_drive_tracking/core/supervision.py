"""
What a controller on a real base does around the law: decide whether it may track.

The law of :mod:`.control` assumes fresh odometry and a reference at the same instant. A
controller node must also cope with inputs that are missing or stale, with a reference
stream whose samples do not fall on the odometry stamps, and with the end of the
trajectory. This module holds those decisions as pure functions:

- :func:`input_status`: track, wait, or stop, and why;
- :func:`may_answer`: whether an odometry message can be answered now or must wait;
- :func:`reference_at`: the reference at the odometry stamp, from received samples
  (:func:`references_at` for many stamps at once);
- :func:`ramp_to_rest`: the command that brings the robot to rest at the end;
- :class:`Overruns`: the control periods a timer missed, for a report per second;
- :class:`CycleTimes`: how long the recent cycles took to compute, as quantiles
  (:func:`nearest_rank`).
"""

import bisect
from collections import deque
from dataclasses import dataclass, field
import enum
import math
import re
from typing import Deque, List, Optional, Sequence, Tuple

from .model import Twist2D
from .trajectories import ReferenceSample


class Status(str, enum.Enum):
    """What the controller does this cycle; the value is the reason it logs."""

    TRACKING = 'tracking the reference'
    NO_ODOMETRY = 'no odometry received yet'
    NO_REFERENCE = 'no reference received yet'
    NO_POSE = 'no localization pose received yet'
    STALE_POSE = 'the robot has moved further than max_dead_reckoning on odometry alone ' \
        'since the last localization pose'
    NO_TRAJECTORY = 'no trajectory (reference/path) received yet'
    FRAME_MISMATCH = 'the pose and the reference are in different frames'
    STALE_ODOMETRY = 'odometry is older than the input timeout'
    FUTURE_ODOMETRY = 'odometry is stamped ahead of the controller clock by more than ' \
        'the input timeout'
    LAW_FAILED = 'the law gave no finite command'
    STALE_REFERENCE = 'reference is older than the input timeout'
    NOT_STARTED = 'the trajectory has not started yet'
    FINISHED = 'the trajectory has ended'

    @property
    def commands_zero(self) -> bool:
        """Return whether the safe command for this status is zero velocity."""
        return self not in (Status.TRACKING, Status.FINISHED)

    @property
    def severity(self) -> str:
        """
        Return how a monitor should rate this status: ok, warn or error.

        ok: tracking, or at rest after the end; warn: waiting for an input that has not come
        yet, or for the trajectory to start; error: an input went bad (stale, in the
        future, in another frame) or the law failed, and the robot is held.
        """
        if not self.commands_zero:
            return 'ok'
        return 'warn' if self in WAITING else 'error'


WAITING = (Status.NO_ODOMETRY, Status.NO_REFERENCE, Status.NO_POSE, Status.NO_TRAJECTORY,
           Status.NOT_STARTED)


def input_status(now: float, odometry_stamp: Optional[float],
                 reference_stamp: Optional[float], timeout: float,
                 end_time: Optional[float], start_time: Optional[float] = None, *,
                 trajectory_known: bool = True) -> Status:
    """
    Decide from the input stamps whether the controller may track.

    :param now: the controller clock [s]
    :param odometry_stamp: stamp of the latest valid odometry [s], None if none yet
    :param reference_stamp: stamp of the latest valid reference [s], None if none yet
    :param timeout: the input timeout [s]; an input older than this is stale
    :param end_time: the reference's last stamp [s] if known, else None
    :param start_time: the reference's first stamp [s] if known, else None; odometry
        stamped before it gets zero velocity (no reference exists yet to extrapolate to)
    :param trajectory_known: whether the trajectory (its Path) is known; a reference
        stream alone is not tracked, since its end and its next samples are unknown
    :return: the status; every status but TRACKING and FINISHED means zero velocity
    """
    if odometry_stamp is None:
        return Status.NO_ODOMETRY
    if now - odometry_stamp > timeout:
        return Status.STALE_ODOMETRY
    if odometry_stamp - now > timeout:
        # freshness both ways: a base clock far ahead (or one stray stamp) would otherwise
        # keep the robot driving on a single message
        return Status.FUTURE_ODOMETRY
    if not trajectory_known:
        return Status.NO_TRAJECTORY
    if end_time is not None and odometry_stamp > end_time:
        return Status.FINISHED
    if start_time is not None and odometry_stamp < start_time:
        return Status.NOT_STARTED
    if reference_stamp is None:
        return Status.NO_REFERENCE
    if now - reference_stamp > timeout:
        return Status.STALE_REFERENCE
    return Status.TRACKING


def may_answer(stamp: float, latest_reference: Optional[float], waited: float,
               timeout: float, start_time: Optional[float] = None,
               end_time: Optional[float] = None) -> bool:
    """
    Decide whether an odometry sample can be answered now (odometry trigger).

    It can once a reference stamped at or after it has arrived; at once when it lies
    before the reference's start or after its end (the answer does not need one); and,
    so that a missing reference still stops the robot, once it has waited longer than
    the input timeout.

    :param stamp: the odometry stamp [s]
    :param latest_reference: stamp of the latest reference received [s], None if none
    :param waited: how long this odometry has waited, on the controller clock [s]
    :param timeout: the input timeout [s]
    :param start_time: the reference's first stamp [s] if known
    :param end_time: the reference's last stamp [s] if known
    """
    return ((latest_reference is not None and latest_reference >= stamp) or
            (start_time is not None and stamp < start_time) or
            (end_time is not None and stamp > end_time) or
            waited > timeout)


def _stamp(sample: ReferenceSample) -> float:
    return sample.t


def reference_at(samples: Sequence[ReferenceSample], t: float) -> ReferenceSample:
    """
    Return the reference at time t [s] from received samples (oldest first).

    The latest sample stamped at or before t is moved to t by :meth:`ReferenceSample.shifted`;
    if all samples are later than t, the earliest one is moved back. A sample stamped
    exactly at t is returned unchanged. One sorted search (a control cycle, every cycle).

    :raises ValueError: if there are no samples
    """
    if not samples:
        msg = 'reference_at needs at least one reference sample'
        raise ValueError(msg)
    base = samples[-1]
    if base.t > t:    # not the latest sample (the usual one): search
        base = samples[max(bisect.bisect_right(samples, t, key=_stamp) - 1, 0)]
    return base if base.t == t else base.shifted(t - base.t)


def references_at(samples: Sequence[ReferenceSample], times: Sequence[float]
                  ) -> List[ReferenceSample]:
    """
    Return :func:`reference_at` of every time in ``times``, by one sorted search each.

    For a whole run (analysis of a bag): a scan from the first sample for every time made
    the cost grow with the square of the run's length.

    :raises ValueError: if there are no samples
    """
    if not samples:
        msg = 'references_at needs at least one reference sample'
        raise ValueError(msg)
    stamps = [sample.t for sample in samples]
    found = []
    for t in times:
        base = samples[max(bisect.bisect_right(stamps, t) - 1, 0)]
        found.append(base if base.t == t else base.shifted(t - base.t))
    return found


def ramp_to_rest(v: float, max_linear_acceleration: float, dt: float) -> Twist2D:
    """
    Return the next command on the way to rest: |v| reduced by at most a_max dt, omega 0.

    :param v: the speed commanded last [m/s]
    :param max_linear_acceleration: the deceleration to use [m/s^2], > 0
    :param dt: the control period [s]
    :return: the command; exactly (0, 0) once the robot is at rest
    """
    step = max_linear_acceleration * dt
    return Twist2D(0.0 if abs(v) <= step else v - math.copysign(step, v), 0.0)


@dataclass
class Overruns:
    """
    Count the control periods a periodic cycle missed (a callback that came late).

    :meth:`tick` is called at every cycle with the clock it runs on; a gap of n periods
    counts n - 1 missed ones. :meth:`report` returns (missed, periods) once per
    ``report_period`` of the same clock when more than ``tolerated`` of the periods were
    missed (a single late callback is no overload), and starts counting again.
    """

    period: float                 # [s] the nominal control period
    report_period: float = 1.0    # [s] between reports, on the cycles' clock
    tolerated: float = 0.02       # share of missed periods that goes unreported
    missed: int = 0               # missed periods since the last report
    cycles: int = 0               # cycles run since the last report
    total_missed: int = 0         # missed periods since the start
    total_cycles: int = 0         # cycles run since the start
    _last: Optional[float] = None
    _since: Optional[float] = None

    def tick(self, now: float) -> None:
        """Count one cycle run at ``now`` [s] on its clock."""
        if self._last is not None and now > self._last:
            late = int(round((now - self._last) / self.period)) - 1
            if late > 0:
                self.missed += late
                self.total_missed += late
        self._last = now
        self.cycles += 1
        self.total_cycles += 1

    @property
    def overloaded(self) -> bool:
        """Return whether more than ``tolerated`` of all periods so far were missed."""
        return self.total_missed > self.tolerated * (self.total_missed + self.total_cycles)

    def report(self, now: float) -> Optional[Tuple[int, int]]:
        """Return (missed, periods) over the last report period if too many were missed."""
        if self._since is None:
            self._since = now
        if now - self._since < self.report_period:
            return None
        missed, periods = self.missed, self.missed + self.cycles
        self.missed, self.cycles, self._since = 0, 0, now
        return (missed, periods) if missed > self.tolerated * periods else None

    def total_line(self) -> str:
        """Return the closing line: every period missed since the start, of all of them."""
        return TOTAL_LINE.format(missed=self.total_missed,
                                 periods=self.total_missed + self.total_cycles)

    @staticmethod
    def read_total(text: str) -> Optional[Tuple[int, int]]:
        """Return (missed, periods) of the last closing line in ``text``, None if none."""
        found = TOTAL_PATTERN.findall(text)
        return (int(found[-1][0]), int(found[-1][1])) if found else None


TOTAL_LINE = 'missed {missed} of {periods} control periods in all'
TOTAL_PATTERN = re.compile(r'missed (\d+) of (\d+) control periods in all')


CYCLE_WINDOW = 500   # cycles whose compute times are kept (10 s at 50 Hz)


@dataclass
class CycleTimes:
    """The compute times of the last ``window`` cycles [s] and their quantiles."""

    window: int = CYCLE_WINDOW
    _times: Deque[float] = field(default_factory=deque)

    def add(self, seconds: float) -> None:
        """Keep one cycle's compute time [s]; the oldest goes beyond the window."""
        self._times.append(seconds)
        if len(self._times) > self.window:
            self._times.popleft()

    def quantile(self, share: float) -> float:
        """Return the ``share`` quantile of the kept times [s] (nearest rank; NaN: none)."""
        return nearest_rank(self._times, share)


def nearest_rank(values: Sequence[float], share: float) -> float:
    """Return the ``share`` quantile of ``values`` by nearest rank, in [0, 1]; NaN if empty."""
    if not values:
        return math.nan
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, math.ceil(share * len(ordered)) - 1))]
