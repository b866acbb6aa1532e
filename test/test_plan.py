"""Plans as a planner sends them: stamped or not, repeated, replaced, cancelled."""

import math

from diff_drive_tracking.core.model import Pose2D
from diff_drive_tracking.core.plan import (CANCELLED, NEW, PlanFollower, REPLACED, SAME,
                                           smoothstep)
from diff_drive_tracking.core.trajectories import TimedPoint
import numpy as np
import pytest

STAMPED = [TimedPoint(10.0, 0.0, 0.0, 0.0), TimedPoint(15.0, 1.0, 0.0, 0.0),
           TimedPoint(20.0, 2.0, 0.5, 0.5)]
UNTIMED = [TimedPoint(0.0, 0.0, 0.0), TimedPoint(0.0, 1.0, 0.0), TimedPoint(0.0, 1.0, 1.0)]


def test_a_stamped_plan_is_followed_by_its_stamps_and_the_same_plan_changes_nothing():
    follower = PlanFollower()
    assert follower.receive(STAMPED, 9.0, 0.0) is NEW
    assert follower.span == (10.0, 20.0)
    reference = follower.reference
    assert follower.receive(list(STAMPED), 12.0, 0.1) is SAME
    assert follower.reference is reference
    assert float(follower.sample(15.0).x) == pytest.approx(1.0)


def test_an_untimed_plan_is_timed_from_now_and_the_robots_speed():
    follower = PlanFollower()
    follower.receive(UNTIMED, 3.0, 0.15)
    start, end = follower.span
    assert start == 3.0 and end > 3.0
    assert float(follower.sample(3.0).speed) == pytest.approx(0.15, rel=1e-6)
    assert float(follower.sample(end).speed) == pytest.approx(0.0, abs=1e-9)


def test_an_empty_plan_cancels():
    follower = PlanFollower()
    follower.receive(STAMPED, 9.0, 0.0)
    assert follower.receive([], 12.0, 0.2) is CANCELLED
    assert not follower.active and follower.span == (None, None)


def test_a_new_plan_mid_run_blends_in_without_a_jump():
    follower = PlanFollower(blend_time=1.0)
    follower.receive(STAMPED, 9.0, 0.0)
    before = follower.sample(12.0)
    moved = [TimedPoint(p.t, p.x, p.y + 0.3, p.yaw) for p in STAMPED]
    assert follower.receive(moved, 12.0, float(before.speed)) is REPLACED
    after = follower.sample(12.0)
    for name in ('x', 'y', 'vx', 'vy', 'ax', 'ay'):
        assert getattr(after, name) == pytest.approx(getattr(before, name), abs=1e-9)
    # one blend time later it is the new plan alone
    assert float(follower.sample(13.5).y) == pytest.approx(
        float(follower.reference.sample(13.5).y))
    # and on the way the velocity is the derivative of the position
    h, t = 1e-5, 12.4
    dy = (float(follower.sample(t + h).y) - float(follower.sample(t - h).y)) / (2 * h)
    assert dy == pytest.approx(float(follower.sample(t).vy), abs=1e-6)


def test_the_preview_is_one_per_plan_and_samples_the_blend_as_the_follower_does():
    follower = PlanFollower(blend_time=1.0)
    assert follower.preview() is None
    follower.receive(STAMPED, 9.0, 0.0)
    first = follower.preview()
    assert follower.preview() is first and (first.start, first.end) == (10.0, 20.0)
    times = np.array([11.0, 14.0])
    np.testing.assert_array_equal(first.sample(times).x, follower.reference.sample(times).x)
    moved = [TimedPoint(p.t, p.x, p.y + 0.3, p.yaw) for p in STAMPED]
    follower.receive(moved, 12.0, float(follower.sample(12.0).speed))
    blended = follower.preview()
    assert blended is not first and blended.start == 10.0
    during = blended.sample(np.array([12.5, 14.0]))
    for k, t in enumerate((12.5, 14.0)):
        assert during.y[k] == pytest.approx(float(follower.sample(t).y), abs=1e-12)


