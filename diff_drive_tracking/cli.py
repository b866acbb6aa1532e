"""
ddt: run diff_drive_tracking experiments from the command line.

  ddt simulate SCENARIO [--law ff|fb|ff_fb] [--json]   one offline run and its metrics
  ddt table [--json]                                   the paper's Table 1, offline
  ddt calibrate SCENARIO [--top N]                     FF-only disturbance calibration
  ddt montecarlo SCENARIO --runs N [--law L ...] [--disturbance-spread D] [--json] ...
                                                       the RMSE spread over N varied runs
  ddt benchmark [--suite NAME] [--json] [--plots DIR] [--nodes]
                                                       every law on a suite of scenarios
  ddt tune [SCENARIO ...] [--family N] --law L [--space S] [--optimizer tpe] [--json]
                                                       gains that minimize RMSE + effort
  ddt nodes SCENARIO [--law L] [--real-time] [--json]  the same run through the ROS nodes
  ddt experiment [--output DIR] [--jobs N]             the paper's six runs through the
                                                       nodes, recorded, analysed, plotted
  ddt fleet SCENARIO [SCENARIO ...] [--record DIR] [--json]
                                                       one robot per scenario, namespaced
                                                       robot1.., lockstep under one clock
  ddt record [-o BAG] [--topics T ...] [--scenario S] [--law L] [--ros-args ...]
                                                       record a run to a rosbag2 MCAP bag
  ddt analyze BAG [BAG ...] [--json] [--plots DIR] [--tum DIR]
                                                       metrics, figures, TUM files (evo)
  ddt identify BAG [--write FILE] [--plots DIR] [--json]
                                                       the base's dead time, lag and gain
  ddt recover BAG [--output NEW]                       rebuild a bag whose recorder was killed
  ddt replay BAG [--rate F] [--clock] [--topics T ...] republish a bag with its timing
  ddt bench [--repeats N] [--quick] [--json]           performance figures beside floors
  ddt bench --soak SECONDS [--output DIR] [--json]     the four nodes for a long run

A SCENARIO is a YAML file or the name of one in config/scenarios (e.g. paper_circle).
All distances are in metres, angles in radians, times in seconds.
"""

import argparse
import contextlib
import json
import math
import os
from pathlib import Path
import sys
import tempfile
from typing import Dict, List, Optional

from .boundary.scenario_file import load_scenario
from .core.laws import Law, PAPER_LAWS
from .core.metrics import STEADY_FROM, tracking_metrics, TrackingMetrics
from .core.scenario import ScenarioError
from .core.simulation import simulate
from .studies.calibration import calibrate, format_calibration
from .studies.family import HELD_OUT_SEED, TRAINING_SEED
from .studies.table import format_table, PAPER_SCENARIOS, PAPER_TABLE_1


class CommandError(Exception):
    """A command that cannot go on; its message is printed as one line."""

    def __init__(self, message: str, status: int = 2):
        super().__init__(message)
        self.status = status   # the exit status: 2 for bad input, 1 for a run that failed,
        # 130 when interrupted


def confine_to_this_machine() -> None:
    """
    Keep the in-process runs' discovery on this machine.

    Their simulator publishes /clock and odom, their controller cmd_vel: on a shared
    network such a run must not reach a real robot on the same ROS domain.
    """
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


def format_metrics(title: str, m: TrackingMetrics) -> str:
    """Return the metrics of one run as a few lines under ``title``."""
    return '\n'.join([
        f'{title}, {m.samples} samples over {m.t_start:.2f}..{m.t_end:.2f} s',
        f'  rmse x / y        {m.rmse_x:.4f} / {m.rmse_y:.4f} m   (eq. 17)',
        f'  rmse position     {m.rmse_position:.4f} m,  max {m.max_position_error:.4f} m',
        f'  rmse along/cross  {m.rmse_along_track:.4f} / {m.rmse_cross_track:.4f} m',
        f'  rmse heading      {m.rmse_heading:.4f} rad',
    ])


def diverged(metrics: TrackingMetrics) -> None:
    """Refuse a run whose errors are not finite: it is no measurement (CommandError)."""
    values = metrics.as_dict()
    bad = [name for name, value in values.items()
           if isinstance(value, float) and not math.isfinite(value)]
    if bad:
        raise CommandError(f'the run diverged ({bad[0]} is {values[bad[0]]}): the '
                           'scenario asks more than the controller and base can follow')


def positive_integer(text: str) -> int:
    """Return ``text`` as an integer >= 1 (argparse type)."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f'must be an integer >= 1, got {text!r}')
    return value


def positive_float(text: str) -> float:
    """Return ``text`` as a finite number > 0 (argparse type)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f'must be a number > 0, got {text!r}')
    return value


def non_negative_integer(text: str) -> int:
    """Return ``text`` as an integer >= 0 (argparse type)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f'must be an integer >= 0, got {text!r}')
    return value


def run_simulate(scenario_name: str, *, law: Optional[str], as_json: bool) -> str:
    """Run one scenario offline; return the report text."""
    scenario = load_scenario(scenario_name)
    if law is not None:
        scenario = scenario.with_law(Law(law))
    result = simulate(scenario)
    diverged(result.metrics)
    if as_json:
        return json.dumps({'scenario': scenario.name, 'law': result.law.value,
                           **result.metrics.as_dict()})
    return format_metrics(f'scenario {scenario.name}, law {result.law.value}', result.metrics)


def run_table(*, as_json: bool) -> str:
    """Run FF, FB and FF+FB on both paper scenarios offline; return Table 1."""
    results = {}
    for name in PAPER_SCENARIOS:
        scenario = load_scenario(name)
        for law in PAPER_LAWS:
            results[(name, law)] = simulate(scenario.with_law(law)).metrics
    if as_json:
        rows = [{'scenario': name, 'law': law.value, **metrics.as_dict()}
                for (name, law), metrics in results.items()]
        return json.dumps(rows, indent=2)
    return format_table(results)


def run_calibrate(scenario_name: str, *, top: int) -> str:
    """Search disturbance magnitudes so FF matches the paper's FF row; return the best."""
    scenario = load_scenario(scenario_name)
    target = PAPER_TABLE_1.get((scenario.name, Law.FF))
    if target is None:
        msg = (f'scenario {scenario.name!r}: calibration needs a paper scenario '
               f'({", ".join(PAPER_SCENARIOS)})')
        raise ScenarioError(msg)
    return format_calibration(scenario.name, target, calibrate(scenario, target)[:top])


