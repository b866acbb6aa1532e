"""The ddt command line: simulate and table."""

import json
import math

from diff_drive_tracking.cli import main
import pytest


def test_simulate_json_prints_the_metrics(capsys):
    assert main(['simulate', 'paper_circle', '--law', 'fb', '--json']) == 0
    report = json.loads(capsys.readouterr().out)
    assert report['scenario'] == 'paper_circle' and report['law'] == 'fb'
    # the printed metrics are the offline run's own, every one of them, to the bit
    from diff_drive_tracking.boundary.scenario_file import load_scenario
    from diff_drive_tracking.core.laws import Law
    from diff_drive_tracking.core.simulation import simulate
    expected = simulate(load_scenario('paper_circle').with_law(Law.FB)).metrics.as_dict()
    for key in ('rmse_x', 'rmse_y', 'rmse_position', 'max_position_error', 'rmse_heading',
                'rmse_along_track', 'rmse_cross_track'):
        assert report[key] == expected[key], key
    assert report['rmse_x'] > 0.0 and report['rmse_y'] > 0.0


def test_simulate_text_names_the_law_and_rmse(capsys):
    assert main(['simulate', 'paper_infinity']) == 0
    out = capsys.readouterr().out
    assert 'law ff_fb' in out and 'rmse x / y' in out


def test_table_has_six_rows_with_paper_values(capsys):
    assert main(['table']) == 0
    lines = capsys.readouterr().out.splitlines()
    rows = [line for line in lines if line.startswith('paper_')]
    assert len(rows) == 6
    assert rows[0].split()[:2] == ['paper_circle', 'FF']
    assert rows[0].split()[-2:] == ['0.0350', '0.0691']


def test_table_json_matches_simulate_json(capsys):
    assert main(['table', '--json']) == 0
    rows = json.loads(capsys.readouterr().out)
    assert main(['simulate', 'paper_infinity', '--law', 'ff', '--json']) == 0
    single = json.loads(capsys.readouterr().out)
    row = next(r for r in rows if r['scenario'] == 'paper_infinity' and r['law'] == 'ff')
    assert row == single


def test_unknown_law_is_an_argparse_error(capsys):
    with pytest.raises(SystemExit) as caught:
        main(['simulate', 'paper_circle', '--law', 'pid'])
    assert caught.value.code == 2
    assert "invalid choice: 'pid'" in capsys.readouterr().err


SHORT = """\
name: short
trajectory: {type: figure_eight, amplitude_x: 1.0, amplitude_y: 0.5, period: 30.0}
duration: 3.0
control_rate: 50.0
physics_rate: 200.0
disturbances:
  - {type: velocity, start: 1.0, duration: 0.5, angular: 0.1}
noise: {position_std: 0.001}
seed: 2
"""


@pytest.mark.ros
def test_nodes_json_reports_the_node_run_beside_the_offline_one(tmp_path, capsys):
    path = tmp_path / 'short.yaml'
    path.write_text(SHORT)
    assert main(['nodes', str(path), '--law', 'fb', '--json']) == 0
    report = json.loads(capsys.readouterr().out)
    assert report['mode'] == 'lockstep' and report['law'] == 'fb'
    assert report['nodes']['samples'] == report['offline']['samples'] == 151
    for axis in ('rmse_x', 'rmse_y'):
        ours, theirs = report['nodes'][axis], report['offline'][axis]
        assert abs(ours - theirs) <= 1e-9     # lockstep: the same arithmetic (1e-14)


def test_from_rest_copy_differs_only_in_the_initial_speed(tmp_path):
    from diff_drive_tracking.boundary.scenario_file import load_scenario, write_from_rest
    copy = write_from_rest('paper_circle', tmp_path)
    original, rest = load_scenario('paper_circle'), load_scenario(copy)
    assert rest.initial_speed() == 0.0 and original.initial_speed() > 0.1
    assert rest.trajectory == original.trajectory
    assert rest.disturbances == original.disturbances


@pytest.mark.ros
def test_the_relay_floor_runs_the_base_and_the_relay_alone(tmp_path):
    """The answers' floor: no controller (nor its reference) answers beside the relay."""
    from diff_drive_tracking.studies.bench import _start_answering, stop_processes
    for answerer, logs in (('relay', ['relay.log', 'simulator.log']),
                           ('controller', ['controller.log', 'simulator.log',
                                           'trajectory_publisher.log'])):
        directory = tmp_path / answerer
        directory.mkdir()
        started = _start_answering(answerer, 50.0, 1.0, directory)
        try:
            assert sorted(p.name for p in directory.glob('*.log')) == logs
            assert len(started) == len(logs)
        finally:
            stop_processes(started)


@pytest.mark.ros
def test_bench_quick_prints_every_figure_beside_its_floor(capsys):
    """A smoke test of `ddt bench` (its figures are measured, never asserted)."""
    assert main(['bench', '--quick', '--repeats', '1', '--json']) == 0
    report = json.loads(capsys.readouterr().out)
    names = [figure['what'] for figure in report['figures']]
    assert len(names) == 19 and report['cpus'] >= 1
    assert 'batch runner, paper_circle, 50 runs' in names
    assert 'offline runner, burger_circle on MuJoCo, 3 s at 1000 Hz' in names
    assert 'odometry answered across processes, 1000 Hz' in names
    assert 'answer latency, p99, 1000 Hz' in names
    across = report['figures'][names.index('lockstep across processes, paper_circle at 50 Hz')]
    assert across['min'] > 0.0     # the three processes ran the scenario to its end
    fast = report['figures'][names.index('lockstep across processes, paper_circle at 100 Hz')]
    assert fast['floor'] == 'ping-pong across processes' and fast['floor_median'] > 0.0
    relayed = report['figures'][names.index('lockstep across processes, 100 Hz, topology floor')]
    assert relayed['floor'] == 'its messages relayed' and relayed['floor_median'] > 0.0
    core = report['figures'][names.index('Tracker.step, real-base defaults (paper_circle)')]
    assert core['floor'] == "the paper's law alone"
    topics = report['figures'][names.index('node cycle (CPU), real-base defaults, topics floor')]
    assert topics['floor'] == 'its topics relayed' and topics['floor_median'] > 0.0
    assert any(name.startswith('lockstep at 100 Hz') and name.endswith('recorded')
               for name in names)
    for figure in report['figures']:
        # every figure is a rate, a share, a ratio or a time that the bench measured
        assert math.isfinite(figure['median']) and figure['median'] > 0.0, figure
        if figure['floor_median'] is not None:
            assert figure['ratio'] == pytest.approx(figure['median'] / figure['floor_median'])
