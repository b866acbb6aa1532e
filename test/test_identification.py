"""
The fit of a base's dead time, lag and gain (core/identification.py), without ROS.

The runs are the simulated base of the offline runner (:class:`SimulatedRobot`) driven by
steps of random size every 0.8 s on both axes, so each test knows the true values.
"""

import math

from diff_drive_tracking.core import identification as ident
from diff_drive_tracking.core.disturbance import (DisturbanceSchedule, ModelUncertainty,
                                                  OdometryNoise, PoseKick)
from diff_drive_tracking.core.model import DiffDriveGeometry, Pose2D, Twist2D
from diff_drive_tracking.core.plant import Actuators
from diff_drive_tracking.core.robot import RobotSpec, SimulatedRobot
from diff_drive_tracking.core.sensors import OdometrySource
import numpy as np
import pytest

GEOMETRY = DiffDriveGeometry(0.033, 0.16, 100.0)
DEAD_TIME_TOLERANCE = 0.005      # [s] the bound for a 30 s run
TIME_CONSTANT_TOLERANCE = 0.10   # relative
NOISE_FREE = 1e-3                # [s] and relative: what a run without noise gives


def stepped_run(tau, dead, *, duration=30.0, noise=0.0, odometry=OdometrySource(),
                events=(), seed=1, rate=50.0, max_wheel_acceleration=math.inf):
    """Drive a simulated base with random steps; return its axis data and its truth's."""
    period = 1.0 / rate
    spec = RobotSpec(GEOMETRY, DisturbanceSchedule(events),
                     OdometryNoise(position_std=noise, heading_std=noise), period, 4,
                     Pose2D(0.0, 0.0, 0.0), 0.0, seed,
                     actuators=Actuators(tau, dead, max_wheel_acceleration),
                     odometry=odometry)
    robot = SimulatedRobot(spec)
    rng = np.random.default_rng(seed)
    sent, commands, stamps, poses, truth = [], [], [], [], []
    command = Twist2D(0.0, 0.0)
    for k in range(int(round(duration * rate)) + 1):
        robot.advance_to(k * period)
        sample = robot.last_sample
        robot.advance_to(sample.delivery)
        robot.deliveries(sample.delivery)
        stamps.append(sample.stamp)
        poses.append(tuple(sample.pose))
        truth.append(tuple(sample.truth.pose))
        if k % 40 == 0:
            command = Twist2D(float(rng.uniform(-0.2, 0.2)), float(rng.uniform(-1.5, 1.5)))
        robot.command(sample.delivery, command)
        sent.append(sample.delivery)
        commands.append(tuple(command))
    return (ident.axis_data(sent, commands, stamps, poses),
            ident.axis_data(sent, commands, stamps, truth))


def test_the_lag_integral_is_the_integral_of_the_lagged_command():
    rng = np.random.default_rng(4)
    t_switch = np.cumsum(rng.uniform(0.01, 0.05, 40))
    u = rng.uniform(-1.0, 1.0, 40)
    queries = np.linspace(t_switch[0] - 0.05, t_switch[-1] + 0.1, 57)
    fine = np.arange(t_switch[0] - 0.05, t_switch[-1] + 0.1, 1e-5)
    for tau in (0.0, 0.03, 0.2):
        # the same lag stepped on a fine grid: x follows u with the exact decay per step
        held = np.where(fine < t_switch[0], 0.3,
                        u[np.maximum(np.searchsorted(t_switch, fine, side='right') - 1, 0)])
        x = np.empty_like(fine)
        state = 0.3
        decay = math.exp(-1e-5 / tau) if tau > 0.0 else 0.0
        for i, target in enumerate(held):
            x[i] = state
            state = target + (state - target) * decay
        integral = np.concatenate([[0.0], np.cumsum(0.5 * (x[1:] + x[:-1]) * 1e-5)])
        integral -= np.interp(t_switch[0], fine, integral)
        expected = np.interp(queries, fine, integral)
        got = ident.lag_integral(t_switch, u, tau, queries, x0=0.3)
        np.testing.assert_allclose(got, expected, atol=5e-5, err_msg=f'tau {tau}')
    # several lags at once are each the one of its own
    many = ident.lag_integral(t_switch, u, np.array([0.0, 0.03]), queries, x0=0.3)
    np.testing.assert_allclose(many[:, 1], ident.lag_integral(t_switch, u, 0.03, queries,
                                                              x0=0.3))