def progress_bar(stream=None):
    """Return a callback drawing a progress bar on ``stream`` (stderr), None off a terminal."""
    stream = stream or sys.stderr
    if not stream.isatty():
        return None
    width = 40

    def draw(done: float) -> None:
        filled = int(round(width * done))
        stream.write(f'\r[{"#" * filled}{"." * (width - filled)}] {100.0 * done:5.1f} %')
        if done >= 1.0:
            stream.write('\n')
        stream.flush()
    return draw


def run_montecarlo_command(args) -> str:
    """Run a Monte Carlo study of one scenario; return the summary (text or JSON)."""
    from .studies.montecarlo import format_study, METRICS, run_montecarlo, Variation
    from .core.laws import LAW_LABELS
    scenario = load_scenario(args.scenario)
    laws = [Law(name) for name in args.law] if args.law else [scenario.controller.law]
    try:
        variation = Variation(vary_seed=not args.fixed_seed,
                              disturbance_spread=args.disturbance_spread,
                              model_spread=args.model_spread,
                              initial_offset=args.initial_offset,
                              heading_offset=args.heading_offset)
    except ValueError as error:
        raise CommandError(str(error))
    with sweep_pool(args) as pool:
        study = run_montecarlo(scenario, args.runs, variation, laws, progress_bar(), pool)
    plot = None
    if not args.no_plot:
        from .studies.plots import write_spread_figure
        plot = args.plot or os.path.join('bags', 'montecarlo', f'{scenario.name}.png')
        columns = {name: {LAW_LABELS[law]: values[:, i] for law, values in
                          study.metrics.items()} for i, name in enumerate(METRICS[:2])}
        write_spread_figure(plot, f'{scenario.name}: {args.runs} runs', columns)
    summary = study.summary()
    if args.json:
        return json.dumps({'scenario': scenario.name, 'variation': study.describe(),
                           'wall_time': study.wall_time, 'vectorized': study.vectorized,
                           'plot': plot, 'runs': study.rows(), 'summary': summary})
    return format_study(study, scenario.name, args.runs, plot)


def run_benchmark_command(args) -> str:
    """Run the tracking benchmark; return its table (or JSON rows)."""
    import tempfile
    from .core.laws import LAW_LABELS
    from .studies.benchmark import (BenchmarkError, format_benchmark, load_suite, ROW_KEYS,
                                    run_benchmark)
    try:
        suite = load_suite(args.suite, args.file)
    except BenchmarkError as error:
        raise CommandError(str(error))
    if args.nodes:
        if args.workers is not None or args.scheduler is not None:
            raise CommandError('--nodes runs the nodes on this machine; --workers and '
                               '--scheduler spread the offline runs')
        confine_to_this_machine()
    with tempfile.TemporaryDirectory() as directory, sweep_pool(args) as pool:
        try:
            result = run_benchmark(suite, nodes=args.nodes, directory=Path(directory),
                                   progress=None if args.json else progress_lines(),
                                   pool=pool)
        except TimeoutError as error:     # --nodes: a run that stalled or did not end
            raise CommandError(str(error), status=1)
    rows = result.rows()
    if args.plots:
        from .studies.plots import write_overlay_figure
        for name, by_law in result.runs.items():
            write_overlay_figure(
                Path(args.plots) / f'benchmark_{name}.png', f'{name}: every law',
                result.references[name],
                {LAW_LABELS[law]: (run.x, run.y, run.t, run.error)
                 for law, run in by_law.items()})
    if args.json:
        return json.dumps([{key: r[key] for key in ROW_KEYS} for r in rows], indent=2)
    return format_benchmark(result, rows_shown=MAX_ROWS_SHOWN if not args.rows else None,
                            plots=args.plots)


@contextlib.contextmanager
def sweep_pool(args):
    """Open the pool a sweep runs on: --jobs, --workers or --scheduler (else this process)."""
    from .studies.pool import Pool, PoolError
    try:
        pool = Pool(jobs=getattr(args, 'jobs', 1), workers=args.workers,
                    scheduler=args.scheduler)
    except ValueError as error:
        raise CommandError(str(error))
    try:
        with pool:
            yield pool if pool.elsewhere else None
    except PoolError as error:
        raise CommandError(str(error))


def add_pool_arguments(parser) -> None:
    """Add --workers and --scheduler: the same numbers to the bit wherever the runs go."""
    parser.add_argument('--workers', type=positive_integer, metavar='N',
                        help='run the batches on a local Dask cluster of N worker processes '
                        '(needs dask.distributed)')
    parser.add_argument('--scheduler', metavar='ADDRESS',
                        help='run the batches on the workers of a running Dask scheduler, '
                        'e.g. tcp://10.0.0.5:8786 (docs/sweeps.md)')


def progress_lines():
    """Return a callback printing each finished step on stderr, None off a terminal."""
    if not sys.stderr.isatty():
        return None

    def say(text: str) -> None:
        print(f'  {text}', file=sys.stderr, flush=True)
    return say


