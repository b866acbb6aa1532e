"""
The tracking benchmark: every law on every scenario of a suite, with gains fixed beforehand.

The suite and the gains live in ``config/benchmark.yaml``: the scenarios of each suite (a
list of names, or a family of randomized scenarios, :mod:`.family`), and per law the
controller parameters that ``ddt tune --family 16 --law L --optimizer tpe`` found (every law
tuned by the same procedure and budget on the training family, which is in no suite). A
law's parameters replace the gains of each suite scenario; everything else of the scenario
(its base, its limits, its state estimate) stays, and is the same for every law.

Per scenario and law (:func:`row`), from the run's true pose against the reference and its
commands:

- ``rmse_x``, ``rmse_y``: eq. (17); ``max_error``: the largest position error [m];
- ``steady_rmse``: the RMS position error from STEADY_AFTER after the last transient (the
  start, or the onset of the last disturbance) to the end [m];
- ``settling_time``: after the last transient, how long until the position error is within
  SETTLED (1 cm) and stays there to the end [s]; None if it never does;
- ``effort_v``, ``effort_omega``: the integrals of |dv/dt| and |domega/dt| of the command,
  the sums of its changes [m/s, rad/s];
- ``saturated``: the share of control periods whose command sits at a limit (speed, yaw
  rate, a wheel's speed, or the acceleration);
- ``cross_track_rmse``, ``cross_track_max``, ``lag_end``, ``completion_time``: how the run
  followed the reference's path, whatever its timing (:mod:`..core.path_metrics`), so that
  a law that follows the path but not the clock reads fairly.

:func:`summary` gives per law the median and the 90th percentile over the scenarios of the
position RMSE, the steady RMSE, the largest error and the distance to the path: what a
suite of many randomized scenarios is read by.
"""

from dataclasses import dataclass, fields, replace
from pathlib import Path
import time
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import yaml

from .family import document, member, member_name, parse_name, PREFIXES
from .pool import Pool
from .tune import space_for, spaces
from ..boundary.scenario_file import find_scenario, load_scenario
from ..core.defaults import TUNED
from ..core.laws import ControllerConfig, Law, MeasuredState, Preview
from ..core.model import Pose2D, Twist2D
from ..core.parameters.controller import RENAMED
from ..core.path_metrics import path_metrics, PathMetrics
from ..core.scenario import Scenario
from ..core.simulation import INPUT_TIMEOUT, simulate
from ..core.tracker import Odometry, Tracker
from ..core.trajectories import ReferenceSample

SETTLED = 0.01        # [m] within this the robot has settled
STEADY_AFTER = 5.0    # [s] the steady state starts this long after the last transient
LIMIT_SLACK = 1e-9    # a command within this relative distance of a limit sits at it
ROW_KEYS = ('scenario', 'law', 'rmse_x', 'rmse_y', 'max_error', 'steady_rmse',
            'settling_time', 'effort_v', 'effort_omega', 'saturated', 'cross_track_rmse',
            'cross_track_max', 'lag_end', 'completion_time')


class BenchmarkError(ValueError):
    """A suite file or suite name that cannot be run."""


@dataclass(frozen=True)
class Suite:
    """What ``config/benchmark.yaml`` defines: scenarios, laws and their fixed gains."""

    name: str
    scenarios: Tuple[str, ...]     # names or files; members of a family by their names
    laws: Tuple[Law, ...]
    parameters: Dict[Law, Dict[str, object]]     # per law: controller parameters
    training: str


