"""
Identification while tracking (core/online_identification.py) and what it feeds, without ROS.

The runs are offline runs of the controller's defaults on the kinematic base, with a lag
and a dead time the controller is not told of; :func:`simulate`'s ``on_cycle`` watches the
values in force.
"""

import math

from diff_drive_tracking.core import online_identification as online
from diff_drive_tracking.core.demand import DemandCheck
from diff_drive_tracking.core.identification import _switch_states
from diff_drive_tracking.core.laws import ControllerConfig, Law
from diff_drive_tracking.core.model import Twist2D
from diff_drive_tracking.core.scenario import scenario_from_dict
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.core.trajectories import Circle
import numpy as np
import pytest

CIRCLE = {'type': 'circle', 'radius': 1.0, 'period': 40.0}     # the shipped one
DEAD_TIME_TOLERANCE = 0.01       # [s] what a 60 s circle from rest pins down
TIME_CONSTANT_TOLERANCE = 0.01   # [s], and 10 % of the lag


def lagging(tau, dead, *, trajectory=CIRCLE, duration=60.0, initial=None, noise=0.001,
            **controller):
    return scenario_from_dict({
        'name': 'lagging', 'trajectory': trajectory, 'duration': duration,
        'control_rate': 50.0, 'physics_rate': 1000.0, 'initial': initial or {'speed': 0.0},
        'controller': {'law': 'ff_fb', 'max_linear_speed': 0.3, 'max_angular_speed': 2.84,
                       'max_linear_acceleration': 1.0, **controller},
        'robot': {'wheel_radius': 0.033, 'track_width': 0.16, 'max_wheel_speed': 12.0},
        'actuators': {'time_constant': tau, 'dead_time': dead},
        'noise': {'position_std': noise, 'heading_std': noise}, 'seed': 3}, source='test')


def watched(scenario):
    """Run ``scenario``; return its result and the values in force at every cycle."""
    seen = []
    result = simulate(scenario, on_cycle=lambda t, tracker: seen.append((t, *tracker.actuators)))
    return result, np.array(seen)


def test_a_chunk_of_commands_gives_the_states_of_the_recursion():
    rng = np.random.default_rng(1)
    times = np.cumsum(rng.uniform(0.01, 0.03, 20))
    values = rng.uniform(-1.0, 1.0, (20, 2))
    x0 = rng.uniform(-1.0, 1.0, (len(online.TIME_CONSTANTS), 2))
    i0 = rng.uniform(-1.0, 1.0, (len(online.TIME_CONSTANTS), 2))
    x, integral = online.lagged_states(times, values, x0, i0)
    for axis in (0, 1):
        for m, tau in enumerate(online.TIME_CONSTANTS):
            xs, integrals = _switch_states(times, values[:, axis], np.array([tau]), x0[m, axis])
            np.testing.assert_allclose(x[:, m, axis], xs[1:, 0], atol=1e-12)
            np.testing.assert_allclose(integral[:, m, axis], i0[m, axis] + integrals[1:, 0],
                                       atol=1e-12)


@pytest.mark.parametrize('tau, dead', [(0.05, 0.0), (0.1, 0.04), (0.15, 0.05), (0.2, 0.08)])
def test_on_the_shipped_circle_from_rest_the_values_in_force_reach_the_bases(tau, dead):
    _, seen = watched(lagging(tau, dead, duration=25.0))
    t, in_dead, in_tau = seen.T
    settled = t >= 10.0
    assert np.all(np.abs(in_dead[settled] - dead) < DEAD_TIME_TOLERANCE)
    assert np.all(np.abs(in_tau[settled] - tau) < TIME_CONSTANT_TOLERANCE + 0.1 * tau)


def test_identification_brings_the_paper_law_to_what_it_does_told_the_values():
    """The lag 0.2 s and dead time 80 ms unsettle the real-base gains when nobody says them."""
    base = lagging(0.2, 0.08, duration=30.0, actuator_identification=False)
    unknown = simulate(base).metrics
    told = simulate(base.with_settings(actuator_dead_time=0.08,
                                       actuator_time_constant=0.2)).metrics
    identified = simulate(base.with_settings(actuator_identification=True)).metrics
    # measured (x / y): unknown 26.6 / 25.8 mm, told 0.34 / 5.0 mm, identified 0.93 / 6.2 mm
    assert unknown.rmse_position > 5.0 * identified.rmse_position
    assert identified.rmse_position < 1.3 * told.rmse_position


def test_the_values_move_at_most_at_their_rates_and_stay_within_their_bounds():
    """A dead time beyond the grid's (0.35 s): the value stops at the bound."""
    _, beyond = watched(lagging(0.05, 0.35, duration=40.0))
    _, fast = watched(lagging(0.2, 0.08, duration=20.0))
    for seen in (beyond, fast):
        t, dead, tau = seen.T
        rate = np.diff(t)
        assert np.all(np.abs(np.diff(dead)) <= online.DEAD_TIME_RATE * rate + 1e-9)
        assert np.all(np.abs(np.diff(tau)) <= online.TIME_CONSTANT_RATE * rate + 1e-9)
        assert np.all((0.0 <= dead) & (dead <= online.MAX_DEAD_TIME))
        assert np.all((0.0 <= tau) & (tau <= online.MAX_TIME_CONSTANT))
    assert beyond[-1, 1] == pytest.approx(online.MAX_DEAD_TIME, abs=0.005)