def run_tune_command(args) -> str:
    """Search the gains of one law over scenarios; return the table and the YAML snippet."""
    from .studies.family import family
    from .studies.tune import format_tuning, held_out_costs, optimize, parameter_snippet, tune
    scenarios = [load_scenario(name) for name in args.scenarios]
    if args.family:
        scenarios += family(args.family, args.family_seed)
    if not scenarios:
        raise CommandError('give scenarios to tune on, or --family COUNT')
    law = Law(args.law)
    if not args.effort_weight >= 0.0:
        raise CommandError(f'--effort-weight must be >= 0 s^2, got {args.effort_weight}')
    with sweep_pool(args) as pool:
        try:
            if args.optimizer == 'tpe':
                tuning = optimize(scenarios, law, args.space, trials=args.trials,
                                  effort_weight=args.effort_weight, pool=pool)
            else:
                tuning = tune(scenarios, law, args.space, effort_weight=args.effort_weight,
                              pool=pool)
        except ValueError as error:
            raise CommandError(str(error))
        held_out = None
        if args.held_out:
            best, own = held_out_costs(tuning, family(args.held_out, args.held_out_seed),
                                       effort_weight=args.effort_weight, pool=pool)
            held_out = {'scenarios': args.held_out, 'seed': args.held_out_seed,
                        'best': best.as_dict(tuning.space),
                        'baseline': own.as_dict(tuning.space)}
    space = tuning.space
    command = ' '.join(['ddt tune', *args.scenarios, '--law', law.value, '--space',
                        space.name] +
                       ([f'--family {args.family}', f'--family-seed {args.family_seed}']
                        if args.family else []) +
                       ([f'--optimizer tpe --trials {args.trials}']
                        if args.optimizer == 'tpe' else []))
    if args.json:
        return json.dumps({'law': law.value, 'space': space.name,
                           'scenarios': [s.name for s in scenarios],
                           'effort_weight': args.effort_weight,
                           'optimizer': args.optimizer,
                           'best': tuning.best.as_dict(space),
                           'baseline': tuning.baseline.as_dict(space),
                           'held_out': held_out,
                           'candidates': [c.as_dict(space) for c in tuning.candidates],
                           'snippet': parameter_snippet(tuning, command)}, indent=2)
    return format_tuning(tuning, scenarios, effort_weight=args.effort_weight, top=args.top,
                         held_out=held_out, command=command)


MAX_ROWS_SHOWN = 20  # a benchmark suite larger than this prints its summary only


def run_nodes(scenario_name: str, *, law: Optional[str], real_time: bool,
              as_json: bool, record: Optional[str] = None) -> str:
    """Run a scenario through the three nodes in this process; compare with offline."""
    import tempfile
    from .studies.harness import format_comparison, run_in_process, RunInterrupted
    from .boundary.scenario_file import write_from_rest
    from .nodes.node_main import stop_on_signals
    confine_to_this_machine()
    with tempfile.TemporaryDirectory() as directory:
        path = write_from_rest(scenario_name, directory) if real_time else scenario_name
        scenario = load_scenario(path)
        chosen = Law(law) if law is not None else scenario.controller.law
        stop = stop_on_signals()
        try:
            node = run_in_process(path, law=chosen, lockstep=not real_time,
                                  timeout=10.0 * scenario.duration + 60.0, bag_path=record,
                                  should_stop=stop.is_set)
        except TimeoutError as error:     # and RunStalled: no progress, or a node gave up
            raise CommandError(str(error), status=1)
        except RunInterrupted:
            closed = f'; the bag so far is closed in {record}' if record else ''
            raise CommandError(f'interrupted{closed}', status=130)
        result = simulate(scenario.with_law(chosen))
    diverged(result.metrics)
    offline, log = result.metrics, result.log
    # the steady state: after the transient, or the second half of a short run
    steady_from = min(STEADY_FROM, 0.5 * scenario.duration)
    node_steady = node.record.metrics(steady_from)
    offline_steady = tracking_metrics(log.t, log.x, log.y, log.theta, log.x_ref, log.y_ref,
                                      log.theta_ref, window_start=steady_from)
    mode = 'real time' if real_time else 'lockstep'
    if as_json:
        return json.dumps({'scenario': scenario.name, 'law': chosen.value, 'mode': mode,
                           'wall_time': node.wall_time, 'nodes': node.metrics.as_dict(),
                           'offline': offline.as_dict(), 'steady_from': steady_from,
                           'nodes_steady': node_steady.as_dict(),
                           'offline_steady': offline_steady.as_dict()})
    return format_comparison(f'scenario {scenario.name}, law {chosen.value}, {mode}'
                             + (' (robot starting from rest)' if real_time else ''), node,
                             offline, node_steady, offline_steady, steady_from)


def run_fleet_command(scenarios: List[str], *, record: Optional[str], as_json: bool) -> str:
    """Run one robot per scenario in one graph (namespaces robot1, robot2, ...)."""
    from .bags.bag import BagError
    from .studies.fleet import format_fleet, run_fleet
    confine_to_this_machine()
    durations = [load_scenario(name).duration for name in scenarios]
    try:
        fleet = run_fleet(scenarios, bag_directory=record,
                          timeout=10.0 * len(scenarios) * max(durations) + 60.0)
    except (BagError, TimeoutError) as error:
        raise CommandError(str(error))
    rows = [{'robot': namespace, 'scenario': run.scenario.name,
             'law': run.scenario.controller.law.value, 'steps': run.steps,
             'rmse_x': run.metrics.rmse_x, 'rmse_y': run.metrics.rmse_y,
             'bag': str(run.bag) if run.bag else None}
            for namespace, run in zip(fleet.namespaces, fleet.runs)]
    if as_json:
        return json.dumps({'wall_time': fleet.wall_time, 'robots': rows}, indent=2)
    return format_fleet(rows, fleet.wall_time)


