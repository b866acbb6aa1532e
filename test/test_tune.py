"""ddt tune: the gains that minimize RMSE plus effort, within the wheel limits."""

from dataclasses import replace
import json
import math
import re

from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.cli import main
from diff_drive_tracking.core.laws import Gains, Law
from diff_drive_tracking.core.parameters.controller import specs
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.studies.tune import EFFORT_WEIGHT, parameter_snippet, tune
import numpy as np
import pytest
import yaml

pytestmark = pytest.mark.ros   # the module imports the ROS stack


@pytest.fixture(scope='module')
def short_scenarios():
    return [replace(load_scenario(name), duration=8.0)
            for name in ('paper_circle', 'paper_infinity')]


def scalar_cost(scenarios, space, point):
    """Return the cost of one point from scalar runs and the command log, by hand."""
    costs = []
    for scenario in scenarios:
        run = simulate(replace(scenario.with_law(Law.FF_FB) if space.name in ('poles', 'lqr')
                               else scenario,
                               controller=space.config(scenario.controller, point)))
        g, log = scenario.robot, run.log
        half = 0.5 * g.track_width * log.omega_cmd
        wheels = np.stack([(log.v_cmd - half), (log.v_cmd + half)])     # rim speeds [m/s]
        rates = np.abs(np.diff(wheels, axis=1)).max(axis=0) / scenario.control_period
        costs.append((run.metrics.rmse_position, math.sqrt(np.mean(rates ** 2))))
    rmse, effort = np.mean(costs, axis=0)
    return rmse + EFFORT_WEIGHT * effort


@pytest.mark.parametrize('space', ['poles', 'lqr'])
def test_the_best_gains_cost_what_a_scalar_run_says_and_beat_the_defaults(short_scenarios,
                                                                          space):
    tuning = tune(short_scenarios, Law.FF_FB, space)
    best, chosen = tuning.best, tuning.space
    assert best.admissible and best.cost == tuning.candidates[0].cost
    assert [c.cost for c in tuning.candidates] == sorted(c.cost for c in tuning.candidates)
    assert best.cost == pytest.approx(scalar_cost(short_scenarios, chosen, best.parameters),
                                      rel=1e-9)
    own = chosen.own(short_scenarios[0].controller)
    assert tuning.baseline.cost == pytest.approx(scalar_cost(short_scenarios, chosen, own),
                                                 rel=1e-9)
    # the defaults are no optimum: the search finds better gains (2.4 rad/s, 3.0 here)
    assert best.cost < 0.9 * tuning.baseline.cost and best.parameters != own
    # the snippet is a parameter file of the controller node giving the same K
    values = yaml.safe_load(parameter_snippet(tuning))['/**/controller']['ros__parameters']
    assert set(values) <= {spec.name for spec in specs()}
    assert values['gain_source'] == space and values['law'] == 'ff_fb'
    if space == 'poles':
        gains = Gains.from_poles(values['natural_frequency_x'], values['damping_x'],
                                 values['natural_frequency_y'], values['damping_y'])
    else:
        gains = Gains.from_lqr(*(values[f'lqr_{n}'] for n in (
            'q_position_x', 'q_velocity_x', 'r_x', 'q_position_y', 'q_velocity_y', 'r_y')))
    assert (gains.k1, gains.k2, gains.k3, gains.k4) == pytest.approx(best.gains, rel=1e-5)


@pytest.mark.parametrize('law, names', [
    (Law.KANAYAMA, ('kanayama.kx', 'kanayama.ky', 'kanayama.kth')),
    (Law.PURE_PURSUIT, ('pure_pursuit.lookahead_time',))])
def test_the_peer_laws_are_tuned_by_the_same_procedure_in_their_own_gains(
        short_scenarios, law, names):
    tuning = tune(short_scenarios, law)
    best = tuning.best
    # the search moves off the defaults to a lower cost (the baseline is a candidate too,
    # so returning it would pass a <= check)
    assert best.admissible and best.cost < tuning.baseline.cost
    assert best.parameters != tuning.baseline.parameters
    assert best.cost == pytest.approx(
        scalar_cost([s.with_law(law) for s in short_scenarios], tuning.space,
                    best.parameters), rel=1e-9)
    values = yaml.safe_load(parameter_snippet(tuning))['/**/controller']['ros__parameters']
    assert values['law'] == law.value and set(names) <= set(values)
    assert set(values) <= {spec.name for spec in specs()}
    assert tuple(values[n] for n in names) == pytest.approx(best.gains, rel=1e-5)
    with pytest.raises(ValueError, match=f'law {law.value} is tuned in'):
        tune(short_scenarios, law, 'poles')


