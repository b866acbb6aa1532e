"""
Following a user's Path: what the controller does with each plan it receives.

A planner publishes a list of poses, stamped or not. :class:`PlanFollower` turns each one
into the reference the law tracks and decides what a new plan means:

- stamped poses are followed by their stamps (:class:`.trajectories.SampledReference`);
- poses whose stamps are all zero (a planner's untimed output) get a time law from the
  robot's current speed, starting now (:func:`.trajectories.timed_reference`);
- the same plan again changes nothing, whether it is being followed or was the last one
  finished: planners republish (for late joiners, on reconnect), and a repeat of a
  finished plan must not drive it again. Equality is by content: the frame and every pose
  (position, orientation and stamp), not the header stamp, which a planner may renew;
- an untimed plan received while another is followed continues the motion: it is timed
  from the point of the new path nearest to where the reference is now, at the reference's
  speed, so a planner that replans from the nearest pose (Nav2's planner server, once a
  second) neither restarts the robot from rest nor pulls it back to a pose it passed;
- a robot at rest within the goal tolerance of a new plan's end, where that end is also
  the part of the plan nearest to it (a replan that is only the remaining piece of the
  plan just finished), stays at rest (:data:`AT_GOAL`); a plan whose end is farther away,
  or that leads away and back (a loop), is followed;
- a different stamped plan while one is being followed replaces it without a jump: for
  ``blend_time`` the reference moves from the old to the new one along a quintic
  smoothstep, so the reference's position, velocity and acceleration stay continuous and
  so does the command;
- an empty plan cancels: the robot is brought to rest.

:meth:`PlanFollower.goal_reached` says when the robot has come to rest at the end.
:class:`PlanPhases` is what the controller does with the plan from cycle to cycle: idle,
following it (then ramping to rest at its end and saying how near the goal it stopped), or
stopping after a cancel.
"""

from dataclasses import dataclass
import enum
import math
from typing import List, NamedTuple, Optional, Sequence, Tuple

import numpy as np

from .laws import Preview
from .model import Pose2D
from .supervision import Status
from .tracker import CycleOutput, Odometry, Tracker
from .trajectories import ReferenceSample, SampledReference, timed_reference, TimedPoint
from .trajectories.reference import stacked


class PlanEvent(str):
    """What receiving a plan did; the value is what the controller logs."""