def test_smoothstep_goes_from_zero_to_one_at_rest_at_both_ends():
    assert smoothstep(0.0) == (0.0, 0.0, 0.0, 0.0) and smoothstep(1.0)[0] == 1.0
    tau = np.linspace(0.01, 0.99, 50)
    values = [smoothstep(x)[0] for x in tau]
    assert all(np.diff(values) > 0.0)


def test_the_goal_is_reached_at_rest_within_tolerance_after_the_end():
    follower = PlanFollower()
    follower.receive(STAMPED, 9.0, 0.0)
    goal = Pose2D(2.0, 0.5, 0.5)
    assert not follower.goal_reached(19.0, goal, 0.0, 0.05)      # not ended yet
    assert not follower.goal_reached(21.0, goal, 0.05, 0.05)     # still moving
    assert not follower.goal_reached(21.0, Pose2D(2.1, 0.5, 0.0), 0.0, 0.05)
    assert follower.goal_reached(21.0, Pose2D(2.03, 0.5, 0.0), 0.0, 0.05)


def rounded_l(spacing=0.05):
    """Return an untimed rounded L as a planner sends it: 1.5 m along x, a turn, 1 m up."""
    points = [TimedPoint(0.0, x, 0.0) for x in np.arange(0.0, 1.5, spacing)]
    for a in np.linspace(-np.pi / 2, 0.0, 8)[1:-1]:
        points.append(TimedPoint(0.0, 1.5 + 0.3 * np.cos(a), 0.3 + 0.3 * np.sin(a)))
    points += [TimedPoint(0.0, 1.8, y) for y in np.arange(0.3, 1.3 + 1e-9, spacing)]
    return points


def test_a_finished_plan_sent_again_is_a_repeat_and_another_frame_is_another_plan():
    from diff_drive_tracking.core.plan import AT_GOAL  # noqa: F401 (the event of the next test)
    for plan in (STAMPED, UNTIMED):
        follower = PlanFollower()
        assert follower.receive(plan, 9.0, 0.0, frame='odom') is NEW
        follower.clear()                        # the goal was reached
        assert follower.receive(list(plan), 30.0, 0.0, frame='odom') is SAME
        assert not follower.active
        assert follower.receive(plan, 31.0, 0.0, frame='map') is NEW


def test_a_robot_at_rest_at_the_end_of_a_new_plan_stays_at_rest_unless_it_leads_away():
    from diff_drive_tracking.core.plan import AT_GOAL
    plan = rounded_l()
    end = plan[-1]
    follower = PlanFollower()
    at_end = Pose2D(end.x + 0.01, end.y - 0.02, 1.57)
    # the remaining piece of the plan just finished, as a replanner sends it
    assert follower.receive(plan[-2:], 40.0, 0.0, pose=at_end, tolerance=0.05) is AT_GOAL
    assert not follower.active
    assert follower.receive(plan[-2:], 41.0, 0.0, pose=at_end, tolerance=0.05) is SAME
    # a loop that starts and ends where the robot stands is driven
    loop = [TimedPoint(0.0, at_end.x, at_end.y), TimedPoint(0.0, at_end.x + 1.0, at_end.y),
            TimedPoint(0.0, at_end.x + 1.0, at_end.y + 1.0),
            TimedPoint(0.0, at_end.x, at_end.y)]
    assert follower.receive(loop, 42.0, 0.0, pose=at_end, tolerance=0.05) is NEW
    # farther than the tolerance, or still moving: followed
    assert PlanFollower().receive(plan[-2:], 40.0, 0.0, pose=Pose2D(end.x, end.y - 0.2, 0.0),
                                  tolerance=0.05) is NEW
    assert PlanFollower().receive(plan[-2:], 40.0, 0.1, pose=at_end, tolerance=0.05) is NEW