def run_ablate(scenarios: List[str], *, nodes: bool, as_json: bool) -> str:
    """Run each realistic scenario with each real-base feature off in turn."""
    from .studies.ablation import ablate, default_scenarios, format_rows
    if nodes:
        confine_to_this_machine()
    rows = ablate(scenarios or default_scenarios(), nodes=nodes)
    if as_json:
        return json.dumps([{'scenario': r.scenario, 'controller': r.variant, 'mode': r.mode,
                            'rmse_x': r.overall.rmse_x, 'rmse_y': r.overall.rmse_y,
                            'steady_rmse_x': r.steady.rmse_x,
                            'steady_rmse_y': r.steady.rmse_y,
                            'rmse_heading': r.overall.rmse_heading} for r in rows], indent=2)
    return format_rows(rows)


def run_experiment_command(output: str, *, jobs: int) -> str:
    """Run the paper's experiment through the nodes; return Table 1 from the bags."""
    from concurrent.futures.process import BrokenProcessPool
    from .bags.bag import BagError
    from .studies.experiment import run_experiment
    from .studies.harness import RunInterrupted
    from .nodes.node_main import stop_on_signals
    confine_to_this_machine()
    stop = stop_on_signals()
    try:
        experiment = run_experiment(output, progress=lambda line: print(line, file=sys.stderr),
                                    should_stop=stop.is_set, jobs=jobs)
    except (RunInterrupted, BrokenProcessPool) as error:
        if isinstance(error, BrokenProcessPool) and not stop.is_set():
            raise CommandError(f'a worker process of the experiment died: {error}')
        raise CommandError(f'interrupted; the bags recorded so far are closed in {output}',
                           status=130)
    except (BagError, TimeoutError) as error:
        raise CommandError(str(error))
    results = {key: run.metrics for key, run in experiment.bags.items()}
    return format_table(results) + '\n'.join([
        f'Six lockstep runs through the nodes in {experiment.wall_time:.1f} s; metrics from '
        'the recorded bags,',
        ('every step of every run in its bag' if not experiment.missing_messages() else
         f'WARNING: {experiment.missing_messages()} step messages missing from the bags') +
        f'. Bags and figures in {experiment.output}/.',
    ])


def run_identify(bag_path: str, *, write: Optional[str], plots: Optional[str],
                 as_json: bool, namespace: str, window: float) -> str:
    """Identify the base of a recorded run; return the table (or JSON)."""
    from .bags.bag import BagError
    from .bags.identification import (as_json as identification_json,
                                      format_identification, identify_bag, write_overrides)
    from .core.identification import IdentificationError
    try:
        run = identify_bag(bag_path, namespace=namespace, window=window)
    except BagError as error:
        raise CommandError(str(error))
    lines = []
    if write:
        try:
            lines.append(f'controller parameters -> {write_overrides(run, write)}')
        except IdentificationError as error:
            raise CommandError(f'--write {write!r}: {error}')
        except OSError as error:
            raise CommandError(f'--write {write!r}: cannot be written: '
                               f'{error.strerror or error}') from None
    if plots:
        from .bags.figures import write_identification_figure
        try:
            lines.append(f'figure -> {write_identification_figure(run, plots)}')
        except OSError as error:
            raise CommandError(f'--plots {plots!r}: cannot write the figure: '
                               f'{error.strerror or error}') from None
    if as_json:
        return json.dumps(identification_json(run), indent=2)
    return '\n'.join([format_identification(run)] + lines)


def _write_tum(runs, directory: str) -> List[str]:
    """Write each run's reference and driven trajectory as TUM files; say where."""
    from .bags.tum import write_tum
    names: Dict[str, int] = {}
    lines = []
    for run in runs:
        name = run.path.name
        names[name] = names.get(name, 0) + 1
        if names[name] > 1:
            name = f'{name}_{names[name]}'      # two bags of one name from two directories
        try:
            reference, actual = write_tum(run, directory, name)
        except OSError as error:
            raise CommandError(f'--tum {directory!r}: cannot write the TUM files: '
                               f'{error.strerror or error}') from None
        lines.append(f'TUM ({run.record.source}) -> {reference} {actual}  '
                     f'(evo_ape tum {reference} {actual})')
    return lines


def run_analyze(bags: List[str], *, as_json: bool, plots: Optional[str],
                tum: Optional[str] = None) -> str:
    """Analyse bags; return one run's metrics, or the comparison table of several."""
    from .bags.analysis import analyze_bag, format_runs
    from .bags.bag import BagError
    try:
        runs = [analyze_bag(path) for path in bags]
    except BagError as error:
        raise CommandError(str(error))
    lines = []
    if plots:
        from .bags.figures import write_figures
        try:
            written = write_figures(runs, plots)
        except OSError as error:
            raise CommandError(f'--plots {plots!r}: cannot write the figures: '
                               f'{error.strerror or error}') from None
        lines.append(f'{len(written)} figures -> {plots}')
    if tum:
        lines.extend(_write_tum(runs, tum))
    if as_json:
        return json.dumps([{'bag': str(run.path), 'scenario': run.scenario,
                            'law': run.law.value if run.law else None,
                            'pose_source': run.record.source, 'refused': run.record.refused,
                            'counts': run.counts, 'lost_messages': run.lost_messages,
                            'actuators': run.record.actuators(),
                            **run.metrics.as_dict()} for run in runs],
                          indent=2)
    if len(runs) == 1:
        run = runs[0]
        lines.insert(0, format_metrics(
            f'bag {run.path} ({run.label}, actual pose from {run.record.source})',
            run.metrics))
    elif all((run.scenario, run.law) in PAPER_TABLE_1 for run in runs):
        lines.insert(0, format_table({(run.scenario, run.law): run.metrics
                                      for run in runs}).rstrip('\n'))
    else:
        lines.insert(0, format_runs(runs))
    for run in runs:
        actuators = run.record.actuators()
        if actuators is not None and actuators[0] != actuators[1]:    # identified
            (d0, t0), (d1, t1) = actuators
            who = f'bag {run.path}: ' if len(runs) > 1 else ''
            lines.append(f'{who}dead time and lag the controller used: {1e3 * d0:.1f} and '
                         f'{1e3 * t0:.1f} ms at the first tracked cycle, {1e3 * d1:.1f} and '
                         f'{1e3 * t1:.1f} ms at the last')
    refused = sum(run.record.refused for run in runs)
    if refused:
        lines.append(f'{refused} messages held NaN or Inf and were left out')
    unnamed = sum(run.record.unnamed_wheels for run in runs)
    if unnamed:
        lines.append(f'{unnamed} joint_states messages named no left and right wheel '
                     '(left out of the wheel figure)')
    lines.extend(f'bag {run.path}: the recorder lost {run.lost_messages} (the metrics are '
                 'of what it received)' for run in runs if run.lost_messages)
    return '\n'.join(lines)


