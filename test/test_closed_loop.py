"""Closed-loop properties of the offline runner, and the paper's comparison."""

from dataclasses import replace

from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.core.disturbance import DisturbanceSchedule, OdometryNoise
from diff_drive_tracking.core.laws import ControllerConfig, Law, PAPER_LAWS
from diff_drive_tracking.core.model import DiffDriveGeometry
from diff_drive_tracking.core.scenario import InitialState, Scenario
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.core.trajectories import Circle, FigureEight, Line
from diff_drive_tracking.studies.table import PAPER_TABLE_1
import numpy as np
import pytest

EXACT_TRACKING = 1e-6    # [m] the bound for the sampled law on a circle
CALIBRATION = 0.30       # FF row within 30 % of the paper's (README, calibration)


def clean_scenario(trajectory, *, rate=50.0, duration=30.0, law=Law.FF_FB,
                   initial=InitialState(), physics=1):
    return Scenario(name='test', trajectory=trajectory, duration=duration,
                    control_rate=rate, physics_rate=rate * physics, initial=initial,
                    controller=ControllerConfig(law=law), robot=DiffDriveGeometry(),
                    disturbances=DisturbanceSchedule(), noise=OdometryNoise(), seed=0)


def position_errors(result):
    log = result.log
    return np.hypot(log.x - log.x_ref, log.y - log.y_ref)


@pytest.mark.parametrize('circle', [Circle(radius=1.0, period=20.0),
                                    Circle(radius=0.5, period=8.0, direction='cw', phase=2.0)])
@pytest.mark.parametrize('physics', [1, 4])
def test_ff_fb_on_a_circle_stays_on_it_to_1e_6(circle, physics):
    result = simulate(clean_scenario(circle, physics=physics))
    assert position_errors(result).max() < EXACT_TRACKING


def test_ff_fb_error_on_the_figure_eight_shrinks_with_the_control_period():
    eight = FigureEight(amplitude_x=1.0, amplitude_y=0.5, period=30.0)
    coarse = position_errors(simulate(clean_scenario(eight, rate=50.0))).max()
    fine = position_errors(simulate(clean_scenario(eight, rate=500.0))).max()
    assert coarse > 0.0
    # first order in the period: 10x shorter period gives about 10x smaller error
    assert 7.0 < coarse / fine < 13.0


@pytest.mark.parametrize('dx', [-0.3, 0.0, 0.3])
@pytest.mark.parametrize('dy', [-0.3, 0.0, 0.3])
@pytest.mark.parametrize('dtheta', [-0.6, 0.0, 0.6])
def test_feedback_converges_from_a_grid_of_initial_errors(dx, dy, dtheta):
    line = Line(speed=0.3, heading=0.4)
    start = line.sample(0.0)
    initial = InitialState(x=start.x + dx, y=start.y + dy, theta=start.heading + dtheta)
    result = simulate(clean_scenario(line, law=Law.FB, duration=20.0, initial=initial))
    errors = position_errors(result)
    assert errors[-1] < 1e-3
    assert errors[-1] < 0.01 * max(errors[0], 0.1)


@pytest.mark.parametrize('dx, dy', [(0.2, 0.0), (0.0, -0.2), (-0.15, 0.15)])
def test_ff_fb_converges_on_the_figure_eight_from_an_offset(dx, dy):
    eight = FigureEight()
    start = eight.sample(0.0)
    initial = InitialState(x=start.x + dx, y=start.y + dy)
    errors = position_errors(simulate(clean_scenario(eight, initial=initial)))
    assert errors[-500:].max() < 1e-3


def test_same_scenario_and_seed_give_identical_runs():
    scenario = load_scenario('paper_infinity')
    a, b = simulate(scenario), simulate(scenario)
    np.testing.assert_array_equal(a.log.x, b.log.x)
    assert a.metrics == b.metrics


def test_another_seed_gives_another_noisy_run():
    scenario = load_scenario('paper_infinity')
    assert simulate(scenario).metrics != simulate(replace(scenario, seed=7)).metrics


@pytest.fixture(scope='module')
def paper_runs():
    runs = {}
    for name in ('paper_circle', 'paper_infinity'):
        scenario = load_scenario(name)
        for law in PAPER_LAWS:
            runs[(name, law)] = simulate(scenario.with_law(law)).metrics
    return runs


@pytest.mark.parametrize('name', ['paper_circle', 'paper_infinity'])
@pytest.mark.parametrize('axis', ['rmse_x', 'rmse_y'])
def test_paper_ordering_ff_fb_smallest_ff_largest(paper_runs, name, axis):
    ff, fb, ff_fb = (getattr(paper_runs[(name, law)], axis) for law in PAPER_LAWS)
    assert ff_fb < fb < ff


@pytest.mark.parametrize('name', ['paper_circle', 'paper_infinity'])
def test_ff_fb_at_or_below_the_paper(paper_runs, name):
    ours = paper_runs[(name, Law.FF_FB)]
    paper_x, paper_y = PAPER_TABLE_1[(name, Law.FF_FB)]
    assert ours.rmse_x <= paper_x and ours.rmse_y <= paper_y


@pytest.mark.parametrize('name', ['paper_circle', 'paper_infinity'])
def test_calibrated_ff_row_is_within_30_percent_of_the_paper(paper_runs, name):
    ours = paper_runs[(name, Law.FF)]
    for got, want in zip((ours.rmse_x, ours.rmse_y), PAPER_TABLE_1[(name, Law.FF)]):
        assert abs(got / want - 1.0) < CALIBRATION


def test_odometry_noise_reports_its_variances_with_a_floor():
    noise = OdometryNoise(position_std=0.01, heading_std=0.0, linear_speed_std=0.1)
    assert noise.pose_variance(1e-9) == pytest.approx((1e-4, 1e-4, 1e-9))
    assert noise.twist_variance(1e-9) == pytest.approx((1e-2, 1e-9))
