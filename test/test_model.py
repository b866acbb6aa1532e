"""Unicycle integration (eq. 1) and wheel relations (eqs. 2-5)."""

import math

from diff_drive_tracking.core.model import (DiffDriveGeometry, Pose2D, SMALL_TURN, Twist2D,
                                            unicycle_step, wrap_angle)
import numpy as np
import pytest

EXACT = 1e-12


def euler_reference(pose, twist, dt, n=200000):
    x, y, theta = pose
    h = dt / n
    for _ in range(n):
        x += twist.v * math.cos(theta) * h
        y += twist.v * math.sin(theta) * h
        theta += twist.omega * h
    return x, y, theta


@pytest.mark.parametrize('twist', [Twist2D(0.5, 0.0), Twist2D(0.5, 1.0), Twist2D(-0.3, -2.0),
                                   Twist2D(0.0, 1.5), Twist2D(0.4, 1e-7)])
def test_step_matches_fine_euler_integration(twist):
    pose = Pose2D(0.2, -0.1, 0.7)
    got = unicycle_step(pose, twist, 0.5)
    want = euler_reference(pose, twist, 0.5)
    np.testing.assert_allclose(got[:2], want[:2], atol=1e-5)
    assert abs(wrap_angle(got.theta - want[2])) < 1e-9


def test_full_circle_returns_to_start_exactly():
    pose = Pose2D(1.0, 2.0, 0.3)
    twist = Twist2D(0.5, 0.5)
    period = 2.0 * math.pi / twist.omega
    for _ in range(100):
        pose = unicycle_step(pose, twist, period / 100)
    np.testing.assert_allclose(pose, (1.0, 2.0, 0.3), atol=1e-12)


def stable_arc(pose, twist, dt):
    """Return the exact arc as v dt sinc(dtheta/2) along the mid heading (no 1/omega)."""
    dtheta = twist.omega * dt
    chord = twist.v * dt * np.sinc(dtheta / 2.0 / math.pi)
    mid = pose.theta + dtheta / 2.0
    return pose.x + chord * math.cos(mid), pose.y + chord * math.sin(mid)


@pytest.mark.parametrize('turn', [0.0, 0.5 * SMALL_TURN, 0.99 * SMALL_TURN,
                                  1.01 * SMALL_TURN, 10 * SMALL_TURN, 1e-3])
def test_both_branches_agree_with_the_exact_arc_near_the_switch(turn):
    pose, dt = Pose2D(0.3, -0.2, 1.0), 0.1
    twist = Twist2D(1.0, turn / dt)
    np.testing.assert_allclose(unicycle_step(pose, twist, dt)[:2],
                               stable_arc(pose, twist, dt), atol=1e-12)


def test_heading_is_wrapped():
    pose = unicycle_step(Pose2D(0.0, 0.0, 3.0), Twist2D(0.0, 1.0), 1.0)
    assert -math.pi <= pose.theta < math.pi
    assert abs(pose.theta - (4.0 - 2.0 * math.pi)) < EXACT


@pytest.mark.parametrize('twist', [Twist2D(0.3, 0.0), Twist2D(0.3, 1.2), Twist2D(-0.2, -0.5),
                                   Twist2D(0.0, 2.0)])
def test_wheel_speeds_round_trip(twist):
    geometry = DiffDriveGeometry(wheel_radius=0.05, track_width=0.3)
    back = geometry.body_twist(*geometry.wheel_speeds(twist))
    np.testing.assert_allclose(back, twist, atol=EXACT)


def test_wheel_speeds_follow_eqs_4_and_5():
    geometry = DiffDriveGeometry(wheel_radius=0.05, track_width=0.3)
    left, right = geometry.wheel_speeds(Twist2D(0.5, 1.0))
    # v_l = v - omega L / 2 = 0.35, v_r = 0.65; divided by r
    assert left == pytest.approx(7.0) and right == pytest.approx(13.0)


def test_wheel_limit_keeps_the_commanded_arc():
    geometry = DiffDriveGeometry(wheel_radius=0.05, track_width=0.3, max_wheel_speed=10.0)
    command = Twist2D(0.8, 2.0)
    limited = geometry.body_twist(*geometry.limit_wheel_speeds(*geometry.wheel_speeds(command)))
    assert max(abs(w) for w in geometry.wheel_speeds(limited)) == pytest.approx(10.0)
    assert limited.v / limited.omega == pytest.approx(command.v / command.omega)


def test_mis_sized_base_moves_differently_from_the_command():
    nominal = DiffDriveGeometry(wheel_radius=0.05, track_width=0.3)
    real = DiffDriveGeometry(wheel_radius=0.05 * 0.9, track_width=0.3 * 1.1)
    twist = nominal.realized_twist(Twist2D(0.5, 1.0), real)
    assert twist.v == pytest.approx(0.45)
    assert twist.omega == pytest.approx(0.9 / 1.1)


@pytest.mark.parametrize('kwargs', [{'wheel_radius': 0.0}, {'track_width': -1.0},
                                    {'max_wheel_speed': float('nan')}])
def test_invalid_geometry_is_refused(kwargs):
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        DiffDriveGeometry(**kwargs)