def run_recover(bag_path: str, *, output: Optional[str]) -> str:
    """Rebuild a bag whose recorder was killed; return what was recovered."""
    from .bags.bag import BagError, recover_bag
    try:
        recovery = recover_bag(bag_path, output)
    except BagError as error:
        raise CommandError(str(error))
    return recovery.describe()


def run_record(args: argparse.Namespace) -> int:
    """Record until SIGINT or SIGTERM (the recorder node, configured from the flags)."""
    from .nodes.node_main import run
    from .nodes.parameters import overrides
    from .nodes.recorder import record, Recorder
    values = {'output': args.output, 'topics': args.topics, 'scenario': args.scenario,
              'law': args.law, 'subscribe_last': args.subscribe_last,
              'use_sim_time': True if args.sim_time else None}
    return run('ddt record', lambda: Recorder(parameter_overrides=overrides(values)),
               ['ddt', '--ros-args', *args.ros_args], loop=record, events=True)


def run_replay(args: argparse.Namespace) -> int:
    """Play a bag on the ROS graph with its timing."""
    from .nodes.node_main import run
    from .nodes.parameters import overrides
    from .nodes.replay import play, Player
    values = {'bag': args.bag, 'rate': args.rate, 'clock': args.clock, 'topics': args.topics,
              'start_delay': args.start_delay}

    def spin(node, executor, stop):
        count = play(node, executor, stop.is_set)
        print(f'played {count} messages of {node.scheduled}', file=sys.stderr)

    return run('ddt replay', lambda: Player(parameter_overrides=overrides(values)),
               ['ddt', '--ros-args', *args.ros_args], loop=spin)


def run_parameters(args: argparse.Namespace) -> int:
    """Say (or, with --write, regenerate) the parameter files and tables that differ."""
    from .boundary.parameter_files import stale, write
    root = Path(args.root)
    if not (root / 'config').is_dir():
        raise CommandError(f'{root} holds no config/ directory: give the source tree with '
                           '--root')
    changed = write(root) if args.write else stale(root)
    for path in changed:
        print(f'{"wrote" if args.write else "differs from the schema:"} {path}')
    if not changed:
        print('the parameter files and tables are what the schemas give')
    return 0 if args.write or not changed else 1


def run_bench_command(*, repeats: int, quick: bool, as_json: bool) -> str:
    """Measure the performance figures; print each line as it comes, return the summary."""
    from .studies.bench import run_bench
    confine_to_this_machine()
    load = os.getloadavg()[0]
    figures = run_bench(repeats=repeats, quick=quick,
                        progress=None if as_json else lambda line: print(line, flush=True))
    if as_json:
        return json.dumps({'repeats': repeats, 'quick': quick, 'load_before': load,
                           'load_after': os.getloadavg()[0],
                           'cpus': os.cpu_count(),
                           'figures': [f.as_dict() for f in figures]}, indent=2)
    return (f'{len(figures)} figures, {repeats} repeats each (min, median, max); load '
            f'{load:.1f} before, {os.getloadavg()[0]:.1f} after, {os.cpu_count()} CPUs')


def run_soak_command(args) -> str:
    """Run the soak; return its tables (or JSON)."""
    from .studies.soak import format_soak, run_soak, SoakError
    confine_to_this_machine()
    directory = Path(args.output) if args.output else Path(tempfile.mkdtemp(prefix='ddt_soak_'))
    if args.output and directory.exists() and any(directory.iterdir()):
        raise CommandError(f'--output {args.output}: exists and is not empty')
    try:
        result = run_soak(args.soak, directory,
                          progress=None if args.json else lambda line: print(line, flush=True))
    except SoakError as error:
        raise CommandError(f'soak: {error}') from None
    return json.dumps(result.as_dict(), indent=2) if args.json else format_soak(result)


def _laws() -> List[str]:
    """Return the names of the laws registered now (a test's law among them)."""
    return [law.value for law in Law]


def _add_simulate(commands) -> None:
    """Add ``ddt simulate``."""
    sim = commands.add_parser('simulate', help='run one scenario offline and print metrics [m]')
    sim.set_defaults(func=lambda a: run_simulate(a.scenario, law=a.law, as_json=a.json))
    sim.add_argument('scenario', help='scenario YAML file, or a name in config/scenarios')
    sim.add_argument('--law', choices=_laws(),
                     help="override the scenario's law: ff, fb or ff_fb (eq. 12)")
    sim.add_argument('--json', action='store_true',
                     help='print one JSON object (rmse_x, rmse_y, ... in metres, radians)')


