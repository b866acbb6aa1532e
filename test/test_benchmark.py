"""ddt benchmark: every law on a suite, gains fixed beforehand (studies.benchmark)."""

import json

from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.cli import main
from diff_drive_tracking.core.laws import Law
from diff_drive_tracking.studies.benchmark import load_suite, row, ROW_KEYS, with_gains
from diff_drive_tracking.studies.family import member_name, TRAINING_SEED
import numpy as np
import pytest
from shortened import short_scenario

ALL_LAWS = ['ff', 'fb', 'ff_fb', 'kanayama', 'pure_pursuit', 'mpc', 'rpp']


def benchmark(capsys, *args):
    assert main(['benchmark', *args, '--json']) == 0
    return json.loads(capsys.readouterr().out)


def test_the_default_suite_covers_the_cases_and_every_law():
    suite = load_suite()
    assert [law.value for law in suite.laws] == ALL_LAWS
    assert {'paper_circle', 'paper_infinity', 'start_offset', 'push', 'wrong_wheel_radius',
            'line_reverse', 'turtlebot_encoders', 'three_point_turn'} == set(suite.scenarios)
    # tuned on the training family, whose members are in no suite
    trained = {member_name(TRAINING_SEED, i) for i in range(100)}
    for name in ('default', 'quick', 'transients', 'robust'):
        assert not trained & set(load_suite(name).scenarios)
    for name in suite.scenarios:
        load_scenario(name)


def test_every_law_on_every_scenario_and_the_same_table_twice(capsys):
    first = benchmark(capsys, '--suite', 'quick')
    assert [(r['scenario'], r['law']) for r in first] == \
        [(name, law) for name in ('paper_circle', 'line_reverse') for law in ALL_LAWS]
    assert all(tuple(r) == ROW_KEYS for r in first)
    assert benchmark(capsys, '--suite', 'quick') == first


def test_the_plots_show_every_scenario(capsys, tmp_path):
    pytest.importorskip('matplotlib')    # make compat's Python 3.12 stack has no plotting
    assert main(['benchmark', '--suite', 'quick', '--plots', str(tmp_path)]) == 0
    for name in ('paper_circle', 'line_reverse'):
        assert (tmp_path / f'benchmark_{name}.png').read_bytes()[:4] == b'\x89PNG'


def test_the_suite_gains_replace_the_scenario_gains():
    suite = load_suite()
    scenario = load_scenario('paper_circle')
    kanayama = with_gains(scenario, Law.KANAYAMA, suite.parameters[Law.KANAYAMA])
    assert kanayama.controller.parameters.ky == suite.parameters[Law.KANAYAMA]['kanayama.ky']
    ff_fb = with_gains(scenario, Law.FF_FB, suite.parameters[Law.FF_FB])
    wn = suite.parameters[Law.FF_FB]['natural_frequency_x']
    assert ff_fb.controller.gains.k1 == pytest.approx(wn ** 2)
    # all else stays the scenario's
    assert ff_fb.controller.estimator == scenario.controller.estimator
    assert with_gains(scenario, Law.FF, {}).controller.gains == scenario.controller.gains


def test_the_row_metrics_on_series_by_hand():
    scenario = load_scenario('circle_undisturbed')       # no event: the start is the transient
    t = np.arange(0.0, 10.0 + 1e-9, 0.02)
    error_x = np.where(t < 3.0, 0.02, 0.004)             # 2 cm until 3 s, then 4 mm
    error_y = np.zeros_like(t)
    v = np.where(t < 1.0, 0.1, 0.3)                      # one step of +0.2 m/s
    omega = np.zeros_like(t)
    r = row(scenario, Law.FB, t, error_x, error_y, v, omega)
    assert r['settling_time'] == pytest.approx(3.0)
    assert r['steady_rmse'] == pytest.approx(0.004)      # from 5 s on
    assert r['max_error'] == pytest.approx(0.02) and r['rmse_y'] == 0.0
    assert r['effort_v'] == pytest.approx(0.2) and r['effort_omega'] == 0.0
    # the step of 0.2 m/s in one period is 10 m/s^2: beyond max_linear_acceleration, once
    assert r['saturated'] == pytest.approx(1 / len(t))
    never = row(scenario, Law.FB, t, np.full_like(t, 0.05), error_y, v, omega)
    assert never['settling_time'] is None


