"""
Monte Carlo: how the tracking error of a scenario spreads over noise, pushes, models, starts.

:func:`variants` makes N runs of one scenario. Run 0 is the scenario itself (its seed, its
nominal magnitudes), so it equals ``ddt simulate``; every other run i draws, from a generator
seeded with the scenario's seed (so a study reproduces exactly):

- its noise seed: ``seed + i`` (with ``vary_seed``; else every run has the scenario's);
- each disturbance's magnitude (the linear and angular offset of a push, the force and
  torque of a physics push, the displacement of a kick) times a factor uniform in
  [1 - d, 1 + d], one factor per event and run (``disturbance_spread`` d);
- the real wheel radius and track width of the model uncertainty, each times a factor
  uniform in [1 - m, 1 + m] (``model_spread`` m); a scenario without model uncertainty gets
  one from t = 0 (nominal in run 0), so that "a wrong wheel radius" is always asked;
- the start: the initial position moved by a point uniform in a disc of radius r
  (``initial_offset``), the heading by an angle uniform in [-a, a] (``heading_offset``).

The runs go through :func:`..core.batch.simulate_batch`, all of them at once, once per law;
given a :class:`.pool.Pool` of several workers (local processes or Dask), one batch per
worker, which gives the same numbers to the bit.
:func:`summary` gives mean, median, 95th percentile and maximum of each RMSE per law.
"""

from dataclasses import asdict, dataclass, replace
import math
import time
from typing import Callable, Dict, List, Optional, Sequence

import numpy as np

from .pool import chunks, Pool
from ..core.batch import simulate_batch
from ..core.disturbance import (DisturbanceSchedule, ModelUncertainty, PoseKick, Push,
                                VelocityDisturbance)
from ..core.laws import Law
from ..core.scenario import InitialState, Scenario

VARIATION_STREAM = 99   # the generator [seed, 99] draws the variations, apart from the noise
MAX_SPREAD = 0.5        # model scales stay within what a scenario accepts (0.5 to 2)
METRICS = ('rmse_x', 'rmse_y', 'rmse_position', 'max_position_error')


@dataclass(frozen=True)
class Variation:
    """What the runs of a study vary, and how widely (see the module doc)."""

    vary_seed: bool = True
    disturbance_spread: float = 0.0   # d: magnitudes times U(1 - d, 1 + d)
    model_spread: float = 0.0         # m: wheel radius and track times U(1 - m, 1 + m)
    initial_offset: float = 0.0       # [m] r: start moved within a disc of radius r
    heading_offset: float = 0.0       # [rad] a: start heading moved within [-a, a]

    def __post_init__(self):
        for name, high in (('disturbance_spread', 1.0), ('model_spread', MAX_SPREAD),
                           ('initial_offset', 100.0), ('heading_offset', math.pi)):
            value = getattr(self, name)
            if not (0.0 <= value <= high):
                msg = f'{name} must be in [0, {high:g}], got {value!r}'
                raise ValueError(msg)


def _with_model(scenario: Scenario) -> Scenario:
    if any(isinstance(e, ModelUncertainty) for e in scenario.disturbances.events):
        return scenario
    events = scenario.disturbances.events + (ModelUncertainty(0.0),)
    return replace(scenario, disturbances=DisturbanceSchedule(events))


def _scaled(event, factor: float, radius: float, track: float):
    if isinstance(event, VelocityDisturbance):
        return replace(event, linear=event.linear * factor, angular=event.angular * factor)
    if isinstance(event, PoseKick):
        return replace(event, x=event.x * factor, y=event.y * factor,
                       theta=event.theta * factor)
    if isinstance(event, Push):
        return replace(event, force_x=event.force_x * factor, force_y=event.force_y * factor,
                       torque=event.torque * factor)
    return replace(event, wheel_radius_scale=min(max(event.wheel_radius_scale * radius, 0.5),
                                                 2.0),
                   track_width_scale=min(max(event.track_width_scale * track, 0.5), 2.0))


def variants(scenario: Scenario, runs: int, variation: Variation) -> List[Scenario]:
    """Return ``runs`` variants of ``scenario``, the first the scenario itself."""
    if runs < 1:
        msg = f'runs must be >= 1, got {runs!r}'
        raise ValueError(msg)
    if variation.model_spread > 0.0:
        scenario = _with_model(scenario)
    rng = np.random.default_rng([scenario.seed, VARIATION_STREAM])
    events = scenario.disturbances.events
    d, m = variation.disturbance_spread, variation.model_spread
    factors = rng.uniform(1.0 - d, 1.0 + d, (runs, len(events)))
    radii = rng.uniform(1.0 - m, 1.0 + m, (runs, len(events)))
    tracks = rng.uniform(1.0 - m, 1.0 + m, (runs, len(events)))
    distance = variation.initial_offset * np.sqrt(rng.uniform(0.0, 1.0, runs))
    bearing = rng.uniform(-math.pi, math.pi, runs)
    turn = rng.uniform(-variation.heading_offset, variation.heading_offset, runs)
    start = scenario.initial_pose()
    out = [scenario]
    for i in range(1, runs):
        run = scenario
        if variation.vary_seed:
            run = replace(run, seed=scenario.seed + i)
        if events and (d > 0.0 or m > 0.0):
            schedule = DisturbanceSchedule(tuple(
                _scaled(e, float(factors[i, j]), float(radii[i, j]), float(tracks[i, j]))
                for j, e in enumerate(events)))
            run = replace(run, disturbances=schedule)
        if variation.initial_offset > 0.0 or variation.heading_offset > 0.0:
            run = replace(run, initial=InitialState(
                x=start.x + float(distance[i] * math.cos(bearing[i])),
                y=start.y + float(distance[i] * math.sin(bearing[i])),
                theta=start.theta + float(turn[i]), speed=scenario.initial_speed()))
        out.append(run)
    return out


