"""Trajectories: exact derivatives against finite differences, and parameter checks."""

import math

from diff_drive_tracking.core.trajectories import Circle, FigureEight, Line, sample_times
import numpy as np
import pytest

# central differences of step H have truncation error ~ H^2 * (third derivative)
H = 1e-5
FD_TOLERANCE = 1e-6

TRAJECTORIES = [
    Circle(radius=1.0, period=20.0),
    Circle(radius=0.7, period=9.0, center_x=1.0, center_y=-2.0, phase=0.4, direction='cw'),
    FigureEight(amplitude_x=1.0, amplitude_y=0.5, period=30.0),
    FigureEight(amplitude_x=2.0, amplitude_y=0.3, period=12.0, phase=1.0, direction='cw'),
    Line(speed=0.3, heading=0.8, start_x=1.0, start_y=2.0),
]
TIMES = np.linspace(0.0, 25.0, 37)


def central_difference(f, t):
    return (f(t + H) - f(t - H)) / (2.0 * H)


@pytest.mark.parametrize('trajectory', TRAJECTORIES, ids=repr)
@pytest.mark.parametrize('value, rate', [('x', 'vx'), ('y', 'vy'), ('vx', 'ax'),
                                         ('vy', 'ay'), ('ax', 'jx'), ('ay', 'jy')])
def test_each_derivative_matches_finite_difference(trajectory, value, rate):
    numeric = central_difference(lambda t: getattr(trajectory.sample(t), value), TIMES)
    exact = getattr(trajectory.sample(TIMES), rate)
    np.testing.assert_allclose(exact, numeric, atol=FD_TOLERANCE, rtol=1e-6)


@pytest.mark.parametrize('trajectory', TRAJECTORIES, ids=repr)
@pytest.mark.parametrize('value, rate', [('heading', 'angular_rate'),
                                         ('speed', 'acceleration'),
                                         ('angular_rate', 'angular_acceleration')])
def test_unicycle_quantities_match_finite_difference(trajectory, value, rate):
    def series(t):
        out = np.asarray(getattr(trajectory.sample(t), value))
        return np.unwrap(out) if value == 'heading' else out
    numeric = central_difference(series, TIMES)
    exact = getattr(trajectory.sample(TIMES), rate)
    np.testing.assert_allclose(exact, numeric, atol=FD_TOLERANCE, rtol=1e-6)


def test_circle_has_constant_speed_and_curvature():
    circle = Circle(radius=2.0, period=10.0)
    ref = circle.sample(TIMES)
    w = 2.0 * math.pi / 10.0
    np.testing.assert_allclose(ref.speed, 2.0 * w, rtol=1e-12)
    np.testing.assert_allclose(ref.angular_rate, w, rtol=1e-12)
    np.testing.assert_allclose(ref.acceleration, 0.0, atol=1e-12)


def test_clockwise_circle_turns_right():
    assert Circle(direction='cw').sample(3.0).angular_rate < 0.0
    assert Circle(direction='ccw').sample(3.0).angular_rate > 0.0


def test_figure_eight_speed_never_vanishes():
    eight = FigureEight(amplitude_x=1.0, amplitude_y=0.5, period=30.0)
    speeds = eight.sample(np.linspace(0.0, 30.0, 30001)).speed
    assert speeds.min() > 0.05


def test_figure_eight_returns_to_start_after_one_period():
    eight = FigureEight(period=30.0, phase=0.3)
    start, end = eight.sample(0.0), eight.sample(30.0)
    np.testing.assert_allclose([end.x, end.y], [start.x, start.y], atol=1e-12)


def test_state_and_feedforward_vectors_follow_eqs_9_and_11():
    ref = Circle().sample(1.5)
    np.testing.assert_array_equal(ref.state, [ref.x, ref.vx, ref.y, ref.vy])
    np.testing.assert_array_equal(ref.u_inv, [ref.ax, ref.ay])


def test_scalar_time_gives_scalar_sample():
    ref = FigureEight().sample(2.0)
    assert isinstance(ref.x, float) and isinstance(ref.heading, float)
    assert isinstance(ref.angular_rate, float)


@pytest.mark.parametrize('make, message', [
    (lambda: Circle(radius=0.0), 'radius must be > 0'),
    (lambda: Circle(period=-1.0), 'period must be > 0'),
    (lambda: Circle(direction='left'), "direction must be 'ccw' or 'cw'"),
    (lambda: FigureEight(amplitude_y=float('nan')), 'amplitude_y must be > 0'),
    (lambda: Line(speed=0.0), 'speed must be > 0'),
    (lambda: Line(heading=float('inf')), 'heading must be a finite number'),
])
def test_invalid_parameters_are_refused_by_name(make, message):
    with pytest.raises(ValueError, match=message):
        make()


@pytest.mark.parametrize('duration, spacing, expected', [
    (1.0, 0.5, [0.0, 0.5, 1.0]),
    (1.2, 0.5, [0.0, 0.5, 1.0, 1.2]),   # the last pose is always the end
    (0.3, 0.5, [0.0, 0.3]),
])
def test_path_sample_times_end_at_the_duration(duration, spacing, expected):
    np.testing.assert_allclose(sample_times(duration, spacing), expected, atol=1e-12)