@pytest.mark.parametrize('tau, dead', [(0.02, 0.0), (0.05, 0.02), (0.1, 0.04), (0.15, 0.05),
                                       (0.2, 0.08)])
def test_a_noise_free_run_gives_the_true_dead_time_lag_and_gain_on_both_axes(tau, dead):
    (linear, angular), _ = stepped_run(tau, dead)
    for data in (linear, angular):
        fit = ident.fit_axis(data)
        assert fit.excited, fit.reason
        assert fit.dead_time == pytest.approx(dead, abs=NOISE_FREE), data.axis
        assert fit.time_constant == pytest.approx(tau, rel=NOISE_FREE * 10), data.axis
        assert fit.gain == pytest.approx(1.0, abs=NOISE_FREE), data.axis


@pytest.mark.parametrize('seed', [1, 2, 3])
def test_with_pose_noise_the_fit_is_within_the_bounds_and_its_uncertainty_covers_it(seed):
    tau, dead = 0.12, 0.06
    (linear, angular), _ = stepped_run(tau, dead, noise=0.001, seed=seed)
    for data in (linear, angular):
        fit = ident.fit_axis(data)
        assert fit.excited, fit.reason
        assert abs(fit.dead_time - dead) < DEAD_TIME_TOLERANCE, data.axis
        assert abs(fit.time_constant - tau) < TIME_CONSTANT_TOLERANCE * tau, data.axis
        # the stated uncertainty is honest: the truth within four of it
        assert abs(fit.dead_time - dead) < 4.0 * fit.dead_time_std + 1e-4, data.axis
        assert abs(fit.time_constant - tau) < 4.0 * fit.time_constant_std + 1e-4, data.axis
        assert 0.0 < fit.dead_time_std < 0.003 and 0.0 < fit.time_constant_std < 0.005


def test_encoder_odometry_whose_twist_lags_half_a_period_gives_the_dead_time_of_the_wheels():
    """The fit compares displacements, so a twist averaged over the last period adds nothing."""
    encoders = OdometrySource(pose='encoders', twist='encoders', encoder_resolution=4096)
    (linear, angular), _ = stepped_run(0.08, 0.03, odometry=encoders)
    for data in (linear, angular):
        fit = ident.fit_axis(data)
        assert fit.dead_time == pytest.approx(0.03, abs=0.002), data.axis
        assert fit.time_constant == pytest.approx(0.08, rel=0.05), data.axis


def test_a_kick_of_the_pose_is_left_out_and_does_not_move_the_fit():
    kicks = (PoseKick(10.0, x=0.2, y=-0.1, theta=0.4), PoseKick(20.0, x=-0.3, theta=-0.5))
    (linear, angular), _ = stepped_run(0.1, 0.04, events=kicks)
    for data in (linear, angular):
        fit = ident.fit_axis(data)
        assert fit.dead_time == pytest.approx(0.04, abs=0.002), data.axis
        assert fit.time_constant == pytest.approx(0.1, rel=0.05), data.axis
        assert fit.windows < len(data.stamps) - 5     # the windows over the kicks went


def test_an_axis_whose_command_does_not_change_is_said_not_to_be_excited():
    (linear, angular), _ = stepped_run(0.1, 0.04)
    still = ident.AxisData('angular', angular.command_t, np.full(len(angular.command), 0.3),
                           angular.stamps, angular.position)
    fit = ident.fit_axis(still)
    assert not fit.excited and math.isnan(fit.dead_time)
    assert fit.reason.startswith('the command spans 0 rad/s only')
    result = ident.BaseIdentification((ident.fit_axis(linear), fit),
                                      (ident.reached(linear), ident.reached(angular)), ())
    dead_time, time_constant = result.controller_values()   # the linear axis alone
    assert dead_time == result.fits[0].dead_time
    with pytest.raises(ident.IdentificationError, match='neither axis was excited'):
        ident.BaseIdentification((fit, fit), result.reached, ()).controller_values()


def test_a_few_seconds_are_refused_with_the_number_of_windows_needed():
    (linear, _), _ = stepped_run(0.1, 0.04, duration=0.5)
    with pytest.raises(ident.IdentificationError, match=r'at least 40 are needed'):
        ident.fit_axis(linear)