def test_replanning_once_a_second_from_the_nearest_pose_keeps_the_speed_and_comes_to_rest():
    """A Nav2-like planner: each second, the plan from the pose nearest the robot on."""
    from diff_drive_tracking.core.plan import AT_GOAL, CONTINUED
    plan = rounded_l()
    follower = PlanFollower()
    t, dt = 0.0, 0.02
    assert follower.receive(plan, t, 0.0) is NEW
    single_end = follower.span[1]
    speeds, events, ends = [], [], []
    while t < 30.0:
        t = round(t + dt, 6)
        if follower.active:
            sample = follower.sample(min(t, follower.span[1]))
            robot, speed = Pose2D(float(sample.x), float(sample.y), 0.0), float(sample.speed)
            if t >= follower.span[1] + 0.5:
                follower.clear()        # at rest at the end: the goal is reached
        speeds.append(speed)
        if abs(t - round(t)) < 1e-9:     # a replan each second
            nearest = min(range(len(plan)), key=lambda i: np.hypot(plan[i].x - robot.x,
                                                                   plan[i].y - robot.y))
            events.append(follower.receive(plan[nearest:] if nearest < len(plan) - 1
                                           else plan[-2:], t, speed, pose=robot,
                                           tolerance=0.05))
            if follower.active:
                ends.append(follower.span[1])
    speeds = np.array(speeds)
    cruise = speeds[(np.arange(len(speeds)) * dt > 2.0)][:int(8.0 / dt)]
    # the time law's own speed through the L: its cruise at 0.2 m/s, slower only in the bend
    single = PlanFollower()
    single.receive(plan, 0.0, 0.0)
    along = np.array([float(single.sample(k * dt).speed) for k in range(len(speeds))])
    assert speeds.max() == pytest.approx(along.max(), rel=2e-3)    # the spline: 0.2028
    # no dip at a replan: never slower than the single plan is at the same path progress
    assert cruise.min() >= along[(np.arange(len(along)) * dt > 2.0)][:int(8.0 / dt)].min() \
        - 0.01
    assert not follower.active and abs(speeds[-1]) < 1e-9
    # every replan continued the same motion: the end stayed at the single plan's end
    # (measured: within 0.057 s; the projection onto the chords of the bend)
    assert ends and max(abs(e - single_end) for e in ends) < 0.1, (ends, single_end)
    # once at rest at the goal, the replans (its last piece, again and again) change nothing
    finished = events.index(SAME)
    assert set(events[finished:]) == {SAME} and len(events) - finished >= 10
    assert AT_GOAL not in events and NEW not in events[1:]
    # while moving, each replan continued the plan (logged at debug level by the node)
    assert events[1:finished] and set(events[1:finished]) == {CONTINUED}


def test_a_blend_carries_the_derivatives_of_the_product():
    """Blend as old + s (new - old): its velocity, acceleration and jerk are its derivatives."""
    from diff_drive_tracking.core.plan import blend
    from diff_drive_tracking.core.trajectories import Circle, FigureEight
    old, new, duration, start = Circle(radius=1.0, period=9.0), FigureEight(), 1.5, 2.0

    def at(t):
        return blend(old.sample(t), new.sample(t), smoothstep((t - start) / duration),
                     duration)

    h = 1e-4
    for t in (2.2, 2.75, 3.1):
        here, before, after = at(t), at(t - h), at(t + h)
        for p, v, a, j in (('x', 'vx', 'ax', 'jx'), ('y', 'vy', 'ay', 'jy')):
            rate = (getattr(after, p) - getattr(before, p)) / (2.0 * h)
            accel = (getattr(after, v) - getattr(before, v)) / (2.0 * h)
            jerk = (getattr(after, a) - getattr(before, a)) / (2.0 * h)
            assert getattr(here, v) == pytest.approx(rate, abs=1e-6)
            assert getattr(here, a) == pytest.approx(accel, abs=1e-5)
            assert getattr(here, j) == pytest.approx(jerk, abs=1e-4)
    # at either end it is the one trajectory, and its sense and rest heading switch halfway
    assert at(start - 0.1) == old.sample(start - 0.1)._replace(t=start - 0.1)
    assert tuple(at(start + duration + 0.1))[:9] == \
        pytest.approx(tuple(new.sample(start + duration + 0.1))[:9], abs=1e-12)
    reverse = new.sample(2.0)._replace(direction=-1.0, rest_heading=1.0)
    forward = old.sample(2.0)
    assert blend(forward, reverse, smoothstep(0.49), 1.0).direction == forward.direction
    assert blend(forward, reverse, smoothstep(0.5), 1.0).direction == -1.0
    assert blend(forward, reverse, smoothstep(0.5), 1.0).rest_heading == 1.0