@pytest.mark.ros
def test_through_the_nodes_the_numbers_are_the_offline_ones(capsys, tmp_path):
    """A suite of a scenario file, not a shipped name: the nodes run that file, in lockstep."""
    short = short_scenario(tmp_path, 'paper_circle', 8.0)
    suite = tmp_path / 'suite.yaml'
    suite.write_text(
        'training: benchmark_training\n'
        'laws:\n  ff_fb: {gain_source: poles, natural_frequency_x: 3.0, damping_x: 1.0,\n'
        '          natural_frequency_y: 3.0, damping_y: 1.0}\n'
        '  kanayama: {kanayama.kx: 5.0, kanayama.ky: 100.0, kanayama.kth: 20.0}\n'
        f'suites:\n  one: [{short}]\n')
    offline = benchmark(capsys, '--file', str(suite), '--suite', 'one')
    nodes = benchmark(capsys, '--file', str(suite), '--suite', 'one', '--nodes')
    assert [r['law'] for r in nodes] == ['ff_fb', 'kanayama']
    for ours, theirs in zip(nodes, offline):
        for key in ('rmse_x', 'rmse_y', 'max_error', 'steady_rmse', 'effort_v',
                    'effort_omega', 'saturated', 'cross_track_rmse', 'cross_track_max',
                    'lag_end'):
            # the same arithmetic (measured: within 1e-14)
            assert ours[key] == pytest.approx(theirs[key], abs=1e-9), key
        assert ours['completion_time'] == pytest.approx(theirs['completion_time'], abs=1e-9)


def test_an_unknown_suite_is_one_line(capsys):
    assert main(['benchmark', '--suite', 'nosuch']) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("ddt: error: no suite 'nosuch' in ") and \
        'default, lagging, physics, quick' in err


POLES = 'gain_source: poles, natural_frequency_x: 3, damping_x: 1, natural_frequency_y: 3'


@pytest.mark.parametrize('laws, says', [
    ('', 'give the laws to race as a mapping'),
    ('laws: 3', 'give the laws to race as a mapping'),
    ('laws: {}', 'give the laws to race as a mapping'),
    ('laws: {bogus: {}}', "no law 'bogus' (laws: ff, fb, ff_fb"),
    ('laws: {ff_fb: [1]}', 'law ff_fb: give its parameters as a mapping'),
    ('laws: {ff_fb: {turn_gain: 3}}', 'unknown: turn_gain; missing: natural_frequency_x'),
    (f'laws: {{ff_fb: {{{POLES}}}}}', 'missing: damping_y'),
    (f'laws: {{ff_fb: {{{POLES}, damping_y: -1}}}}', 'k4 must be > 0'),
    ('laws: {ff_fb: {gain_source: nope}}', 'tuned in poles or lqr, not nope'),
    ('laws: {kanayama: {kanayama.kx: abc, kanayama.ky: 1, kanayama.kth: 1}}',
     "kanayama.kx must be a number, got 'abc'"),
    ('laws: {kanayama: {kanayama.kx: true, kanayama.ky: 1, kanayama.kth: 1}}',
     'kanayama.kx must be a number, got True'),
    ('laws: {mpc: {mpc.position_weight: 1, mpc.heading_weight: 1, '
     'mpc.yaw_rate_weight: .nan}}', "'mpc.yaw_rate_weight' must be a number, got nan"),
    ('laws: {kanayama: {kanayama_kx: 1, kanayama.ky: 1, kanayama.kth: 1}}',
     'did you mean: kanayama_kx is now kanayama.kx?'),
    ('laws: {ff_fb: {gain_source: lqr, lqr_q_position_x: 1, lqr_q_velocity_x: 1, '
     'lqr_q_position_y: 1, lqr_q_velocity_y: 1, lqr_r_x: 2}}', 'lqr_r_x is 1.0 in its space'),
    ('laws: {ff: {kanayama_kx: 1}}', 'law ff has no gains'),
])
def test_a_malformed_benchmark_file_is_one_line(capsys, tmp_path, laws, says):
    """Every law entry is checked before a run: a clear line, never a traceback or a skip."""
    path = tmp_path / 'bench.yaml'
    path.write_text(f'{laws}\nsuites: {{q: [paper_circle]}}\n')
    assert main(['benchmark', '--file', str(path), '--suite', 'q']) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f'ddt: error: {path}: ') and says in err and '\n' not in err, err


def test_a_benchmark_file_names_every_gain_it_sets(tmp_path):
    """The gains a valid file sets are the ones the runs get (none dropped)."""
    path = tmp_path / 'bench.yaml'
    path.write_text(f'laws: {{ff: null, ff_fb: {{{POLES}, damping_y: 0.5}}}}\n'
                    'suites: {q: [paper_circle], r: {family: 2, seed: 3}}\n')
    suite = load_suite('q', path)
    assert suite.laws == (Law.FF, Law.FF_FB) and suite.parameters[Law.FF] == {}
    run = with_gains(load_scenario('paper_circle'), Law.FF_FB, suite.parameters[Law.FF_FB])
    gains = run.controller.gains
    assert (gains.k1, gains.k2, gains.k3, gains.k4) == pytest.approx((9.0, 6.0, 9.0, 3.0))
    assert load_suite('r', path).scenarios == ('family_3_000', 'family_3_001')