@dataclass(frozen=True)
class MonteCarlo:
    """A finished study: the runs, their metrics per law, and how long it took."""

    scenario: Scenario
    variation: Variation
    runs: Sequence[Scenario]
    metrics: Dict[Law, np.ndarray]   # per law: one row per run, one column per METRICS
    wall_time: float                 # [s]
    vectorized: bool

    def rows(self) -> List[Dict[str, float]]:
        """Return one row per run and law: seed, law, RMSE x and y [m], and the rest."""
        out = []
        for law, values in self.metrics.items():
            for run, row in zip(self.runs, values):
                out.append({'seed': run.seed, 'law': law.value,
                            **{name: float(v) for name, v in zip(METRICS, row)}})
        return out

    def summary(self) -> Dict[str, Dict[str, Dict[str, float]]]:
        """Return per law and metric: mean, p50, p95 and max over the runs [m]."""
        out = {}
        for law, values in self.metrics.items():
            out[law.value] = {name: {'mean': float(np.mean(column)),
                                     'p50': float(np.percentile(column, 50)),
                                     'p95': float(np.percentile(column, 95)),
                                     'max': float(np.max(column))}
                              for name, column in zip(METRICS, values.T)}
        return out

    def describe(self) -> Dict[str, object]:
        """Return what was varied, for a report."""
        return {'runs': len(self.runs), **asdict(self.variation)}


def run_montecarlo(scenario: Scenario, runs: int, variation: Variation,
                   laws: Sequence[Law],
                   progress: Optional[Callable[[float], None]] = None,
                   pool: Optional[Pool] = None) -> MonteCarlo:
    """
    Run the variants of ``scenario`` with every law of ``laws``, each law as one batch.

    :param progress: called with the share of the whole study done, in [0, 1]
    :param pool: an open :class:`.pool.Pool`: each law's runs go to it in one batch per
        worker (the same numbers as one batch here)
    """
    began = time.perf_counter()
    scenarios = variants(scenario, runs, variation)
    metrics, vectorized = {}, True
    if pool is not None:
        jobs = [(law, part) for law in laws for part in chunks(scenarios, pool.width)]
        done = pool.run(_batch_metrics, jobs, progress)
        for law in laws:
            mine = [out for (job_law, _), out in zip(jobs, done) if job_law is law]
            metrics[law] = np.concatenate([values for values, _ in mine])
            vectorized = vectorized and all(flag for _, flag in mine)
    else:
        for index, law in enumerate(laws):
            def report(done: float, index=index) -> None:
                if progress is not None:
                    progress((index + done) / len(laws))
            metrics[law], flag = _batch_metrics((law, scenarios), report)
            vectorized = vectorized and flag
    return MonteCarlo(scenario, variation, scenarios, metrics,
                      time.perf_counter() - began, vectorized)


def _batch_metrics(job, progress: Optional[Callable[[float], None]] = None):
    """Run one law on some runs as one batch; return their METRICS rows and if vectorized."""
    law, scenarios = job
    batch = simulate_batch([s.with_law(law) for s in scenarios], progress)
    return (np.array([[getattr(m, name) for name in METRICS] for m in batch.metrics]),
            batch.vectorized)


def format_study(study: MonteCarlo, name: str, runs: int, plot: Optional[str] = None) -> str:
    """Return the study's summary as the text ``ddt montecarlo`` prints [mm]."""
    way = 'at once' if study.vectorized else 'one by one (not vectorized)'
    lines = [f'{name}: {runs} runs per law {way} in {study.wall_time:.1f} s',
             f'varied: {", ".join(f"{k} {v}" for k, v in study.describe().items())}',
             f'{"law":<7}{"metric":<20}{"mean":>9}{"p50":>9}{"p95":>9}{"max":>9}   [mm]']
    for law, by_metric in study.summary().items():
        for metric, stats in by_metric.items():
            lines.append(f'{law:<7}{metric:<20}' + ''.join(
                f'{1e3 * stats[k]:>9.2f}' for k in ('mean', 'p50', 'p95', 'max')))
    if plot:
        lines.append(f'box plot: {plot}')
    return '\n'.join(lines)