def test_the_goal_is_reached_only_after_the_end_within_the_tolerance_and_at_rest():
    follower = PlanFollower()
    assert not follower.goal_reached(30.0, Pose2D(2.0, 0.5, 0.0), 0.0, 0.1)   # no plan
    follower.receive(STAMPED, 9.0, 0.0)
    goal = Pose2D(2.0, 0.5, 0.5)
    assert follower.distance_to_goal(Pose2D(2.3, 0.9, 0.0)) == pytest.approx(0.5)
    assert not follower.goal_reached(19.99, goal, 0.0, 0.1)      # before the end
    assert follower.goal_reached(20.0, goal, 0.0, 0.1)           # at the end
    near = Pose2D(2.06, 0.58, 0.0)                               # 0.1 m away
    assert follower.goal_reached(25.0, near, 0.0, 0.1 + 1e-9)
    assert not follower.goal_reached(25.0, near, 0.0, 0.1 - 1e-9)
    assert follower.goal_reached(25.0, goal, 0.01, 0.1)          # rest speed, inclusive
    assert not follower.goal_reached(25.0, goal, -0.0101, 0.1)
    assert follower.goal_reached(25.0, goal, -0.03, 0.1, rest_speed=0.05)


def test_the_smoothstep_and_its_derivatives():
    """Rise from 0 to 1, with zero rate, acceleration and jerk outside [0, 1]."""
    assert smoothstep(-0.5) == smoothstep(0.0) == (0.0, 0.0, 0.0, 0.0)
    assert smoothstep(1.0) == smoothstep(1.5) == (1.0, 0.0, 0.0, 0.0)
    assert smoothstep(0.5)[0] == pytest.approx(0.5)
    h = 1e-5
    for tau in (0.1, 0.3, 0.5, 0.77, 0.95):
        s, before, after = smoothstep(tau), smoothstep(tau - h), smoothstep(tau + h)
        for k in range(3):
            assert s[k + 1] == pytest.approx((after[k] - before[k]) / (2.0 * h), rel=1e-6,
                                             abs=1e-6)


# --- the geometry of replanning: the nearest point, the end, the continuation -------------

L_PATH = [TimedPoint(0.0, 0.0, 0.0, 0.0), TimedPoint(0.0, 2.0, 0.0, 0.0),
          TimedPoint(0.0, 2.0, 1.0, 1.5708)]


@pytest.mark.parametrize('x, y, expected', [
    (1.0, 0.3, (0.3, 0, 1.0, 0.0)),          # beside the first leg
    (2.4, 0.5, (0.4, 1, 2.0, 0.5)),          # beside the second
    (-0.3, -0.4, (0.5, 0, 0.0, 0.0)),        # before the start: the start
    (2.0, 1.6, (0.6, 1, 2.0, 1.0)),          # past the end: the end
    (2.5, -0.5, (math.hypot(0.5, 0.5), 0, 2.0, 0.0)),   # at the corner: the first leg's
])
def test_the_nearest_point_of_the_polyline(x, y, expected):
    from diff_drive_tracking.core.plan import _nearest
    distance, index, px, py = _nearest(L_PATH, x, y)
    assert (index, px, py) == pytest.approx(expected[1:], abs=1e-12)
    assert distance == pytest.approx(expected[0], abs=1e-12)


def test_a_repeated_point_is_no_segment():
    from diff_drive_tracking.core.plan import _nearest
    points = [L_PATH[0], L_PATH[0], L_PATH[1]]
    assert _nearest(points, 1.0, 0.2) == pytest.approx((0.2, 1, 1.0, 0.0))


