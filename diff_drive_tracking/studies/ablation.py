"""
What each real-base feature of the controller is worth: the same scenario with it off.

For every scenario, :func:`ablate` runs the controller as the scenario configures it (the
real-base defaults, for the realistic scenarios), the paper's law as written
(:data:`~..core.defaults.PAPER`), and the defaults with one feature switched off at a
time. Each run reports the RMSE of eq. (17) over the whole run and over the steady state
(after ``STEADY_FROM``) and the heading's RMSE over the whole run (which shows a robot that
tracks the position driving backwards), offline and, with ``nodes``, through the nodes in
lockstep.
"""

from dataclasses import dataclass
import tempfile
from typing import Callable, List, Sequence, Tuple

from .harness import run_in_process
from ..boundary.scenario_file import find_scenario, load_scenario, write_variant
from ..core.defaults import PAPER
from ..core.metrics import STEADY_FROM, tracking_metrics, TrackingMetrics
from ..core.scenario import Scenario
from ..core.simulation import simulate


# (label, the controller keys that make the variant)
VARIANTS: Tuple[Tuple[str, dict], ...] = (
    ('as configured', {}),
    ('paper law', dict(PAPER)),
    ('- speed estimate', {'speed_source': 'odometry'}),
    ('- latency compensation', {'latency_compensation': False}),
    ('- identification', {'actuator_identification': False}),
    ('- integral action', {'integral_time': 0.0}),
    ('- conditional integration', {'integral_band': 100.0}),
    ('- curvature saturation', {'saturation': 'independent'}),
    ('- turn gain', {'turn_gain': 0.0}),
    ('- reference direction', {'direction': 'free'}),
)


@dataclass(frozen=True)
class AblationRow:
    """One run of one variant."""

    scenario: str
    variant: str
    mode: str                 # offline | lockstep
    overall: TrackingMetrics
    steady: TrackingMetrics   # after STEADY_FROM


def _offline(scenario: Scenario) -> Tuple[TrackingMetrics, TrackingMetrics]:
    result = simulate(scenario)
    log = result.log
    steady = tracking_metrics(log.t, log.x, log.y, log.theta, log.x_ref, log.y_ref,
                              log.theta_ref, window_start=STEADY_FROM)
    return result.metrics, steady


def ablate(names: Sequence[str], *, nodes: bool = False,
           progress: Callable[[str], None] = lambda line: None) -> List[AblationRow]:
    """
    Run every variant of every scenario; return the rows, scenario by scenario.

    :param names: scenario files or names
    :param nodes: also run each variant through the nodes in lockstep
    :param progress: called with one line per finished run
    """
    rows = []
    for name in names:
        path = find_scenario(name)
        scenario = load_scenario(path)
        for label, values in VARIANTS:
            overall, steady = _offline(scenario.with_settings(**values))
            rows.append(AblationRow(scenario.name, label, 'offline', overall, steady))
            progress(f'{scenario.name} {label} offline')
            if nodes:
                with tempfile.TemporaryDirectory() as directory:
                    variant = write_variant(path, directory, controller=values)
                    run = run_in_process(variant, events_executor=True, log_level='error',
                                         timeout=10.0 * scenario.duration + 60.0)
                    rows.append(AblationRow(scenario.name, label, 'lockstep', run.metrics,
                                            run.record.metrics(STEADY_FROM)))
                progress(f'{scenario.name} {label} lockstep')
    return rows


def format_rows(rows: Sequence[AblationRow]) -> str:
    """Render the rows as a table, RMSE in millimetres."""
    lines = [f'RMSE of eq. (17) [mm]: whole run, and steady state after {STEADY_FROM:g} s; '
             'RMSE of the heading over the whole run [rad]',
             f'{"scenario":<20}{"controller":<28}{"mode":<10}{"x":>8}{"y":>8}'
             f'{"steady x":>10}{"steady y":>10}{"heading":>9}']
    for r in rows:
        lines.append(f'{r.scenario:<20}{r.variant:<28}{r.mode:<10}'
                     f'{r.overall.rmse_x * 1e3:>8.2f}{r.overall.rmse_y * 1e3:>8.2f}'
                     f'{r.steady.rmse_x * 1e3:>10.2f}{r.steady.rmse_y * 1e3:>10.2f}'
                     f'{r.overall.rmse_heading:>9.3f}')
    return '\n'.join(lines) + '\n'


def default_scenarios() -> List[str]:
    """Return the shipped realistic scenarios."""
    return ['turtlebot_encoders', 'localization_10hz', 'slipping_base', 'turned_round']
