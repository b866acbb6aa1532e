"""
Following a user's Path: what the controller does with each plan it receives.

A planner publishes a list of poses, stamped or not. :class:`PlanFollower` turns each one
into the reference the law tracks and decides what a new plan means:

- stamped poses are followed by their stamps (:class:`.trajectories.SampledReference`);
- poses whose stamps are all zero (a planner's untimed output) get a time law from the
  robot's current speed, starting now (:func:`.trajectories.timed_reference`);
- the same plan again changes nothing;
- a different plan while one is being followed replaces it without a jump: for
  ``blend_time`` the reference moves from the old to the new one along a quintic
  smoothstep, so the reference's position, velocity and acceleration stay continuous and
  so does the command;
- an empty plan cancels: the robot is brought to rest.

:meth:`PlanFollower.goal_reached` says when the robot has come to rest at the end.
"""

from dataclasses import dataclass
import math
from typing import NamedTuple, Optional, Sequence, Tuple

from .model import Pose2D
from .trajectories import ReferenceSample, SampledReference, timed_reference, TimedPoint


class PlanEvent(str):
    """What receiving a plan did; the value is what the controller logs."""


NEW = PlanEvent('following a new plan')
SAME = PlanEvent('the same plan again: nothing changes')
REPLACED = PlanEvent('a new plan replaces the one being followed')
CANCELLED = PlanEvent('an empty plan: cancelling, bringing the robot to rest')


@dataclass(frozen=True)
class PlanLimits:
    """The time law's limits for untimed plans."""

    max_speed: float = 0.2                   # [m/s]
    max_acceleration: float = 0.5            # [m/s^2]
    max_lateral_acceleration: float = 0.5    # [m/s^2]
    max_angular_speed: float = 1.5           # [rad/s]


def smoothstep(tau: float) -> Tuple[float, float, float, float]:
    """Return the quintic smoothstep s(tau) on [0, 1] and its first three derivatives."""
    if tau <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0, 0.0
    t2, t3 = tau * tau, tau * tau * tau
    return (t3 * (10.0 - 15.0 * tau + 6.0 * t2), 30.0 * t2 * (1.0 - tau) ** 2,
            60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau),
            60.0 * (1.0 - 6.0 * tau + 6.0 * t2))


def blend(old: ReferenceSample, new: ReferenceSample, s: Tuple[float, float, float, float],
          duration: float) -> ReferenceSample:
    """Return old + s (new - old) with the derivatives of the product, s over ``duration``."""
    s0, s1, s2, s3 = s[0], s[1] / duration, s[2] / duration ** 2, s[3] / duration ** 3

    def mix(p, v, a, j):
        dp, dv, da, dj = (getattr(new, n) - getattr(old, n) for n in (p, v, a, j))
        return (getattr(old, p) + s0 * dp,
                getattr(old, v) + s0 * dv + s1 * dp,
                getattr(old, a) + s0 * da + 2.0 * s1 * dv + s2 * dp,
                getattr(old, j) + s0 * dj + 3.0 * s1 * da + 3.0 * s2 * dv + s3 * dp)

    x, vx, ax, jx = mix('x', 'vx', 'ax', 'jx')
    y, vy, ay, jy = mix('y', 'vy', 'ay', 'jy')
    current = new if s0 >= 0.5 else old
    return ReferenceSample(new.t, x, y, vx, vy, ax, ay, jx, jy, current.direction,
                           current.rest_heading)


class _Blend(NamedTuple):
    old: SampledReference
    start: float       # [s]
    duration: float    # [s]


class PlanFollower:
    """The plan being followed (see the module doc)."""

    def __init__(self, limits: PlanLimits = PlanLimits(), blend_time: float = 1.0):
        self.limits = limits
        self.blend_time = blend_time
        self.reference: Optional[SampledReference] = None
        self._points: Optional[Tuple[TimedPoint, ...]] = None
        self._blend: Optional[_Blend] = None

    @property
    def active(self) -> bool:
        """Return whether there is a plan to follow."""
        return self.reference is not None

    def receive(self, points: Sequence[TimedPoint], now: float, speed: float) -> PlanEvent:
        """
        Take a plan received at ``now`` [s] while the robot moves at ``speed`` [m/s].

        :param points: the plan's poses; t None (or every t 0) for an untimed plan
        :raises SampleError: if the poses make no reference (the old plan stays)
        """
        points = tuple(TimedPoint(*p) for p in points)
        if not points:
            self.reference, self._points, self._blend = None, None, None
            return CANCELLED
        if points == self._points:
            return SAME
        untimed = all(p.t is None or p.t == 0.0 for p in points)
        if untimed:
            reference = timed_reference([TimedPoint(None, p.x, p.y, p.yaw) for p in points],
                                        start_speed=abs(speed), start_time=now,
                                        max_speed=self.limits.max_speed,
                                        max_acceleration=self.limits.max_acceleration,
                                        max_lateral_acceleration=(
                                            self.limits.max_lateral_acceleration),
                                        max_angular_speed=self.limits.max_angular_speed)
        else:
            reference = SampledReference(points)
        old = self.reference
        event = NEW if old is None else REPLACED
        self._blend = None
        if old is not None and self.blend_time > 0.0 and now <= old.end:
            self._blend = _Blend(old, now, self.blend_time)
        self.reference, self._points = reference, points
        return event

    def sample(self, t: float) -> ReferenceSample:
        """Return the reference at time t [s] (call while :attr:`active`)."""
        new = self.reference.sample(t)
        b = self._blend
        if b is None or t >= b.start + b.duration:
            return new
        return blend(b.old.sample(t), new, smoothstep((t - b.start) / b.duration),
                     b.duration)

    @property
    def span(self) -> Tuple[Optional[float], Optional[float]]:
        """Return the first and last stamp [s] of the plan (None, None without one)."""
        if self.reference is None:
            return None, None
        start = self.reference.start
        if self._blend is not None:
            start = min(start, self._blend.start)
        return start, self.reference.end

    def distance_to_goal(self, pose: Pose2D) -> float:
        """Return how far [m] a pose is from the plan's last pose (call while active)."""
        goal = self.reference.points[-1]
        return math.hypot(pose.x - goal.x, pose.y - goal.y)

    def goal_reached(self, t: float, pose: Pose2D, speed: float, tolerance: float,
                     rest_speed: float = 0.01) -> bool:
        """Return whether the plan has ended and the robot rests within tolerance [m]."""
        if self.reference is None or t < self.reference.end:
            return False
        return self.distance_to_goal(pose) <= tolerance and abs(speed) <= rest_speed

    def clear(self) -> None:
        """Forget the plan (the goal was reached)."""
        self.reference, self._points, self._blend = None, None, None