@pytest.mark.parametrize('pose, tolerance, reached', [
    (Pose2D(2.0, 0.95, 0.0), 0.06, True),        # 5 cm before the end
    (Pose2D(2.0, 0.95, 0.0), 0.04, False),
    (Pose2D(2.04, 0.97, 0.0), 0.051, True),      # beside the end, 5 cm off
    (Pose2D(1.96, 0.97, 0.0), 0.051, True),
    (Pose2D(2.04, 0.97, 0.0), 0.049, False),
    (Pose2D(2.0, 1.0, 0.0), 0.0, True),          # on it: the bound is inclusive
    (Pose2D(2.0, 0.0, 0.0), 0.5, False),         # near the end as the crow flies only
])
def test_the_end_is_reached_within_the_tolerance_along_the_path_too(pose, tolerance, reached):
    from diff_drive_tracking.core.plan import _reached
    folded = [TimedPoint(0.0, 2.0, 1.0, 0.0), TimedPoint(0.0, 2.0, 0.0, 0.0),
              TimedPoint(0.0, 2.0, 0.5, 0.0)]   # passes the end's place, goes on, returns
    assert _reached(L_PATH, pose, tolerance) is reached
    assert not _reached(folded[:2] + [TimedPoint(0.0, 2.0, 0.9, 0.0)],
                        Pose2D(2.0, 1.0, 0.0), 0.2)


def test_a_new_path_continues_from_its_point_nearest_the_reference():
    from diff_drive_tracking.core.plan import _from_nearest
    on = _from_nearest(L_PATH, 1.2, 0.1)
    assert [c for p in on for c in (p.x, p.y)] == pytest.approx([1.2, 0.0, 2.0, 0.0, 2.0, 1.0])
    assert on[0].t is None and on[0].yaw == L_PATH[0].yaw
    # too far from it: not a continuation
    assert _from_nearest(L_PATH, 1.0, 0.5 + 1e-6) is None
    assert _from_nearest(L_PATH, 1.0, 0.5) is not None
    # at its end already: nothing left
    assert _from_nearest(L_PATH, 2.0, 1.0 - 1e-4) == []
    # starting ahead of the reference: led into from where the reference is
    ahead = _from_nearest(L_PATH, -0.3, 0.0)
    assert [(p.x, p.y) for p in ahead] == [(-0.3, 0.0), (0.0, 0.0), (2.0, 0.0), (2.0, 1.0)]
    assert ahead[0].t is None and ahead[0].yaw is None
    # on the start itself: the path as it is, no lead-in
    assert [(p.x, p.y) for p in _from_nearest(L_PATH, 0.0, 0.0)] == \
        [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0)]


# --- PlanPhases: the controller's cycle on a plan -------------------------------------------

def phases_on(points, now=9.0):
    """Return the phases with ``points`` received at ``now``, and what was said."""
    from diff_drive_tracking.core.plan import PlanPhases
    follower = PlanFollower()
    phases = PlanPhases(follower)
    said = phases.received(follower.receive(points, now, 0.0), len(points))
    return phases, said


def odometry_at(stamp, x, y=0.0, v=0.0):
    """Return odometry of the core: at ``stamp``, the robot at (x, y) heading along +x."""
    from diff_drive_tracking.core.laws import MeasuredState
    from diff_drive_tracking.core.tracker import Odometry
    return Odometry(stamp, MeasuredState(Pose2D(x, y, 0.0), v), 0.0)


def test_the_phases_follow_a_plan_say_so_and_are_idle_before_and_after():
    from diff_drive_tracking.core.laws import ControllerConfig
    from diff_drive_tracking.core.plan import Phase, PlanPhases, Said
    from diff_drive_tracking.core.supervision import Status
    from diff_drive_tracking.core.tracker import Tracker
    tracker = Tracker(ControllerConfig(), 0.02, 0.5)
    idle = PlanPhases(PlanFollower())
    assert idle.cycle(tracker, 9.0, odometry_at(9.0, 0.0), 0.02, 0.05) == (None, None)
    phases, said = phases_on(STAMPED)
    assert phases.phase is Phase.FOLLOWING and said == Said('info', f'{NEW} (3 poses)')
    out, said = phases.cycle(tracker, 12.0, odometry_at(12.0, 0.4), 0.02, 0.05)
    assert out.status is Status.TRACKING and said is None
    assert out.reference.t == 12.0 and float(out.reference.x) == pytest.approx(
        float(phases.follower.sample(12.0).x))
    # past the end plus the settling time: ramped to rest, then the final word
    far = odometry_at(22.0, 2.0, 0.5)
    tracker.command = type(tracker.command)(0.0, 0.0)
    out, said = phases.cycle(tracker, 22.0, far, 0.02, 0.05)
    assert out.status is Status.FINISHED and out.command == (0.0, 0.0)
    assert said.level == 'info' and said.text.startswith('goal reached: at rest 0.000 m')
    assert phases.phase is Phase.IDLE and not phases.follower.active


