"""The paper's experiment: six recorded runs through the nodes, analysed from their bags."""

import json
from pathlib import Path
import signal
import subprocess
import sys

from diff_drive_tracking import cli
from diff_drive_tracking.bags import bag
from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.core.laws import Law
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.studies.experiment import (_clear_previous_run, EXPERIMENT_RUNS,
                                                    run_experiment, run_name)
from diff_drive_tracking.studies.harness import run_in_process
from diff_drive_tracking.studies.table import PAPER_SCENARIOS
import matplotlib.image
import pytest

pytestmark = pytest.mark.ros
SAME = 1e-9   # [m] bag against live, lockstep against offline: the same arithmetic (1e-14)


@pytest.fixture(scope='module')
def experiment(tmp_path_factory):
    lines = []
    result = run_experiment(tmp_path_factory.mktemp('experiment'), progress=lines.append,
                            jobs=2)
    return result, lines


def test_the_table_from_the_bags_matches_the_offline_runner(experiment):
    result, _ = experiment
    assert set(result.bags) == set(EXPERIMENT_RUNS)
    for (name, law), run in result.bags.items():
        offline = simulate(load_scenario(name).with_law(law)).metrics
        for axis in ('rmse_x', 'rmse_y'):
            ours, theirs = getattr(run.metrics, axis), getattr(offline, axis)
            assert abs(ours - theirs) <= SAME, f'{name} {law.value} {axis}: bag {ours}, ' \
                f'offline {theirs}'
    for name in PAPER_SCENARIOS:
        for axis in ('rmse_x', 'rmse_y'):
            ff, fb, ff_fb = (getattr(result.bags[(name, law)].metrics, axis)
                             for law in (Law.FF, Law.FB, Law.FF_FB))
            assert ff_fb < fb < ff, f'{name} {axis}: the paper ordering FF+FB < FB < FF'


def test_a_recorded_run_is_measured_from_its_bag_which_holds_what_a_listener_heard(
        experiment):
    """The bag loses nothing: a collector node on an unrecorded run hears the same run."""
    result, _ = experiment
    for key, live in result.live.items():
        assert live.metrics == result.bags[key].metrics and live.analysis is not None
    assert result.missing_messages() == 0
    key = ('paper_circle', Law.FF_FB)
    heard = run_in_process(key[0], law=key[1], events_executor=True)
    assert heard.analysis is None and heard.bag is None
    analysed = result.bags[key].metrics
    for field, value in heard.metrics.as_dict().items():
        assert getattr(analysed, field) == pytest.approx(value, abs=SAME), (key, field)


def test_each_bag_holds_every_step_of_its_run(experiment):
    result, _ = experiment
    for key, live in result.live.items():
        scenario = load_scenario(key[0])
        steps = int(round(scenario.duration * scenario.control_rate)) + 1
        counts = result.bags[key].counts
        assert live.steps == steps
        for topic in ('/ground_truth', '/odom', '/reference/odom', '/reference/accel',
                      '/cmd_vel', '/tracking_error', '/clock'):
            assert counts[topic] == steps, (key, topic, counts)
        assert counts['/reference/path'] == 1
        assert counts == live.bag_counts
        info = bag.bag_info(result.output / run_name(*key))
        assert info.custom_data['scenario'] == key[0] and info.custom_data['law'] == key[1].value


def test_the_figures_are_written_for_both_scenarios(experiment):
    result, lines = experiment
    names = sorted(p.name for p in result.figures)
    assert names == sorted(f'{s}_{kind}.png' for s in PAPER_SCENARIOS
                           for kind in ('trajectory', 'error', 'velocity'))
    for path in result.figures:
        height, width, _ = matplotlib.image.imread(path).shape
        assert width >= 600 and height >= 500
    assert len(lines) == len(EXPERIMENT_RUNS) + 1 and lines[0].startswith('[1/6] paper_circle')


def test_ddt_analyze_reads_the_bags_into_the_same_table(experiment, capsys):
    result, _ = experiment
    paths = [str(result.output / run_name(*key)) for key in EXPERIMENT_RUNS]
    assert cli.main(['analyze', *paths, '--json']) == 0
    rows = json.loads(capsys.readouterr().out)
    for row, key in zip(rows, EXPERIMENT_RUNS):
        assert (row['scenario'], row['law']) == (key[0], key[1].value)
        assert row['rmse_x'] == result.bags[key].metrics.rmse_x
        assert row['pose_source'] == 'ground_truth' and row['refused'] == 0
    assert cli.main(['analyze', *paths]) == 0
    table = capsys.readouterr().out
    assert table.startswith('Table 1') and table.count('paper_') == 6
    assert cli.main(['analyze', paths[0]]) == 0
    assert 'rmse x / y' in capsys.readouterr().out


def test_an_earlier_experiment_is_replaced_but_nothing_else(experiment, tmp_path):
    result, _ = experiment
    ours = result.output / run_name('paper_circle', Law.FF)
    _clear_previous_run(tmp_path / 'absent')   # nothing there: nothing to do
    foreign = tmp_path / 'paper_circle_ff'
    foreign.mkdir()
    (foreign / 'notes.txt').write_text('mine')
    with pytest.raises(bag.BagError, match='not a bag of an earlier experiment'):
        _clear_previous_run(foreign)
    assert (foreign / 'notes.txt').exists()
    unclosed = tmp_path / 'unclosed'
    unclosed.mkdir()
    (unclosed / 'unclosed.mcap').write_bytes((ours / f'{ours.name}.mcap').read_bytes()[:5000])
    _clear_previous_run(unclosed)
    assert not unclosed.exists()


def test_one_run_in_this_process_gives_what_the_worker_processes_gave(experiment, tmp_path):
    """Lockstep is deterministic: worker process or not, EventsExecutor or not."""
    result, _ = experiment
    key = ('paper_infinity', Law.FB)
    alone = run_experiment(tmp_path, progress=lambda line: None, jobs=1, runs=[key])
    assert alone.bags[key].metrics == result.bags[key].metrics
    assert alone.bags[key].counts == result.bags[key].counts
    # the SingleThreadedExecutor (the experiment's workers run the EventsExecutor), no recorder
    single = run_in_process(key[0], law=key[1], events_executor=False)
    assert single.metrics == result.bags[key].metrics


@pytest.mark.slow
def test_ctrl_c_stops_the_experiment_with_every_bag_closed(tmp_path):
    """SIGINT in the middle: exit status 130, one line, and no bag left without its index."""
    process = subprocess.Popen([str(Path(sys.executable).parent / 'ddt'), 'experiment',
                                '--output', str(tmp_path), '--jobs', '2'],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = process.stderr.readline()   # the first finished run; the others are under way
    assert first.startswith('[1/6]'), first
    process.send_signal(signal.SIGINT)
    try:
        _, err = process.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        process.kill()
        raise
    assert process.returncode == 130
    assert err.strip().splitlines()[-1] == \
        f'ddt: error: interrupted; the bags recorded so far are closed in {tmp_path}'
    assert 'Traceback' not in err
    bags = [p for p in tmp_path.iterdir() if p.name != 'figures']
    assert bags and all((p / 'metadata.yaml').is_file() for p in bags), \
        [sorted(q.name for q in p.iterdir()) for p in bags]