def _add_table(commands) -> None:
    """Add ``ddt table``."""
    table = commands.add_parser('table', help="print the paper's Table 1 beside ours [m]")
    table.set_defaults(func=lambda a: run_table(as_json=a.json))
    table.add_argument('--json', action='store_true', help='print the rows as JSON')


def _add_calibrate(commands) -> None:
    """Add ``ddt calibrate``."""
    cal = commands.add_parser('calibrate', help='grid-search disturbance magnitudes so that '
                              'FF matches the paper (576 runs as one batch, seconds)')
    cal.set_defaults(func=lambda a: run_calibrate(a.scenario, top=a.top))
    cal.add_argument('scenario', help='paper_circle or paper_infinity (or a file of that name)')
    cal.add_argument('--top', type=positive_integer, default=5,
                     help='how many candidates to print')


def _add_montecarlo(commands) -> None:
    """Add ``ddt montecarlo``."""
    carlo = commands.add_parser(
        'montecarlo', help='run N varied copies of a scenario at once and print the RMSE '
        'spread per law (mean, p50, p95, max) [mm]; run 0 is the scenario itself')
    carlo.set_defaults(func=run_montecarlo_command)
    carlo.add_argument('scenario', help='scenario YAML file, or a name in config/scenarios')
    carlo.add_argument('--runs', type=positive_integer, default=1000,
                       help='runs per law (default %(default)s)')
    carlo.add_argument('--law', nargs='+', choices=_laws(),
                       help="the laws to run (default: the scenario's)")
    carlo.add_argument('--fixed-seed', action='store_true',
                       help="every run with the scenario's noise seed (default: run i has "
                       'seed + i)')
    carlo.add_argument('--disturbance-spread', type=float, default=0.0, metavar='D',
                       help='each push and kick magnitude times U(1-D, 1+D), D in [0, 1] '
                       '(default 0)')
    carlo.add_argument('--model-spread', type=float, default=0.0, metavar='M',
                       help='real wheel radius and track each times U(1-M, 1+M), M in '
                       '[0, 0.5] (default 0)')
    carlo.add_argument('--initial-offset', type=float, default=0.0, metavar='R',
                       help='start position moved uniformly within a disc of R metres')
    carlo.add_argument('--heading-offset', type=float, default=0.0, metavar='A',
                       help='start heading moved by U(-A, A) rad')
    carlo.add_argument('--plot', metavar='PNG', help='the box plot to write (default '
                       'bags/montecarlo/<scenario>.png)')
    carlo.add_argument('--no-plot', action='store_true', help='write no figure')
    carlo.add_argument('--json', action='store_true',
                       help='print {"runs": [{"seed", "law", "rmse_x", "rmse_y", ...}], '
                       '"summary": {law: {metric: {mean, p50, p95, max}}}, ...}')
    add_pool_arguments(carlo)


def _add_benchmark(commands) -> None:
    """Add ``ddt benchmark``."""
    bench_laws = commands.add_parser(
        'benchmark', help='race every law (ff, fb, ff_fb, kanayama, pure_pursuit, mpc, rpp) on '
        'a suite of scenarios with gains tuned beforehand on a training family; RMSE, '
        'maximum and steady error, settling time, path error, effort, saturation per '
        'scenario and law, and the cost of a control cycle per law')
    bench_laws.set_defaults(func=run_benchmark_command)
    bench_laws.add_argument('--suite', default='default',
                            help='the suite of config/benchmark.yaml (default %(default)s)')
    bench_laws.add_argument('--file', help='another benchmark file (suites, laws, gains)')
    bench_laws.add_argument('--json', action='store_true',
                            help='print the rows {"scenario", "law", "rmse_x", "rmse_y", '
                            '"max_error", "steady_rmse", "settling_time", "effort_v", '
                            '"effort_omega", "saturated", "cross_track_rmse", '
                            '"cross_track_max", "lag_end", "completion_time"} (SI units, '
                            'saturated a share)')
    bench_laws.add_argument('--plots', metavar='DIR',
                            help='write one figure per scenario with every law overlaid')
    bench_laws.add_argument('--jobs', type=positive_integer, default=1,
                            help='processes that run the scenarios side by side offline '
                            '(default %(default)s; the numbers are the same)')
    bench_laws.add_argument('--rows', action='store_true',
                            help=f'print every row also for a suite of more than '
                            f'{MAX_ROWS_SHOWN} scenarios (else only the summary)')
    bench_laws.add_argument('--nodes', action='store_true',
                            help='run the suite through the nodes in lockstep, recorded, and '
                            'measure from the bags (minutes)')
    add_pool_arguments(bench_laws)