def test_a_run_that_excites_nothing_keeps_the_configured_values():
    """Already at speed on a line, no noise: the command never changes, nothing is learnt."""
    scenario = lagging(0.1, 0.04, trajectory={'type': 'line', 'speed': 0.2},
                       initial={'speed': 0.2}, noise=0.0, duration=30.0,
                       actuator_dead_time=0.02, actuator_time_constant=0.05)
    _, seen = watched(scenario)
    assert np.all(np.abs(seen[:, 1] - 0.02) < 0.005)
    assert np.all(np.abs(seen[:, 2] - 0.05) < 0.01)


def test_on_an_ideal_base_identification_costs_no_accuracy():
    ideal = lagging(0.0, 0.0, actuator_identification=False)
    off = simulate(ideal).metrics
    result, seen = watched(ideal.with_settings(actuator_identification=True))
    assert np.all(seen[:, 1] < 0.01) and np.all(seen[:, 2] < 0.02)
    assert result.metrics.rmse_position < 1.05 * off.rmse_position


def test_a_value_set_at_run_time_is_in_force_and_the_new_prior():
    from dataclasses import replace
    scenario = lagging(0.1, 0.04)
    tracker_config = scenario.controller
    from diff_drive_tracking.core.tracker import Tracker
    tracker = Tracker(tracker_config, 0.02, 0.5)
    # identification starts at the first odometry; give it one by a cycle
    from diff_drive_tracking.core.laws import MeasuredState
    from diff_drive_tracking.core.model import Pose2D
    from diff_drive_tracking.core.tracker import Odometry
    reference = Circle().sample(0.0)
    tracker.step(0.0, Odometry(0.0, MeasuredState(Pose2D(1.0, 0.0, 1.57), 0.0)), [reference],
                 10.0, start_time=0.0)
    assert tracker.identifier is not None and tracker.actuators == (0.0, 0.0)
    estimator = replace(tracker_config.estimator, actuator_dead_time=0.07,
                        actuator_time_constant=0.12)
    tracker.reconfigure(replace(tracker_config, estimator=estimator))
    assert tracker.actuators == (0.07, 0.12) and tracker.identifier.configured == (0.07, 0.12)
    tracker.reconfigure(replace(tracker_config, estimator=replace(
        estimator, actuator_identification=False)))
    assert tracker.identifier is None and tracker.actuators == (0.07, 0.12)


def test_the_demand_check_says_each_kind_once_with_the_numbers_and_warns_a_while():
    check = DemandCheck()
    config = ControllerConfig(law=Law.FF_FB, max_linear_speed=0.22)
    fast = Circle(radius=1.0, period=2.0 * math.pi / 0.36).sample(0.0)     # 0.36 m/s
    said = check.check(0.0, fast, Twist2D(0.22, 0.36), Twist2D(0.22, 0.36), config)
    assert said == ['the reference asks a speed of 0.36 m/s, beyond the limit of 0.22 m/s: '
                    'the robot falls behind (said once)']
    assert check.check(1.0, fast, Twist2D(0.22, 0.36), Twist2D(0.22, 0.36), config) == []
    assert 'speed of 0.36 m/s' in check.warning(1.0) and check.warning(10.0) == ''


def test_a_base_short_of_its_command_is_said_once_the_command_stayed_above_for_a_second():
    check = DemandCheck()
    config = ControllerConfig(law=Law.FF_FB, max_linear_speed=1.0)
    fast = Circle(radius=1.0, period=2.0 * math.pi / 0.36).sample(0.0)
    said = []
    for k in range(60):                   # the base holds 0.22 m/s, commanded 0.36
        said += check.check(0.02 * k, fast, Twist2D(0.36, 0.36), Twist2D(0.22, 0.36), config)
    assert said == ['the base was seen to reach a speed of 0.22 m/s at most, and the reference '
                    'asks 0.36 m/s (commanded 0.36 m/s for 1 s): the robot falls behind '
                    '(said once)']
    assert check.reached == (0.22, 0.36)


def test_the_gain_of_an_odometry_that_reports_the_ground_goes_to_the_prediction():
    """Wheels 10 % small, the odometry's twist the ground's: 0.9 of each command shows."""
    from dataclasses import replace
    from diff_drive_tracking.core.disturbance import DisturbanceSchedule, ModelUncertainty
    scenario = replace(lagging(0.1, 0.04), disturbances=DisturbanceSchedule(
        (ModelUncertainty(0.0, wheel_radius_scale=0.9),)))
    gains = []
    simulate(scenario, on_cycle=lambda t, tracker: gains.append(
        tracker.identifier.gains if tracker.identifier is not None else (1.0, 1.0)))
    assert gains[-1] == pytest.approx((0.9, 0.9), abs=0.01)
    steps = np.abs(np.diff(np.array(gains), axis=0))
    assert np.all(steps <= online.GAIN_RATE * 0.02 + 1e-12)
