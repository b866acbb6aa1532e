"""Plans as a planner sends them: stamped or not, repeated, replaced, cancelled."""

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