def _add_tune(commands) -> None:
    """Add ``ddt tune``."""
    from .studies.tune import spaces
    tune_parser = commands.add_parser(
        'tune', help="search a law's gains (the paper's: poles or LQR weights) that minimize "
        'rmse_position + effort_weight x effort over scenarios within the wheel limits; '
        'print the table and the best gains as controller parameter YAML')
    tune_parser.set_defaults(func=run_tune_command)
    tune_parser.add_argument('scenarios', nargs='*', metavar='SCENARIO',
                             help='scenario files or names (the cost is their mean)')
    tune_parser.add_argument('--family', type=non_negative_integer, default=0,
                             metavar='COUNT', help='tune on COUNT scenarios of the randomized '
                             'training family too (studies/family.py)')
    tune_parser.add_argument('--family-seed', type=non_negative_integer,
                             default=TRAINING_SEED, metavar='SEED',
                             help='the training family (default %(default)s)')
    tune_parser.add_argument('--held-out', type=non_negative_integer, default=0,
                             metavar='COUNT', help='report the cost of the best and of the '
                             'scenario gains on COUNT scenarios of the held-out family')
    tune_parser.add_argument('--held-out-seed', type=non_negative_integer,
                             default=HELD_OUT_SEED, metavar='SEED',
                             help='the held-out family (default %(default)s, the robust '
                             'benchmark suite)')
    tune_parser.add_argument('--optimizer', choices=('grid', 'tpe'), default='grid',
                             help='grid: a grid, then a local search (default); tpe: '
                             "Optuna's TPE sampler with --trials points")
    tune_parser.add_argument('--trials', type=positive_integer, default=48,
                             help='the TPE budget: points tried (default %(default)s)')
    tune_parser.add_argument('--jobs', type=positive_integer, default=1,
                             help='processes that run the scenarios side by side (the same '
                             'numbers; default %(default)s)')
    add_pool_arguments(tune_parser)
    tune_parser.add_argument('--law', choices=_laws(), required=True,
                             help='the law whose gains are tuned (every law but ff)')
    tune_parser.add_argument('--space', choices=tuple(spaces()),
                             help="the paper's law: poles (default) or lqr; the peers are "
                             'tuned in their own gains (kanayama, lookahead, mpc, rpp)')
    tune_parser.add_argument('--effort-weight', type=float, default=1e-3, metavar='W',
                             help='[s^2] weight of the RMS wheel acceleration [m/s^2] in the '
                             'cost (default %(default)g: 1 m/s^2 costs 1 mm)')
    tune_parser.add_argument('--top', type=positive_integer, default=10,
                             help='candidates to print (default %(default)s)')
    tune_parser.add_argument('--json', action='store_true', help='print the search as JSON')


def _add_nodes(commands) -> None:
    """Add ``ddt nodes``."""
    nodes = commands.add_parser('nodes', help='run a scenario through the trajectory '
                                'publisher, controller and simulator nodes (one process) '
                                'and compare with the offline run [m]')
    nodes.set_defaults(func=lambda a: run_nodes(a.scenario, law=a.law, real_time=a.real_time,
                                                record=a.record, as_json=a.json))
    nodes.add_argument('scenario', help='scenario YAML file, or a name in config/scenarios')
    nodes.add_argument('--law', choices=_laws(), help="override the scenario's law")
    nodes.add_argument('--real-time', action='store_true',
                       help='run on the wall clock at the scenario rates (robot from rest) '
                            'instead of lockstep')
    nodes.add_argument('--json', action='store_true', help='print one JSON object')
    nodes.add_argument('--record', metavar='BAG', help='record the run to this new bag '
                       '(then `ddt analyze BAG --plots DIR` draws it)')


def _add_ablate(commands) -> None:
    """Add ``ddt ablate``."""
    ablate = commands.add_parser(
        'ablate', help='run realistic bases with each real-base feature of the controller '
        'off in turn; print the RMSE, whole run and steady state [mm]')
    ablate.set_defaults(func=lambda a: run_ablate(a.scenarios, nodes=a.nodes, as_json=a.json))
    ablate.add_argument('scenarios', nargs='*', metavar='SCENARIO',
                        help='scenario files or names (default: turtlebot_encoders, '
                        'localization_10hz, slipping_base)')
    ablate.add_argument('--nodes', action='store_true',
                        help='also run each variant through the nodes in lockstep')
    ablate.add_argument('--json', action='store_true', help='print the rows as JSON')


def _add_experiment(commands) -> None:
    """Add ``ddt experiment``."""
    experiment = commands.add_parser(
        'experiment', help="run the paper's six runs through the nodes in lockstep, record "
        'each to a bag, print Table 1 from the bags and write the figures')
    experiment.set_defaults(func=lambda a: run_experiment_command(a.output, jobs=a.jobs))
    experiment.add_argument('--output', default='bags',
                            help='directory for the bags and figures/ (default %(default)s); '
                            'bags of an earlier experiment there are replaced')
    experiment.add_argument('--jobs', type=positive_integer, default=os.cpu_count() or 1,
                            help='runs at a time, each in a process and ROS domain of its own '
                            '(default: the number of CPUs, %(default)s here)')


def _add_fleet(commands) -> None:
    """Add ``ddt fleet``."""
    fleet = commands.add_parser(
        'fleet', help='run one robot per scenario in one graph, each in its namespace '
        "(robot1, robot2, ...), in lockstep under one /clock; print each robot's metrics [m]")
    fleet.set_defaults(func=lambda a: run_fleet_command(a.scenarios, record=a.record,
                                                        as_json=a.json))
    fleet.add_argument('scenarios', nargs='+', metavar='SCENARIO',
                       help='scenario files or names, one per robot (the same may repeat; '
                       'one control rate)')
    fleet.add_argument('--record', metavar='DIR', help='record each robot into DIR/robot<k> '
                       '(its own namespaced topics and /clock)')
    fleet.add_argument('--json', action='store_true', help='print the robots as JSON')


def _add_record(commands) -> None:
    """Add ``ddt record``."""
    record = commands.add_parser('record', help='record topics to a rosbag2 MCAP bag until '
                                 'Ctrl-C (the recorder node; ROS arguments after --ros-args)')
    record.set_defaults(func=run_record)
    record.add_argument('-o', '--output', help='bag directory to create '
                        '(default bags/rosbag2_<date>-<time>)')
    record.add_argument('--topics', nargs='+', help='topics to record (default: the run '
                        'topics: /clock, reference/*, odom, ground_truth, cmd_vel, '
                        'tracking_error)')
    record.add_argument('--scenario', help='scenario of the run, kept in the bag')
    record.add_argument('--law', choices=_laws(), help="the controller's law, kept in the bag")
    record.add_argument('--subscribe-last', nargs='+',
                        help='topics to subscribe to after all others (lockstep: odom)')
    record.add_argument('--sim-time', action='store_true',
                        help='stamp messages with /clock time (use_sim_time)')