def test_stopping_short_of_the_goal_is_a_warning_with_the_distance():
    from diff_drive_tracking.core.laws import ControllerConfig
    from diff_drive_tracking.core.tracker import Tracker
    tracker = Tracker(ControllerConfig(), 0.02, 0.5)
    phases, _ = phases_on(STAMPED)
    out, said = phases.cycle(tracker, 22.0, odometry_at(22.0, 2.0, 0.2), 0.02, 0.05)
    assert said.level == 'warn'
    assert said.text == 'stopped 0.300 m from the last pose, beyond goal_tolerance 0.05 m'


def test_a_cancel_ramps_to_rest_then_goes_idle():
    from diff_drive_tracking.core.laws import ControllerConfig
    from diff_drive_tracking.core.model import Twist2D
    from diff_drive_tracking.core.plan import Phase, Said
    from diff_drive_tracking.core.supervision import Status
    from diff_drive_tracking.core.tracker import Tracker
    tracker = Tracker(ControllerConfig(max_linear_acceleration=1.0), 0.02, 0.5)
    phases, _ = phases_on(STAMPED)
    said = phases.received(phases.follower.receive([], 12.0, 0.2), 0)
    assert said == Said('info', f'{CANCELLED} (0 poses)') and phases.phase is Phase.STOPPING
    tracker.command = Twist2D(0.03, 0.1)
    out, said = phases.cycle(tracker, 12.0, odometry_at(12.0, 0.4, v=0.03), 0.02, 0.05)
    assert out.status is Status.FINISHED and out.command == (pytest.approx(0.01), 0.0)
    assert said is None and phases.phase is Phase.STOPPING
    out, said = phases.cycle(tracker, 12.02, odometry_at(12.02, 0.4, v=0.01), 0.02, 0.05)
    assert out.command == (0.0, 0.0) and said == Said('info', 'at rest after the cancel')
    assert phases.phase is Phase.IDLE


def test_a_repeat_says_nothing_and_at_the_goal_is_said_once():
    from diff_drive_tracking.core.plan import AT_GOAL, CONTINUED, Phase, PlanPhases, Said
    phases = PlanPhases(PlanFollower())
    assert phases.received(SAME, 3) is None and phases.phase is Phase.IDLE
    assert phases.received(AT_GOAL, 2) == Said('info', f'{AT_GOAL} (2 poses; said once)')
    assert phases.received(AT_GOAL, 2) is None
    assert phases.received(CONTINUED, 5) == Said('debug', f'{CONTINUED} (5 poses)')
    assert phases.phase is Phase.FOLLOWING
    assert phases.received(AT_GOAL, 2) is not None     # said again after a new plan


OFFSET = (0.3, -0.7)    # the polyline away from the origin: x and y terms both count
CORNER = [TimedPoint(0.0, OFFSET[0] + x, OFFSET[1] + y)
          for x, y in ((0.0, 0.0), (1.0, 0.0), (1.0, 2.0), (3.0, 2.0))]


@pytest.mark.parametrize('index, x, y, expected', [
    (0, 0.25, 0.0, 0.75 + 2.0 + 2.0), (1, 1.0, 0.5, 1.5 + 2.0), (2, 2.0, 2.0, 1.0),
    (3, 3.0, 2.0, 0.0)])