NEW = PlanEvent('following a new plan')
SAME = PlanEvent('the same plan again: nothing changes')
REPLACED = PlanEvent('a new plan replaces the one being followed')
CANCELLED = PlanEvent('an empty plan: cancelling, bringing the robot to rest')
AT_GOAL = PlanEvent('the robot is at rest at the end of the new plan already: staying at rest')
CONTINUED = PlanEvent('a new plan continues the motion from the nearest point of its path')
REST_SPEED = 0.01        # [m/s] slower than this the robot is at rest
CONTINUE_DISTANCE = 0.5  # [m] a new untimed plan this near the reference continues from it
GOAL_SETTLE = 1.0        # [s] a plan is tracked this long past its end, then ramped to rest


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
        self._blend: Optional[_Blend] = None
        self._identity: Optional[Tuple] = None   # (frame, poses) of the plan followed
        self._finished: Optional[Tuple] = None   # and of the last one finished or refused
        self._preview: Optional[Tuple[SampledReference, Preview]] = None   # of the plan

    @property
    def active(self) -> bool:
        """Return whether there is a plan to follow."""
        return self.reference is not None

    def receive(self, points: Sequence[TimedPoint], now: float, speed: float, *,
                frame: str = '', pose: Optional[Pose2D] = None,
                tolerance: float = 0.0) -> PlanEvent:
        """
        Take a plan received at ``now`` [s] while the robot moves at ``speed`` [m/s].

        :param points: the plan's poses; t None (or every t 0) for an untimed plan
        :param frame: the plan's frame (part of its identity)
        :param pose: the robot's pose, if known (for a plan it has reached already)
        :param tolerance: the goal tolerance [m]; 0 never takes a plan as reached
        :raises SampleError: if the poses make no reference (the old plan stays)
        """
        points = tuple(TimedPoint(*p) for p in points)
        if not points:
            self.reference, self._blend, self._identity = None, None, None
            return CANCELLED
        identity = (frame, points)
        if identity in (self._identity, self._finished):
            return SAME
        if pose is not None and abs(speed) <= REST_SPEED and \
                _reached(points, pose, tolerance):
            self._finished = identity
            return AT_GOAL
        untimed = all(p.t is None or p.t == 0.0 for p in points)
        old = self.reference
        blend = old is not None and self.blend_time > 0.0 and now <= old.end
        continued = None
        if untimed:
            start_speed, route = abs(speed), [TimedPoint(None, p.x, p.y, p.yaw) for p in points]
            if old is not None and now <= old.end:
                here = self.sample(now)
                continued = _from_nearest(route, float(here.x), float(here.y))
                if continued == []:
                    # the reference is at the new path's end already: the plan followed
                    # ends there too, and goes on as it is
                    self._identity = identity
                    return CONTINUED
                if continued is not None:
                    # continue along the new path from where the reference is, at its speed
                    route, start_speed, blend = continued, float(here.speed), False
            reference = timed_reference(route, start_speed=start_speed, start_time=now,
                                        max_speed=self.limits.max_speed,
                                        max_acceleration=self.limits.max_acceleration,
                                        max_lateral_acceleration=(
                                            self.limits.max_lateral_acceleration),
                                        max_angular_speed=self.limits.max_angular_speed)
        else:
            reference = SampledReference(points)
        event = NEW if old is None else REPLACED if continued is None else CONTINUED
        self._blend = _Blend(old, now, self.blend_time) if blend else None
        self.reference, self._identity = reference, identity
        return event

    def sample(self, t: float) -> ReferenceSample:
        """Return the reference at time t [s] (call while :attr:`active`)."""
        new = self.reference.sample(t)
        b = self._blend
        if b is None or t >= b.start + b.duration:
            return new
        return blend(b.old.sample(t), new, smoothstep((t - b.start) / b.duration),
                     b.duration)

    def preview(self) -> Optional[Preview]:
        """
        Return the plan as a law that looks ahead sees it (None without a plan).

        One value per plan followed (made again when the plan changes), so that a law may
        keep what it worked out from it. During a blend the blended reference is sampled
        time by time.
        """
        if self.reference is None:
            return None
        if self._preview is None or self._preview[0] is not self.reference:
            start, end = self.span
            if self._blend is None:
                sample = self.reference.sample
            else:
                def sample(times):
                    return stacked([self.sample(float(t)) for t in np.atleast_1d(times)])
            self._preview = (self.reference, Preview(sample, start, end))
        return self._preview[1]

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
        """Forget the plan (the goal was reached); the same plan again changes nothing."""
        self._finished = self._identity
        self.reference, self._blend, self._identity = None, None, None


def _nearest(points: Sequence[TimedPoint], x: float,
             y: float) -> Tuple[float, int, float, float]:
    """
    Return the point of the polyline through ``points`` nearest to (x, y).

    :return: (distance [m], index of the segment's first point, and the nearest point's x,
        y); the first of equally near points
    """
    best = (math.hypot(x - points[0].x, y - points[0].y), 0, points[0].x, points[0].y)
    for i in range(len(points) - 1):
        a, b = points[i], points[i + 1]
        dx, dy = b.x - a.x, b.y - a.y
        length2 = dx * dx + dy * dy
        if length2 == 0.0:
            continue            # a repeated point: the segment before ended there
        u = min(max(((x - a.x) * dx + (y - a.y) * dy) / length2, 0.0), 1.0)
        px, py = a.x + u * dx, a.y + u * dy
        distance = math.hypot(x - px, y - py)
        if distance < best[0] - 1e-12:
            best = (distance, i, px, py)
    return best


def _remaining(points: Sequence[TimedPoint], index: int, x: float, y: float) -> float:
    """Return the path length [m] from (x, y) on segment ``index`` to the last point."""
    length = math.hypot(points[index + 1].x - x, points[index + 1].y - y) \
        if index + 1 < len(points) else 0.0
    return length + sum(math.hypot(b.x - a.x, b.y - a.y)
                        for a, b in zip(points[index + 1:], points[index + 2:]))


def _reached(points: Sequence[TimedPoint], pose: Pose2D, tolerance: float) -> bool:
    """Return whether ``pose`` is within ``tolerance`` of the plan's end, along it too."""
    end = points[-1]
    if math.hypot(pose.x - end.x, pose.y - end.y) > tolerance:
        return False
    _, index, x, y = _nearest(points, pose.x, pose.y)
    return _remaining(points, index, x, y) <= tolerance