def _add_analyze(commands) -> None:
    """Add ``ddt analyze``."""
    analyze = commands.add_parser('analyze', help='compute the metrics of recorded runs '
                                  '[m, rad]; several bags give a comparison table')
    analyze.set_defaults(func=lambda a: run_analyze(a.bags, as_json=a.json, plots=a.plots,
                                                    tum=a.tum))
    analyze.add_argument('bags', nargs='+', metavar='BAG', help='bag directories')
    analyze.add_argument('--json', action='store_true', help='print the runs as JSON')
    analyze.add_argument('--plots', metavar='DIR', help='write the figures (PNG) here')
    analyze.add_argument('--tum', metavar='DIR', help="write each run's reference and driven "
                         'trajectory (ground truth where the bag has it) in TUM format '
                         'here, <bag>_reference.tum and <bag>_actual.tum, for evo_ape')


def _add_identify(commands) -> None:
    """Add ``ddt identify``."""
    identify = commands.add_parser('identify', help="fit the base's dead time, lag and gain "
                                   'per axis from a recorded run (cmd_vel and odom), and '
                                   'write them as controller parameters')
    identify.set_defaults(func=lambda a: run_identify(a.bag, write=a.write, plots=a.plots,
                                                      as_json=a.json, namespace=a.namespace,
                                                      window=a.window))
    identify.add_argument('bag', metavar='BAG', help='the bag directory')
    identify.add_argument('--write', metavar='FILE', help="write the controller's parameters "
                          '(a ROS 2 parameter file keyed /**/controller)')
    identify.add_argument('--plots', metavar='DIR', help='write identification.png here: the '
                          "measured speed of each axis against the model's")
    identify.add_argument('--json', action='store_true', help='print the fit as JSON '
                          '(seconds, m/s, rad/s)')
    identify.add_argument('--namespace', default='', help="the robot's namespace in a bag of "
                          'several (robot1)')
    identify.add_argument('--window', type=positive_float, default=0.1,
                          help='the stretch each displacement is compared over [s] '
                          '(default %(default)s)')


def _add_recover(commands) -> None:
    """Add ``ddt recover``."""
    recover = commands.add_parser('recover', help='rebuild a complete bag from one whose '
                                  'recorder was killed (no metadata.yaml, no MCAP footer)')
    recover.set_defaults(func=lambda a: run_recover(a.bag, output=a.output))
    recover.add_argument('bag', help='the unfinished bag directory')
    recover.add_argument('--output', help='the new bag (default <bag>_recovered)')


def _add_replay(commands) -> None:
    """Add ``ddt replay``."""
    replay = commands.add_parser('replay', help='republish a bag on the ROS graph with its '
                                 'original timing (ROS arguments after --ros-args)')
    replay.set_defaults(func=run_replay)
    replay.add_argument('bag', help='bag directory')
    replay.add_argument('--rate', type=float, default=1.0,
                        help='speed factor (default 1.0: recorded timing)')
    replay.add_argument('--clock', action='store_true',
                        help="publish /clock from the bag's time (for use_sim_time nodes)")
    replay.add_argument('--topics', nargs='+', help='play only these topics')
    replay.add_argument('--start-delay', type=float, default=1.0,
                        help='wait this long [s] before the first message (default 1.0)')


def _add_bench(commands) -> None:
    """Add ``ddt bench``."""
    bench = commands.add_parser('bench', help='measure the performance figures (analysis, '
                                'lockstep, control cycle), each beside a floor measured in '
                                'the same run (a few minutes)')
    bench.set_defaults(func=lambda a: run_soak_command(a) if a.soak is not None else
                       run_bench_command(repeats=a.repeats, quick=a.quick, as_json=a.json))
    bench.add_argument('--repeats', type=positive_integer, default=3,
                       help='measurements per figure (default %(default)s)')
    bench.add_argument('--quick', action='store_true',
                       help='small sizes: a smoke test, not the figures of docs/performance.md')
    bench.add_argument('--json', action='store_true', help='print the figures as JSON')
    bench.add_argument('--soak', type=positive_float, metavar='SECONDS',
                       help='instead: run the four nodes as processes in real time for '
                       'SECONDS of a repeating circle; report memory, missed periods, '
                       'messages against the bag, RMSE per lap')
    bench.add_argument('--output', metavar='DIR',
                       help='--soak: where its logs and bag go (default: a new temporary '
                       'directory, kept)')


def _add_parameters(commands) -> None:
    """Add ``ddt parameters``."""
    params = commands.add_parser('parameters', help='check that config/*.yaml and the '
                                 "parameter tables are what the nodes' schemas give "
                                 '(exit 1 if not); --write regenerates them')
    params.add_argument('--write', action='store_true', help='regenerate what differs')
    params.add_argument('--root', default='.', help='the source tree (default: here)')
    params.set_defaults(func=run_parameters)


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``ddt``."""
    parser = argparse.ArgumentParser(prog='ddt', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest='command', required=True)
    for add in (_add_simulate, _add_table, _add_calibrate, _add_montecarlo, _add_benchmark,
                _add_tune, _add_nodes, _add_ablate, _add_experiment, _add_fleet, _add_record,
                _add_analyze, _add_identify, _add_recover, _add_replay, _add_bench,
                _add_parameters):
        add(commands)
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    """Run the ``ddt`` command line; return the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args: List[str] = []
    if '--ros-args' in argv:
        cut = argv.index('--ros-args')
        argv, ros_args = argv[:cut], argv[cut + 1:]
    args = build_parser().parse_args(argv)
    args.ros_args = ros_args    # for the commands that run a node (record, replay)
    try:
        result = args.func(args)
    except (ScenarioError, CommandError) as error:
        print(f'ddt: error: {error}', file=sys.stderr)
        return getattr(error, 'status', 2)
    if isinstance(result, int):
        return result           # a node's exit status
    print(result.rstrip('\n'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