def test_the_path_left_from_a_point_of_a_segment_to_the_end(index, x, y, expected):
    from diff_drive_tracking.core.plan import _remaining
    remaining = _remaining(CORNER, index, OFFSET[0] + x, OFFSET[1] + y)
    assert remaining == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize('x, y, expected', [
    (0.5, -0.4, (0.4, 0, 0.5, 0.0)),      # beside the first segment
    (1.6, 1.0, (0.6, 1, 1.0, 1.0)),       # beside the second
    (-1.0, 0.0, (1.0, 0, 0.0, 0.0)),      # before the start: the first point
    (3.5, 2.4, (math.hypot(0.5, 0.4), 2, 3.0, 2.0))])   # beyond the end: the last point
def test_the_nearest_point_of_a_polyline_away_from_the_origin(x, y, expected):
    from diff_drive_tracking.core.plan import _nearest
    distance, index, px, py = _nearest(CORNER, OFFSET[0] + x, OFFSET[1] + y)
    assert (index, px - OFFSET[0], py - OFFSET[1]) == (expected[1], pytest.approx(
        expected[2], abs=1e-12), pytest.approx(expected[3], abs=1e-12))
    assert distance == pytest.approx(expected[0], abs=1e-12)


# --- the follower's own choices, one at a time ---------------------------------------------

def test_the_blend_lasts_blend_time_and_mixes_by_the_smoothstep_of_its_share():
    from diff_drive_tracking.core.plan import blend
    moved = [TimedPoint(p.t, p.x, p.y + 0.3, p.yaw) for p in STAMPED]
    for blend_time, at in ((None, 12.6), (0.5, 12.3)):
        follower = PlanFollower() if blend_time is None else PlanFollower(blend_time=blend_time)
        follower.receive(STAMPED, 9.0, 0.0)
        old = follower.reference
        follower.receive(moved, 12.0, 0.0)
        duration = 1.0 if blend_time is None else blend_time     # the default: 1 s
        expected = blend(old.sample(at), follower.reference.sample(at),
                         smoothstep((at - 12.0) / duration), duration)
        assert follower.sample(at) == expected
        done = 12.0 + duration
        assert follower.sample(done) == follower.reference.sample(done)
        assert follower.sample(done - 0.01) != follower.reference.sample(done - 0.01)


def test_without_a_tolerance_a_plan_is_never_taken_as_reached():
    from diff_drive_tracking.core.plan import AT_GOAL
    follower = PlanFollower()
    near_end = Pose2D(1.0, 1.0 - 1e-3, 0.0)
    assert follower.receive(UNTIMED, 0.0, 0.0, pose=near_end) is NEW
    assert PlanFollower().receive(UNTIMED, 0.0, 0.0, pose=near_end, tolerance=0.01) is AT_GOAL


def test_an_untimed_plan_keeps_its_yaws_and_drives_in_reverse_where_they_face_away():
    follower = PlanFollower()
    follower.receive([TimedPoint(None, 0.0, 0.0, 0.0), TimedPoint(None, -1.0, 0.0, 0.0),
                      TimedPoint(None, -2.0, 0.0, 0.0)], 0.0, 0.0)
    # along -x facing +x: in reverse
    assert float(follower.sample(3.0).direction) == -1.0
    assert float(follower.sample(3.0).speed) < -0.1


def test_an_untimed_plan_far_from_the_reference_replaces_it_and_one_at_its_end_continues():
    from diff_drive_tracking.core.plan import CONTINUED
    follower = PlanFollower()
    follower.receive(UNTIMED, 0.0, 0.0)
    far = [TimedPoint(None, 5.0, 5.0), TimedPoint(None, 6.0, 5.0)]
    assert follower.receive(far, 1.0, 0.1) is REPLACED
    follower = PlanFollower()
    follower.receive(UNTIMED, 0.0, 0.0)
    end = follower.span[1]
    last_piece = [TimedPoint(None, 0.5, 1.0), TimedPoint(None, 1.0, 1.0)]
    assert follower.receive(last_piece, end, 0.0) is CONTINUED
    assert follower.receive(last_piece, end, 0.0) is SAME