def test_along_track_counts_reverse_negative_and_unwraps_the_heading():
    t = np.arange(5.0)
    poses = [(0.0, 0.0, 3.0), (-0.1, 0.0, 3.1), (-0.2, 0.0, -3.1), (-0.1, 0.0, -3.0),
             (0.0, 0.0, -3.0)]
    distance, heading = ident.along_track(t, np.array(poses))
    # facing about -x: moving to -x is forwards, back to +x is reverse
    assert distance[2] == pytest.approx(0.2, abs=0.01) and distance[4] == pytest.approx(
        0.0, abs=0.01)
    np.testing.assert_allclose(heading, [0.0, 0.1, 2 * math.pi - 6.1, 2 * math.pi - 6.0,
                                         2 * math.pi - 6.0], atol=1e-9)


def test_the_speed_scales_are_how_far_the_base_moved_per_reported_unit():
    """Wheels 5 % small, encoder odometry with the nominal radius: the truth moves 0.95x."""
    encoders = OdometrySource(pose='encoders', twist='encoders')
    slip = (ModelUncertainty(0.0, wheel_radius_scale=0.95, track_width_scale=1.1),)
    odometry, truth = stepped_run(0.05, 0.02, odometry=encoders, events=slip)
    result = ident.identify(*odometry, truth=truth)
    linear, angular = result.scales
    # the real yaw rate is 0.95 / 1.1 of what the nominal geometry gives
    assert linear.scale == pytest.approx(0.95, abs=2e-3)
    assert angular.scale == pytest.approx(0.95 / 1.1, abs=2e-3)
    assert linear.scale_std < 2e-3 and angular.scale_std < 2e-3


def test_the_peak_speed_and_acceleration_are_those_the_wheels_reach():
    """Wheels limited to 20 rad/s^2: the base's linear acceleration tops out at 20 r."""
    (linear, angular), _ = stepped_run(0.0, 0.02, max_wheel_acceleration=20.0)
    top = ident.reached(linear)
    # steps held 0.8 s, ramps of at most 0.4 / 0.66 s: the largest step's speed is reached
    assert top.speed == pytest.approx(np.max(np.abs(linear.command)), rel=0.02)
    assert top.acceleration == pytest.approx(20.0 * GEOMETRY.wheel_radius, rel=0.03)
    assert 0.0 < top.speed_std < 0.01 and 0.0 < top.acceleration_std < 0.05


@pytest.mark.parametrize('square, max_speed, max_yaw_rate, max_acceleration', [
    (2.0, 0.22, 2.0, 0.5), (1.0, 0.22, 2.0, 0.5), (4.0, 0.5, 1.0, 1.0), (0.6, 0.1, 3.0, 0.3)])
def test_the_identification_run_stays_in_its_square_and_within_its_limits(
        square, max_speed, max_yaw_rate, max_acceleration):
    from diff_drive_tracking.core.trajectories import Identification
    run = Identification(square=square, max_speed=max_speed, max_yaw_rate=max_yaw_rate,
                         max_acceleration=max_acceleration, track_width=0.16)
    assert 25.0 < run.duration < 45.0
    t = np.arange(-1.0, run.duration + 1.0, 0.002)
    s = run.sample(t)
    speed, rate = s.speed, s.angular_rate
    assert np.max(np.maximum(np.abs(s.x), np.abs(s.y))) <= 0.5 * square
    assert np.max(np.abs(speed)) <= max_speed and np.max(np.abs(rate)) <= max_yaw_rate
    assert np.max(np.abs(speed) + 0.08 * np.abs(rate)) <= max_speed      # a wheel's rim
    tangential = (s.vx * s.ax + s.vy * s.ay) / np.maximum(np.hypot(s.vx, s.vy), 1e-9)
    assert np.max(np.abs(tangential)) <= max_acceleration
    # from rest to rest, and both axes swept over most of their room
    assert speed[0] == speed[-1] == 0.0
    assert np.ptp(speed) > 0.4 * max_speed and np.ptp(rate) > 0.3 * max_yaw_rate


def test_an_identification_run_with_a_limit_that_is_no_limit_is_refused():
    from diff_drive_tracking.core.trajectories import Identification
    with pytest.raises(ValueError, match=r'^max_speed must be > 0 m/s, got -0.1$'):
        Identification(max_speed=-0.1)
