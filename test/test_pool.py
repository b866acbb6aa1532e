"""Sweeps on a pool: here, in local processes, on a Dask cluster; the same numbers each way."""

import json
from pathlib import Path

from diff_drive_tracking import cli
from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.core.laws import Law
from diff_drive_tracking.studies import pool as pools
from diff_drive_tracking.studies.montecarlo import run_montecarlo, Variation
from diff_drive_tracking.studies.pool import chunks, Pool, PoolError
from diff_drive_tracking.studies.tune import evaluate, space_for
import numpy as np
import pytest

SHIPPED = Path(__file__).resolve().parents[1] / 'config' / 'scenarios'
VARIED = Variation(disturbance_spread=0.3, model_spread=0.1, initial_offset=0.05)


@pytest.fixture(scope='module')
def cluster():
    """Return a local Dask cluster of 2 workers, open for the module's tests."""
    pytest.importorskip('distributed')
    with Pool(workers=2) as pool:
        yield pool


def short_circle():
    """Return the paper's circle cut to 4 s (the property holds at any length)."""
    from dataclasses import replace
    return replace(load_scenario('paper_circle'), duration=4.0)


@pytest.mark.parametrize('count, parts, sizes', [
    (10, 3, [4, 3, 3]), (2, 5, [1, 1]), (6, 1, [6]), (7, 7, [1] * 7)])
def test_the_jobs_are_split_in_order_into_nearly_equal_pieces(count, parts, sizes):
    items = list(range(count))
    pieces = chunks(items, parts)
    assert [len(p) for p in pieces] == sizes
    assert [i for p in pieces for i in p] == items


@pytest.mark.parametrize('settings, message', [
    ({'jobs': 2, 'workers': 2}, 'give one of --jobs, --workers and --scheduler'),
    ({'workers': 2, 'scheduler': 'tcp://h:8786'}, 'give one of'),
    ({'workers': 0}, '--workers must be at least 1, got 0'),
])
def test_a_pool_takes_one_place_to_run(settings, message):
    with pytest.raises(ValueError, match=message):
        Pool(**settings)


def test_a_scheduler_that_does_not_answer_is_a_clear_error(monkeypatch):
    pytest.importorskip('distributed')
    monkeypatch.setattr(pools, 'CONNECT_TIMEOUT', 1.0)
    with pytest.raises(PoolError, match='cannot start dask scheduler tcp://127.0.0.1:9: '):
        with Pool(scheduler='tcp://127.0.0.1:9'):
            pass


def test_without_dask_the_workers_say_how_to_get_it(monkeypatch):
    import builtins
    real = builtins.__import__

    def no_dask(name, *args, **kwargs):
        if name == 'distributed':
            raise ImportError(name)
        return real(name, *args, **kwargs)
    monkeypatch.setattr(builtins, '__import__', no_dask)
    with pytest.raises(PoolError, match='need dask.distributed, which is not installed'):
        with Pool(workers=2):
            pass


def test_a_monte_carlo_study_on_dask_is_the_single_process_study_to_the_bit(cluster):
    scenario = short_circle()
    here = run_montecarlo(scenario, 30, VARIED, [Law.FF_FB, Law.KANAYAMA])
    shares = []
    there = run_montecarlo(scenario, 30, VARIED, [Law.FF_FB, Law.KANAYAMA],
                           progress=shares.append, pool=cluster)
    for law in here.metrics:
        assert np.array_equal(here.metrics[law], there.metrics[law]), law
    assert here.rows() == there.rows()
    # four batches (two laws on two workers), each reported as it finished
    assert shares == [0.25, 0.5, 0.75, 1.0]


def test_a_tuning_grid_on_dask_scores_every_point_as_here(cluster):
    scenario = short_circle()
    space = space_for(Law.FF_FB)
    points = [space.point(a, b) for a in space.first[:3] for b in space.second[:1]]
    here = evaluate([scenario], space, points)
    there = evaluate([scenario], space, points, pool=cluster)
    assert [(c.cost, c.rmse_position, c.effort) for c in here] == \
        [(c.cost, c.rmse_position, c.effort) for c in there]


def test_local_processes_give_the_same_study_too():
    scenario = short_circle()
    here = run_montecarlo(scenario, 12, VARIED, [Law.FF_FB])
    with Pool(jobs=2) as pool:
        there = run_montecarlo(scenario, 12, VARIED, [Law.FF_FB], pool=pool)
    assert np.array_equal(here.metrics[Law.FF_FB], there.metrics[Law.FF_FB])


def test_ddt_montecarlo_with_workers_prints_the_json_of_one_process(capsys, tmp_path):
    pytest.importorskip('distributed')
    scenario = tmp_path / 'short.yaml'
    scenario.write_text(SHIPPED.joinpath('paper_circle.yaml').read_text()
                        .replace('duration: 30.0', 'duration: 3.0'))
    outputs = []
    for extra in ([], ['--workers', '2']):
        assert cli.main(['montecarlo', str(scenario), '--runs', '8', '--json', '--no-plot',
                         '--disturbance-spread', '0.2', *extra]) == 0
        outputs.append(json.loads(capsys.readouterr().out))
    for out in outputs:
        out.pop('wall_time')
    assert outputs[0] == outputs[1]


def test_ddt_refuses_two_places_to_run_by_name(capsys):
    assert cli.main(['tune', 'paper_circle', '--law', 'ff_fb', '--jobs', '2',
                     '--workers', '2']) != 0
    assert 'give one of --jobs, --workers and --scheduler' in capsys.readouterr().err


def test_the_benchmark_through_the_nodes_stays_on_this_machine(capsys):
    assert cli.main(['benchmark', '--suite', 'quick', '--nodes', '--workers', '2']) != 0
    assert '--nodes runs the nodes on this machine' in capsys.readouterr().err


def test_the_benchmark_on_dask_has_the_rows_of_one_process(cluster):
    from dataclasses import replace
    from diff_drive_tracking.studies.benchmark import load_suite, run_benchmark
    quick = load_suite('quick')      # its reversing line (18 s) under two laws: a job on a worker
    suite = replace(quick, scenarios=quick.scenarios[1:],
                    laws=(Law.FF_FB, Law.PURE_PURSUIT))
    here = run_benchmark(suite).rows()
    assert run_benchmark(suite, pool=cluster).rows() == here


def test_a_scheduler_without_workers_is_a_clear_error_not_a_wait(monkeypatch):
    distributed = pytest.importorskip('distributed')
    monkeypatch.setattr(pools, 'CONNECT_TIMEOUT', 1.0)
    with distributed.LocalCluster(n_workers=0, **pools.NO_DASHBOARD) as empty:
        with pytest.raises(PoolError, match='workers arrived'):
            with Pool(scheduler=empty.scheduler_address):
                pass