def _suite_scenarios(name: str, entry, path: Path) -> Tuple[str, ...]:
    """
    Return the scenarios of one suite entry: a list of names, or a family.

    A family is ``{family: COUNT, seed: SEED}``: the first COUNT members of the scenario
    family of SEED (:mod:`.family`), named ``family_<seed>_<index>``; with ``kind:
    lagging``, of the lagging family (``lagging_<seed>_<index>``).
    """
    if isinstance(entry, list) and all(isinstance(item, str) for item in entry):
        return tuple(entry)
    if isinstance(entry, dict) and set(entry) - {'kind'} == {'family', 'seed'} and \
            all(isinstance(entry[k], int) and entry[k] >= 0 for k in ('family', 'seed')) and \
            entry['family'] and entry.get('kind', 'robust') in PREFIXES:
        return tuple(member_name(entry['seed'], i, entry.get('kind', 'robust'))
                     for i in range(entry['family']))
    msg = (f'suite {name!r} in {path}: give a list of scenario names or '
           f'{{family: COUNT, seed: SEED}} (COUNT >= 1; kind: one of '
           f'{", ".join(PREFIXES)}), got {entry!r}')
    raise BenchmarkError(msg)


def suite_scenario(name: str) -> Scenario:
    """Return a suite's scenario by name: a family member, or a shipped name or file."""
    found = parse_name(name)
    return member(*found) if found is not None else load_scenario(name)


def default_suite_file() -> Path:
    """Return config/benchmark.yaml beside the shipped scenarios."""
    return find_scenario('paper_circle').parent.parent / 'benchmark.yaml'


def load_suite(name: str = 'default', path: Optional[Path] = None) -> Suite:
    """Read suite ``name`` from the benchmark file; BenchmarkError if it is not there."""
    path = Path(path) if path is not None else default_suite_file()
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise BenchmarkError(f'cannot read the benchmark file {path}: {error}') from None
    suites = data.get('suites', {}) if isinstance(data, dict) else {}
    if not isinstance(suites, dict):
        raise BenchmarkError(f'{path}: give the suites as a mapping, name -> scenarios')
    if name not in suites:
        known = ', '.join(sorted(suites)) or 'none'
        raise BenchmarkError(f'no suite {name!r} in {path} (suites: {known})')
    parameters = _suite_laws(data.get('laws'), path)
    return Suite(name, _suite_scenarios(name, suites[name], path), tuple(parameters),
                 parameters, data.get('training', ''))


def _suite_laws(entry, path: Path) -> Dict[Law, Dict[str, object]]:
    """
    Return the laws of a benchmark file and their parameters, each checked.

    Each law's entry is empty (its scenario's gains, or none for ``ff``), ``tuned`` (its
    parameters in ``core.defaults.TUNED``) or sets every parameter of its gain space
    (:mod:`.tune`), ``gain_source`` choosing the space of the paper's law; the values make
    a valid controller, as ``ddt tune`` would write them.

    :raises BenchmarkError: naming the law and what is wrong with its entry
    """
    known = ', '.join(law.value for law in Law)
    if not isinstance(entry, dict) or not entry:
        msg = f'{path}: give the laws to race as a mapping, law -> its parameters ({known})'
        raise BenchmarkError(msg)
    laws: Dict[Law, Dict[str, object]] = {}
    for name, values in entry.items():
        try:
            law = Law(name)
        except ValueError:
            raise BenchmarkError(f'{path}: no law {name!r} (laws: {known})') from None
        values = {} if values is None else values
        if values == 'tuned':
            if law.value not in TUNED:
                raise BenchmarkError(f'{path}: law {name} has no tuned parameters '
                                     '(core/defaults.py TUNED); give them or {}')
            values = TUNED[law.value]
        if not isinstance(values, dict):
            msg = f'{path}: law {name}: give its parameters as a mapping, got {values!r}'
            raise BenchmarkError(msg)
        if values:
            _check_gains(law, dict(values), path)
        laws[law] = dict(values)
    return laws