@pytest.mark.parametrize('x, y, expected', [
    (0.0, -1.0, (2.0, 0, 0.0, 1.0)),             # below the start, which is nearest
    (0.0, 3.0, (math.hypot(0.8, 0.4), 0, 0.8, 2.6)),   # level with the end, above the start
])
def test_the_nearest_point_of_a_slanted_segment(x, y, expected):
    from diff_drive_tracking.core.plan import _nearest
    slanted = [TimedPoint(None, 0.0, 1.0), TimedPoint(None, 1.0, 3.0)]
    assert _nearest(slanted, x, y) == pytest.approx(expected, abs=1e-12)


def test_the_nearest_point_lies_beyond_a_repeated_point_too():
    from diff_drive_tracking.core.plan import _nearest
    points = [TimedPoint(None, 0.0, 1.0), TimedPoint(None, 1.0, 1.0), TimedPoint(None, 1.0, 1.0),
              TimedPoint(None, 1.0, 2.0)]
    assert _nearest(points, 1.2, 1.6) == pytest.approx((0.2, 2, 1.0, 1.6), abs=1e-12)


def test_the_continuation_from_a_vertex_drops_only_that_vertex():
    from diff_drive_tracking.core.plan import _from_nearest
    path = [TimedPoint(None, 0.0, 1.0, 0.0), TimedPoint(None, 1.0, 1.0, 0.5),
            TimedPoint(None, 1.0, 2.0), TimedPoint(None, 2.0, 2.0)]
    on = _from_nearest(path, 1.0, 1.0)
    assert [(p.x, p.y, p.yaw) for p in on] == [(1.0, 1.0, 0.0), (1.0, 2.0, None),
                                               (2.0, 2.0, None)]
    # half a metre left is not the end
    assert len(_from_nearest(path, 1.5, 2.0)) == 2
    # a path whose start lies ahead, rising off the x axis: led into from (x, y)
    rising = [TimedPoint(None, 0.0, 1.0), TimedPoint(None, 1.0, 2.0), TimedPoint(None, 2.0, 2.0)]
    ahead = _from_nearest(rising, -0.2, 0.9)
    assert [(p.x, p.y) for p in ahead] == [(-0.2, 0.9)] + [(p.x, p.y) for p in rising]


def test_a_cycle_on_a_plan_is_the_trackers_step_on_its_reference_span_and_step():
    # before the start, on the way, within the settling time, after it: the same output
    # as the tracker's own step, with a dt other than the period or the odometry spacing
    from diff_drive_tracking.core.laws import ControllerConfig
    from diff_drive_tracking.core.plan import GOAL_SETTLE, Phase
    from diff_drive_tracking.core.supervision import Status
    from diff_drive_tracking.core.tracker import Tracker
    phases, _ = phases_on(STAMPED)
    tracker, twin = (Tracker(ControllerConfig(), 0.02, 0.5) for _ in range(2))
    seen = []
    for now, x in ((9.5, 0.0), (10.5, 0.05), (10.53, 0.06), (19.5, 1.9), (20.5, 2.0)):
        odometry = odometry_at(now, x, 0.0 if now < 19.0 else 0.5)
        out, said = phases.cycle(tracker, now, odometry, 0.025, 0.05)
        assert out == twin.step(now, odometry, [], 20.0 + GOAL_SETTLE, dt=0.025,
                                start_time=10.0, reference_fn=phases.follower.sample)
        assert said is None and phases.phase is Phase.FOLLOWING
        seen.append(out.status)
    assert seen == [Status.NOT_STARTED] + [Status.TRACKING] * 4


def test_a_cancel_ramps_down_by_the_given_step():
    from diff_drive_tracking.core.laws import ControllerConfig
    from diff_drive_tracking.core.model import Twist2D
    from diff_drive_tracking.core.tracker import Tracker
    tracker = Tracker(ControllerConfig(max_linear_acceleration=1.0), 0.02, 0.5)
    phases, _ = phases_on(STAMPED)
    phases.received(phases.follower.receive([], 12.0, 0.2), 0)
    tracker.command = Twist2D(0.03, 0.1)
    out, _ = phases.cycle(tracker, 12.0, odometry_at(12.0, 0.4, v=0.03), 0.01, 0.05)
    assert out.command == (pytest.approx(0.02, abs=1e-15), 0.0)