def _from_nearest(points: Sequence[TimedPoint], x: float,
                  y: float) -> Optional[List[TimedPoint]]:
    """
    Return the plan's points from the one of its path nearest to (x, y) on, or None.

    A path that starts ahead of (x, y) is led into from (x, y). None when the path passes
    farther than CONTINUE_DISTANCE from (x, y); empty when (x, y) is at its end already
    (less than a millimetre of it left).
    """
    distance, index, px, py = _nearest(points, x, y)
    if distance > CONTINUE_DISTANCE:
        return None
    if index == 0 and (px, py) == (points[0].x, points[0].y) and distance > 1e-9:
        # the new path starts ahead of (x, y) (the planner's nearest pose is ahead of the
        # reference): lead into it from (x, y), not jump to its start
        return [TimedPoint(None, x, y), *points]
    rest = [p for p in points[index + 1:] if math.hypot(p.x - px, p.y - py) > 1e-9]
    if not rest or _remaining(points, index, px, py) < 1e-3:
        return []
    return [TimedPoint(None, px, py, points[index].yaw), *rest]


class Phase(enum.Enum):
    """Where the controller is with the plan."""

    IDLE = 'idle'              # nothing to follow: the node commands nothing
    FOLLOWING = 'following'    # tracking the plan; at its end, ramping to rest
    STOPPING = 'stopping'      # cancelled: ramping to rest


class Said(NamedTuple):
    """A line for the node's log: its level (debug, info, warn) and text."""

    level: str
    text: str


class PlanPhases:
    """The controller's cycle on a followed plan, and the phases it goes through."""

    def __init__(self, follower: PlanFollower):
        self.follower = follower
        self.phase = Phase.IDLE
        self._said_at_goal = False   # the plan's end reached already: said once

    def received(self, event: PlanEvent, poses: int) -> Optional[Said]:
        """Move on for what :meth:`PlanFollower.receive` made of a plan; return what to say."""
        if event is SAME:
            return None
        if event is AT_GOAL:
            if self._said_at_goal:      # a replanner sends such pieces every second
                return None
            self._said_at_goal = True
            return Said('info', f'{event} ({poses} poses; said once)')
        self._said_at_goal = False
        self.phase = Phase.STOPPING if event is CANCELLED else Phase.FOLLOWING
        # a replanner continues the plan every second or faster: that is no news
        return Said('debug' if event is CONTINUED else 'info', f'{event} ({poses} poses)')

    def cycle(self, tracker: Tracker, now: float, odometry: Optional[Odometry],
              dt: Optional[float], tolerance: float) -> Tuple[Optional[CycleOutput],
                                                              Optional[Said]]:
        """
        Run one cycle at ``now`` [s]; return its output (None when idle) and what to say.

        :param tolerance: the goal tolerance [m] for the final word at the end
        """
        if self.phase is Phase.IDLE:
            return None, None
        if self.phase is Phase.STOPPING:
            out = tracker.step(now, odometry, [], -math.inf, dt=dt)   # finished: no reference
            if out.command == (0.0, 0.0):
                self.phase = Phase.IDLE
                return out, Said('info', 'at rest after the cancel')
            return out, None
        start, end = self.follower.span
        out = tracker.step(now, odometry, [], end + GOAL_SETTLE, dt=dt, start_time=start,
                           reference_fn=self.follower.sample, preview=self.follower.preview)
        if out.status is Status.FINISHED and out.command == (0.0, 0.0):
            return out, self._at_rest(odometry.state.pose, tolerance)
        return out, None

    def _at_rest(self, pose: Pose2D, tolerance: float) -> Said:
        """Say where the command came to rest after the plan, and go idle."""
        error = self.follower.distance_to_goal(pose)
        self.follower.clear()
        self.phase = Phase.IDLE
        if error <= tolerance:
            return Said('info', f'goal reached: at rest {error:.3f} m from the last pose '
                                f'(goal_tolerance {tolerance:g} m)')
        return Said('warn', f'stopped {error:.3f} m from the last pose, beyond '
                            f'goal_tolerance {tolerance:g} m')