def _check_gains(law: Law, values: Dict[str, object], path: Path) -> None:
    """Raise BenchmarkError unless ``values`` are a whole, valid point of the law's space."""
    where = f'{path}: law {law.value}'
    source = values.get('gain_source')
    try:
        space = space_for(law, None if source is None else str(source))
    except ValueError as error:
        raise BenchmarkError(f'{path}: {error}') from None
    for key, value in space.fixed:
        if key in values and values[key] != value:
            raise BenchmarkError(f'{where}: {key} is {value!r} in its space, got {values[key]!r}')
    unknown = sorted(set(values) - {*space.names, *dict(space.fixed)})
    missing = [key for key in space.names if key not in values]
    if unknown or missing:
        renamed = [f'{key} is now {RENAMED[key]}' for key in unknown if key in RENAMED]
        msg = (f'{where}: its parameters are {", ".join(space.names)}'
               + (f'; unknown: {", ".join(unknown)}' if unknown else '')
               + (f' (did you mean: {"; ".join(renamed)}?)' if renamed else '')
               + (f'; missing: {", ".join(missing)}' if missing else ''))
        raise BenchmarkError(msg)
    point = []
    for key in space.names:
        value = values[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise BenchmarkError(f'{where}: {key} must be a number, got {value!r}')
        point.append(float(value))
    try:
        space.config(ControllerConfig(law=law), tuple(point))
    except ValueError as error:
        raise BenchmarkError(f'{where}: {error}') from None


def with_gains(scenario: Scenario, law: Law, parameters: Dict[str, object]) -> Scenario:
    """Return ``scenario`` run by ``law`` with the suite's parameters for it."""
    run = scenario.with_law(law)
    if not parameters:
        return run
    space = spaces()[str(parameters.get('gain_source', space_for(law).name))]
    point = tuple(float(parameters[name]) for name in space.names)
    return replace(run, controller=space.config(run.controller, point))


def _last_transient(scenario: Scenario) -> float:
    times = [t for t in scenario.disturbances.event_times if t < scenario.duration]
    return max([0.0, *times])


def row(scenario: Scenario, law: Law, t: np.ndarray, error_x: np.ndarray,
        error_y: np.ndarray, v: np.ndarray, omega: np.ndarray,
        path: Optional[PathMetrics] = None) -> Dict[str, object]:
    """
    Return the benchmark row of one run from its error and command series (module doc).

    :param path: the run's path metrics (:func:`..core.path_metrics.path_metrics`); without
        them their four keys are None
    """
    distance = np.hypot(error_x, error_y)
    last = _last_transient(scenario)
    steady_from = min(last + STEADY_AFTER, t[-1] - 0.2 * (t[-1] - t[0]))
    steady = distance[t >= steady_from]
    after = t >= last
    outside = np.nonzero(after & (distance > SETTLED))[0]
    if not outside.size:
        settling: Optional[float] = 0.0
    elif outside[-1] == len(t) - 1:
        settling = None                     # not settled by the end
    else:
        settling = float(t[outside[-1] + 1] - last)
    c = scenario.controller
    slack = 1.0 - LIMIT_SLACK
    left, right = c.geometry.wheel_speeds(Twist2D(v, omega))
    rate = np.abs(np.diff(v, prepend=v[0])) / scenario.control_period
    at_limit = ((np.abs(v) >= c.max_linear_speed * slack) |
                (np.abs(omega) >= c.max_angular_speed * slack) |
                (np.maximum(np.abs(left), np.abs(right)) >= c.geometry.max_wheel_speed * slack) |
                (rate >= c.max_linear_acceleration * slack))
    return {'scenario': scenario.name, 'law': law.value,
            'rmse_x': float(np.sqrt(np.mean(error_x ** 2))),
            'rmse_y': float(np.sqrt(np.mean(error_y ** 2))),
            'max_error': float(distance.max()),
            'steady_rmse': float(np.sqrt(np.mean(steady ** 2))),
            'settling_time': settling,
            'effort_v': float(np.sum(np.abs(np.diff(v)))),
            'effort_omega': float(np.sum(np.abs(np.diff(omega)))),
            'saturated': float(at_limit.mean()),
            **(path._asdict() if path is not None else dict.fromkeys(PathMetrics._fields))}


@dataclass(frozen=True)
class Run:
    """One law on one scenario: its row and its path (for the figure)."""

    row: Dict[str, object]
    x: np.ndarray
    y: np.ndarray
    t: np.ndarray
    error: np.ndarray     # [m] position error


def run_offline(scenario: Scenario, law: Law) -> Tuple[Run, Tuple[np.ndarray, np.ndarray]]:
    """Run one (scenario, law) offline; return it and the reference path."""
    log = simulate(scenario).log
    ex, ey = log.x - log.x_ref, log.y - log.y_ref
    path = path_metrics(log.t, log.x, log.y, log.x_ref, log.y_ref)
    return (Run(row(scenario, law, log.t, ex, ey, log.v_cmd, log.omega_cmd, path), log.x,
                log.y, log.t, np.hypot(ex, ey)), (log.x_ref, log.y_ref))


def run_nodes(scenario: Scenario, law: Law, directory: Path,
              source: Optional[str] = None) -> Run:
    """
    Run one (scenario, law) through the nodes in lockstep, recorded; read its bag.

    :param source: the suite's entry the scenario came from (a name or a file), if not its name
    """
    from .harness import run_in_process
    path = directory / f'{scenario.name}_{law.value}.yaml'
    path.write_text(yaml.safe_dump(scenario_document(scenario, source), sort_keys=False))
    bag_path = directory / f'{scenario.name}_{law.value}_bag'
    node = run_in_process(path, law=law, log_level='error', bag_path=bag_path,
                          timeout=10.0 * scenario.duration + 60.0)
    record = node.analysis.record
    t, robot, reference = record.positions_over_time()
    ex, ey = robot[:, 0] - reference[:, 0], robot[:, 1] - reference[:, 1]
    t_cmd, v, omega = record.commands_over_time()
    keep = t_cmd <= scenario.duration + 1e-9
    _, poses = record.actual()
    path = path_metrics(t, robot[:, 0], robot[:, 1], reference[:, 0], reference[:, 1])
    return Run(row(scenario, law, t, ex, ey, v[keep], omega[keep], path),
               poses[:, 0], poses[:, 1], t, np.hypot(ex, ey))


def scenario_document(scenario: Scenario, entry: Optional[str] = None) -> Dict[str, object]:
    """
    Return the scenario file of ``scenario`` (its file, gains replaced).

    :param entry: the suite's entry it came from, a name or a file (default its name)
    """
    entry = scenario.name if entry is None else entry
    found = parse_name(entry)
    source = document(*found) if found is not None else \
        yaml.safe_load(find_scenario(entry).read_text())
    controller = dict(source.get('controller') or {})
    for key in ('gains', 'poles', 'lqr'):
        controller.pop(key, None)
    c = scenario.controller
    own = {} if c.parameters is None else \
        {f'{c.law}.{f.name}': getattr(c.parameters, f.name) for f in fields(c.parameters)}
    gains = {'k1': c.gains.k1, 'k2': c.gains.k2, 'k3': c.gains.k3, 'k4': c.gains.k4}
    controller.update(law=c.law.value, **own, gains=gains)
    return {**source, 'controller': controller}


@dataclass(frozen=True)
class Benchmark:
    """A finished benchmark: the suite and, per scenario, the runs of every law."""

    suite: Suite
    runs: Dict[str, Dict[Law, Run]]       # offline, or through the nodes (``nodes``)
    references: Dict[str, Tuple[np.ndarray, np.ndarray]]
    offline: Dict[str, Dict[Law, Run]]    # the offline runs (the same as runs offline)
    nodes: bool = False

    def rows(self) -> List[Dict[str, object]]:
        """Return one row per (scenario, law), in suite and law order."""
        return [self.runs[name][law].row for name in self.runs for law in self.runs[name]]


def run_benchmark(suite: Suite, *, nodes: bool = False, directory: Optional[Path] = None,
                  progress=None, pool: Optional[Pool] = None) -> Benchmark:
    """
    Run every law of ``suite`` on every scenario, offline or (``nodes``) through the nodes.

    :param directory: where the node runs keep their scenario files and bags (nodes only)
    :param progress: called with one line per finished run
    :param pool: where the offline runs go, a scenario per job (:class:`.pool.Pool`; the
        same numbers wherever they run)
    """
    runs: Dict[str, Dict[Law, Run]] = {}
    offline: Dict[str, Dict[Law, Run]] = {}
    references = {}
    jobs = [(name, suite) for name in suite.scenarios]
    if nodes or pool is None:
        done = map(_offline_runs, jobs)
    else:
        done = pool.run(_offline_runs, jobs)
    for entry, (name, by_law, reference) in zip(suite.scenarios, done):
        references[name], offline[name], runs[name] = reference, by_law, dict(by_law)
        for law in suite.laws:
            if nodes:
                # the suite's entry (a name or a file), which the scenario's name may not be
                trial = with_gains(suite_scenario(entry), law, suite.parameters[law])
                runs[name][law] = run_nodes(trial, law, Path(directory), source=entry)
            if progress is not None:
                progress(f'{name} {law.value}')
    return Benchmark(suite, runs, references, offline, nodes)


def _offline_runs(job) -> Tuple[str, Dict[Law, Run], Tuple[np.ndarray, np.ndarray]]:
    """Run every law of a suite on one scenario offline (one job of a process pool)."""
    name, suite = job
    scenario = suite_scenario(name)
    by_law, reference = {}, None
    for law in suite.laws:
        by_law[law], reference = run_offline(with_gains(scenario, law, suite.parameters[law]),
                                             law)
    return scenario.name, by_law, reference


SUMMARY_METRICS = ('rmse', 'steady_rmse', 'max_error', 'cross_track_rmse', 'effort_v',
                   'effort_omega', 'saturated')   # what :func:`summary` gives per law
COST_CYCLES = 500     # Tracker.step calls timed for a law's cycle cost


def summary(rows: Sequence[Dict[str, object]]) -> Dict[str, Dict[str, Dict[str, float]]]:
    """
    Return per law and metric the median and the 90th percentile over the scenarios [m].

    ``rmse`` is the position RMSE of eq. (17) on both axes, sqrt(rmse_x^2 + rmse_y^2);
    ``cross_track_rmse`` the distance to the path, whatever the timing (rows without path
    metrics leave it out).
    """
    by_law: Dict[str, List[Dict[str, object]]] = {}
    for r in rows:
        by_law.setdefault(str(r['law']), []).append(r)
    out = {}
    for law, mine in by_law.items():
        values = {'rmse': [float(np.hypot(r['rmse_x'], r['rmse_y'])) for r in mine],
                  'steady_rmse': [float(r['steady_rmse']) for r in mine],
                  'max_error': [float(r['max_error']) for r in mine]}
        if all(r.get('cross_track_rmse') is not None for r in mine):
            values['cross_track_rmse'] = [float(r['cross_track_rmse']) for r in mine]
        for name in ('effort_v', 'effort_omega', 'saturated'):
            if all(name in r for r in mine):
                values[name] = [float(r[name]) for r in mine]
        out[law] = {name: {'p50': float(np.percentile(column, 50)),
                           'p90': float(np.percentile(column, 90))}
                    for name, column in values.items()}
    return out


ACCURACY = ('rmse', 'steady_rmse', 'max_error', 'cross_track_rmse')
EFFORT = ('effort_v', 'effort_omega', 'saturated')
# per summary metric: its title, unit, scale from SI and digits shown
_SHOWN = {'rmse': ('rmse', 'mm', 1e3, 2), 'steady_rmse': ('steady', 'mm', 1e3, 2),
          'max_error': ('max', 'mm', 1e3, 1), 'cross_track_rmse': ('path', 'mm', 1e3, 2),
          'effort_v': ('eff_v', 'm/s', 1.0, 2), 'effort_omega': ('eff_w', 'rad/s', 1.0, 1),
          'saturated': ('sat', '%', 100.0, 1)}


def format_summary(table: Dict[str, Dict[str, Dict[str, float]]],
                   reference: str = 'kanayama',
                   cycle_costs: Optional[Dict[str, Tuple[float, float]]] = None) -> str:
    """
    Return the per-law summary: accuracy, then effort and cost.

    The accuracy (p50 and p90) with each law's medians over ``reference``'s; then the
    medians of the effort and of the share of periods at a limit, and with
    ``cycle_costs`` (per law the p50 and p99 of one control cycle [s], :func:`cycle_cost`)
    the cost of a cycle.
    """
    def shown(names):
        return [m for m in names if all(m in metrics for metrics in table.values())]
    accuracy, effort = shown(ACCURACY), shown(EFFORT)
    lines = [f'{"law":<14}' + ''.join(f'{_SHOWN[m][0] + " p50":>12}{"p90":>8}'
                                      for m in accuracy) +
             f'   median / {reference}: rmse, steady',
             f'{"":<14}' + ''.join(f'{"[" + _SHOWN[m][1] + "]":>12}{"[" + _SHOWN[m][1] + "]":>8}'
                                   for m in accuracy)]
    base = table.get(reference)
    for law, metrics in table.items():
        ratio = ''
        if base is not None:
            ratio = '   ' + ', '.join(
                f'{metrics[m]["p50"] / base[m]["p50"]:.2f}x' if base[m]['p50'] > 0 else '-'
                for m in ('rmse', 'steady_rmse'))
        lines.append(f'{law:<14}' + ''.join(
            f'{_SHOWN[m][2] * metrics[m]["p50"]:>12.{_SHOWN[m][3]}f}'
            f'{_SHOWN[m][2] * metrics[m]["p90"]:>8.{_SHOWN[m][3]}f}' for m in accuracy) +
            ratio)
    cost = cycle_costs is not None and set(table) <= set(cycle_costs)
    if not effort and not cost:
        return '\n'.join(lines)
    lines += ['', f'{"law":<14}' + ''.join(f'{_SHOWN[m][0] + " p50":>12}' for m in effort) +
              (f'{"cycle p50":>12}{"p99":>8}' if cost else ''),
              f'{"":<14}' + ''.join(f'{"[" + _SHOWN[m][1] + "]":>12}' for m in effort) +
              (f'{"[us]":>12}{"[us]":>8}' if cost else '')]
    for law, metrics in table.items():
        cells = ''.join(f'{_SHOWN[m][2] * metrics[m]["p50"]:>12.{_SHOWN[m][3]}f}'
                        for m in effort)
        if cost:
            p50, p99 = cycle_costs[law]
            cells += f'{1e6 * p50:>12.0f}{1e6 * p99:>8.0f}'
        lines.append(f'{law:<14}' + cells)
    return '\n'.join(lines)


def step_times(scenario: Scenario, cycles: int = COST_CYCLES) -> np.ndarray:
    """
    Return the seconds of each of ``cycles`` :meth:`..core.tracker.Tracker.step` calls.

    The supervision and the law, as the controller node runs them each cycle, on this
    machine: the robot 1 cm beside the reference, the reference as plain floats (as decoded
    from messages), a law that looks ahead given the trajectory. The first call (the law
    starting) is not counted. A measurement, not a result.
    """
    dt = scenario.control_period
    references = [ReferenceSample(*map(float, scenario.trajectory.sample(k * dt)))
                  for k in range(cycles + 1)]
    preview = Preview(scenario.trajectory.sample, 0.0, scenario.duration)
    tracker = Tracker(scenario.controller, dt, INPUT_TIMEOUT)
    times = []
    for k in range(cycles + 1):
        r = references[k]
        odometry = Odometry(r.t, MeasuredState(Pose2D(r.x, r.y + 0.01, r.heading), r.speed))
        start = time.perf_counter()
        tracker.step(r.t, odometry, references[max(0, k - 50):k + 1], None, dt=dt,
                     preview=lambda: preview)
        times.append(time.perf_counter() - start)
    return np.array(times[1:])


def cycle_cost(scenario: Scenario, cycles: int = COST_CYCLES) -> Tuple[float, float]:
    """Return the p50 and p99 of one control cycle on ``scenario`` [s] (:func:`step_times`)."""
    times = step_times(scenario, cycles)
    return float(np.percentile(times, 50)), float(np.percentile(times, 99))


def cycle_costs(suite: Suite) -> Dict[str, Tuple[float, float]]:
    """Return :func:`cycle_cost` of every law of ``suite`` with its gains, on paper_circle."""
    scenario = load_scenario(find_scenario('paper_circle'))
    return {law.value: cycle_cost(with_gains(scenario, law, suite.parameters[law]))
            for law in suite.laws}


def format_rows(rows: Sequence[Dict[str, object]]) -> str:
    """Return the benchmark table (mm, s, m/s, rad/s, %)."""
    head = (f'{"scenario":<20}{"law":<14}{"rmse_x":>8}{"rmse_y":>8}{"max":>8}{"steady":>8}'
            f'{"settle":>8}{"eff_v":>8}{"eff_w":>8}{"sat":>6}{"path":>8}{"pmax":>8}'
            f'{"lag":>7}{"done":>7}')
    lines = [head, f'{"":<34}{"[mm]":>8}{"[mm]":>8}{"[mm]":>8}{"[mm]":>8}{"[s]":>8}'
             f'{"[m/s]":>8}{"[rad/s]":>8}{"[%]":>6}{"[mm]":>8}{"[mm]":>8}{"[s]":>7}{"[s]":>7}']
    for r in rows:
        settle = '-' if r['settling_time'] is None else f'{r["settling_time"]:.2f}'
        path = ''
        if r.get('cross_track_rmse') is not None:
            done = '-' if r['completion_time'] is None else f'{r["completion_time"]:.1f}'
            path = (f'{1e3 * r["cross_track_rmse"]:>8.2f}{1e3 * r["cross_track_max"]:>8.1f}'
                    f'{r["lag_end"]:>7.2f}{done:>7}')
        lines.append(f'{r["scenario"]:<20}{r["law"]:<14}{1e3 * r["rmse_x"]:>8.2f}'
                     f'{1e3 * r["rmse_y"]:>8.2f}{1e3 * r["max_error"]:>8.1f}'
                     f'{1e3 * r["steady_rmse"]:>8.2f}{settle:>8}{r["effort_v"]:>8.2f}'
                     f'{r["effort_omega"]:>8.1f}{100 * r["saturated"]:>6.1f}' + path)
    return '\n'.join(lines)


def format_benchmark(result: Benchmark, *, rows_shown: Optional[int] = None,
                     plots: Optional[str] = None) -> str:
    """
    Return the benchmark as the text ``ddt benchmark`` prints.

    :param rows_shown: a suite of more scenarios prints its summary only (None: every row)
    :param plots: where the figures went, to say so
    """
    suite, rows = result.suite, result.rows()
    mode = 'through the nodes in lockstep' if result.nodes else 'offline'
    lines = [f'suite {suite.name}: {len(suite.scenarios)} scenarios x {len(suite.laws)} laws '
             f'{mode}; gains tuned on {suite.training} (core/defaults.py TUNED)']
    if rows_shown is None or len(suite.scenarios) <= rows_shown:
        lines.append(format_rows(rows))
    lines += ['', 'over the scenarios, per law: median (p50) and 90th percentile (p90); '
              'cycle: one control cycle on this machine (paper_circle), p50 and p99',
              format_summary(summary(rows), cycle_costs=cycle_costs(suite))]
    if result.nodes:
        worst = max(abs(r[axis] / o[axis] - 1.0) for name in result.runs
                    for law in result.runs[name]
                    for r, o in [(result.runs[name][law].row, result.offline[name][law].row)]
                    for axis in ('rmse_x', 'rmse_y') if o[axis] > 1e-4)
        lines.append(f'largest difference to the offline runs: {100 * worst:.2f} % of an RMSE')
    if plots:
        lines.append(f'figures in {plots}/benchmark_<scenario>.png')
    return '\n'.join(lines)