def test_a_base_whose_wheels_cannot_follow_rules_out_the_fast_gains(short_scenarios):
    # the paper's independent clamp lets a command exceed the wheels; on a slow base the
    # search must keep within them
    slow = [replace(s, robot=replace(s.robot, max_wheel_speed=7.5),
                    controller=replace(s.controller, max_angular_speed=50.0))
            for s in short_scenarios]
    tuning = tune(slow, Law.FB)
    assert any(not c.admissible for c in tuning.candidates)
    assert tuning.best.admissible and tuning.best.over_limit <= 0.01
    assert all(math.isinf(c.cost) for c in tuning.candidates if not c.admissible)


def test_tune_prints_the_table_and_refuses_a_law_without_gains(capsys):
    assert main(['tune', 'paper_circle', '--law', 'ff']) == 2
    assert capsys.readouterr().err.strip() == \
        'ddt: error: law ff has no gains to tune (K of eq. 13 is feedback)'
    assert main(['tune', 'circle_undisturbed', '--law', 'fb', '--json']) == 0
    report = json.loads(capsys.readouterr().out)
    assert report['best'] == report['candidates'][0]
    assert report['best']['cost'] <= report['baseline']['cost']
    assert 'gain_source: poles' in report['snippet']
    # a TPE budget below one batch of proposals says the least number of trials
    assert main(['tune', 'paper_circle', '--law', 'fb', '--optimizer', 'tpe',
                 '--trials', '8']) == 2
    assert capsys.readouterr().err.strip() == (
        'ddt: error: the TPE sampler proposes 12 points at a time: give at least 12 trials '
        '(and a batch of at least 1), got 8')


def test_the_optimizer_is_seeded_keeps_its_budget_and_scores_as_the_grid_does(
        short_scenarios):
    from diff_drive_tracking.studies.tune import evaluate, optimize
    first = optimize(short_scenarios, Law.KANAYAMA, trials=6, batch=3, seed=4)
    again = optimize(short_scenarios, Law.KANAYAMA, trials=6, batch=3, seed=4)
    assert len(first.candidates) == 6
    assert [c.parameters for c in first.candidates] == [c.parameters for c in again.candidates]
    # every point within the box of the space (kth a factor of the critical 2 sqrt(ky))
    for c in first.candidates:
        kx, ky, kth = c.parameters
        assert 0.3 <= kx <= 30.0 and 1.0 <= ky <= 1000.0
        assert 0.25 <= kth / (2.0 * math.sqrt(ky)) <= 4.0
    best = first.best
    runs = [s.with_law(Law.KANAYAMA) for s in short_scenarios]
    assert best.cost == evaluate(runs, first.space, [best.parameters])[0].cost
    assert best.cost == pytest.approx(scalar_cost(runs, first.space, best.parameters),
                                      rel=1e-9)
    with pytest.raises(ValueError, match=re.escape(
            'the TPE sampler proposes 3 points at a time: give at least 3 trials (and a '
            'batch of at least 1), got 2')):
        optimize(short_scenarios, Law.KANAYAMA, trials=2, batch=3)


def test_scenarios_run_side_by_side_give_the_same_costs(short_scenarios):
    from diff_drive_tracking.studies.tune import evaluate, spaces
    points = [(2.0, 1.0, 2.0, 1.0), (3.0, 0.8, 3.0, 0.8)]
    runs = [s.with_law(Law.FF_FB) for s in short_scenarios]
    from diff_drive_tracking.studies.pool import Pool
    alone = evaluate(runs, spaces()['poles'], points)
    with Pool(jobs=2) as pool:
        side_by_side = evaluate(runs, spaces()['poles'], points, pool=pool)
    assert [c.cost for c in alone] == [c.cost for c in side_by_side]


def test_the_held_out_costs_run_the_tuned_law(short_scenarios):
    """The held-out scenarios come with the paper's law: they must run the tuned one."""
    from diff_drive_tracking.studies.tune import held_out_costs
    tuning = tune(short_scenarios[:1], Law.KANAYAMA)
    best, _ = held_out_costs(tuning, short_scenarios[1:])
    expected = scalar_cost([s.with_law(Law.KANAYAMA) for s in short_scenarios[1:]],
                           tuning.space, tuning.best.parameters)
    assert best.cost == pytest.approx(expected, rel=1e-9)
