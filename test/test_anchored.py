"""anchor: robot: a trajectory moved and turned to start at the robot's pose (no ROS)."""

import math

from diff_drive_tracking.core.model import Pose2D, wrap_angle
from diff_drive_tracking.core.trajectories import Circle, FigureEight, Line
from diff_drive_tracking.core.trajectories.anchored import anchored
import numpy as np
import pytest

ROBOT = Pose2D(2.0, -1.0, 2.0)    # the case: at (2, -1), facing 2 rad
TIMES = np.linspace(0.0, 30.0, 301)


@pytest.mark.parametrize('trajectory', [Circle(radius=1.0, period=40.0),
                                        FigureEight(amplitude_x=1.0, amplitude_y=0.5,
                                                    period=30.0),
                                        Line(speed=0.2, profile='reverse', length=1.5)],
                         ids=['circle', 'figure_eight', 'line_reverse'])
def test_the_anchored_trajectory_starts_at_the_robot_and_is_the_same_trajectory(trajectory):
    moved = anchored(trajectory, ROBOT)
    start = moved.sample(0.0)
    assert (start.x, start.y) == pytest.approx((ROBOT.x, ROBOT.y), abs=1e-12)
    assert wrap_angle(start.heading - ROBOT.theta) == pytest.approx(0.0, abs=1e-12)
    a, b = trajectory.sample(TIMES), moved.sample(TIMES)
    # a rigid motion: speeds, yaw rates, accelerations' sizes and distances are kept
    np.testing.assert_allclose(b.speed, a.speed, atol=1e-12)
    np.testing.assert_allclose(b.angular_rate, a.angular_rate, atol=1e-12)
    np.testing.assert_allclose(np.hypot(b.ax, b.ay), np.hypot(a.ax, a.ay), atol=1e-12)
    np.testing.assert_allclose(np.hypot(b.x - b.x[0], b.y - b.y[0]),
                               np.hypot(a.x - a.x[0], a.y - a.y[0]), atol=1e-12)
    turn = ROBOT.theta - float(trajectory.sample(0.0).heading)
    np.testing.assert_allclose(np.cos(b.heading - a.heading), math.cos(turn), atol=1e-9)
    # scalar and array samples agree
    one = moved.sample(7.3)
    assert isinstance(one.x, float)
    assert (one.x, one.y, one.vx, one.ay) == pytest.approx(
        (float(moved.sample(np.array([7.3])).x[0]), float(moved.sample(np.array([7.3])).y[0]),
         float(moved.sample(np.array([7.3])).vx[0]), float(moved.sample(np.array([7.3])).ay[0])),
        abs=1e-12)


def test_a_robot_already_at_the_start_leaves_the_trajectory_where_it_is():
    circle = Circle(radius=1.0, period=40.0)
    start = circle.sample(0.0)
    moved = anchored(circle, Pose2D(float(start.x), float(start.y), float(start.heading)))
    a, b = circle.sample(TIMES), moved.sample(TIMES)
    np.testing.assert_allclose(b.x, a.x, atol=1e-12)
    np.testing.assert_allclose(b.y, a.y, atol=1e-12)
