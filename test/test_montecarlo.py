"""ddt montecarlo: N varied runs of a scenario at once (studies.montecarlo)."""

import json
import math

from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.cli import main
from diff_drive_tracking.core.disturbance import ModelUncertainty, VelocityDisturbance
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.studies.montecarlo import variants, Variation
import pytest


def montecarlo(capsys, *args):
    assert main(['montecarlo', *args, '--json', '--no-plot']) == 0
    return json.loads(capsys.readouterr().out)


def test_json_has_the_runs_first_the_scenario_itself_and_a_summary_per_law(capsys):
    report = montecarlo(capsys, 'paper_circle', '--runs', '12', '--law', 'ff_fb', 'fb',
                        '--disturbance-spread', '0.5')
    runs = report['runs']
    assert len(runs) == 24 and {r['law'] for r in runs} == {'ff_fb', 'fb'}
    assert [r['seed'] for r in runs[:12]] == list(range(1, 13))   # seed + i
    scenario = load_scenario('paper_circle')
    first = simulate(scenario).metrics
    assert (runs[0]['rmse_x'], runs[0]['rmse_y']) == (first.rmse_x, first.rmse_y)
    assert len({r['rmse_x'] for r in runs[:12]}) == 12        # every run differs
    for law in ('ff_fb', 'fb'):
        rmse_x = sorted(r['rmse_x'] for r in runs if r['law'] == law)
        stats = report['summary'][law]['rmse_x']
        assert stats['max'] == rmse_x[-1]
        assert stats['mean'] == pytest.approx(sum(rmse_x) / 12, rel=1e-12)
        assert rmse_x[0] <= stats['p50'] <= stats['p95'] <= stats['max']
    # the paper's ordering holds over the spread, not only in one run
    assert report['summary']['ff_fb']['rmse_x']['p95'] < \
        report['summary']['fb']['rmse_x']['mean']


def test_the_same_study_gives_the_same_numbers(capsys):
    args = ('paper_infinity', '--runs', '6', '--model-spread', '0.03', '--initial-offset',
            '0.05', '--heading-offset', '0.1')
    first, second = montecarlo(capsys, *args), montecarlo(capsys, *args)
    assert first['runs'] == second['runs'] and first['summary'] == second['summary']


def test_each_variation_stays_within_its_distribution():
    scenario = load_scenario('paper_circle')
    start = scenario.initial_pose()
    runs = variants(scenario, 200, Variation(disturbance_spread=0.5, model_spread=0.1,
                                             initial_offset=0.2, heading_offset=0.3))
    assert runs[0] == scenario
    nominal = scenario.disturbances.events
    for run in runs[1:]:
        for event, base in zip(run.disturbances.events, nominal):
            if isinstance(event, VelocityDisturbance):
                for name in ('linear', 'angular'):
                    value, was = getattr(event, name), getattr(base, name)
                    assert abs(value - was) <= 0.5 * abs(was) + 1e-15
            elif isinstance(event, ModelUncertainty):
                assert abs(event.track_width_scale / base.track_width_scale - 1) <= 0.1
        offset = math.hypot(run.initial.x - start.x, run.initial.y - start.y)
        assert offset <= 0.2 and abs(run.initial.theta - start.theta) <= 0.3
    # a scenario without model uncertainty gets one from t = 0, nominal in run 0
    plain = variants(load_scenario('circle_undisturbed'), 3, Variation(model_spread=0.05))
    assert isinstance(plain[0].disturbances.events[-1], ModelUncertainty)
    assert plain[0].disturbances.events[-1].wheel_radius_scale == 1.0
    assert plain[1].disturbances.events[-1].wheel_radius_scale != 1.0


def test_a_bad_spread_is_one_line_and_status_2(capsys):
    assert main(['montecarlo', 'paper_circle', '--runs', '2', '--model-spread', '0.9',
                 '--no-plot']) == 2
    err = capsys.readouterr().err.strip()
    assert err == 'ddt: error: model_spread must be in [0, 0.5], got 0.9'


def test_the_text_report_and_the_box_plot(tmp_path, capsys):
    pytest.importorskip('matplotlib')    # make compat's Python 3.12 stack has no plotting
    plot = tmp_path / 'spread.png'
    assert main(['montecarlo', 'paper_circle', '--runs', '5', '--plot', str(plot)]) == 0
    out = capsys.readouterr().out
    assert '5 runs per law at once' in out and 'ff_fb  rmse_x' in out
    assert plot.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
