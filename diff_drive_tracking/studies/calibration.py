"""
Calibrate a paper scenario's disturbance magnitudes against the paper's FF row.

The paper gives no disturbance magnitudes. This search keeps the event structure of the
paper scenarios (a yaw push at 5 s; from 20 s model uncertainty and a second push) and
tries every combination of the magnitudes in :data:`GRID`, running the **FF** law only,
all of them at once (:func:`..core.batch.simulate_batch`).
Candidates are ranked by the worst relative deviation of FF's x and y RMSE from the
paper's FF row; FB and FF+FB play no part in the choice.
"""

from dataclasses import replace
import itertools
from typing import List, Mapping, NamedTuple, Sequence, Tuple

from ..core.batch import simulate_batch
from ..core.disturbance import DisturbanceSchedule, ModelUncertainty, VelocityDisturbance
from ..core.laws import Law
from ..core.scenario import Scenario

FIRST_EVENT = 5.0     # [s] the paper's first disturbance time
SECOND_EVENT = 20.0   # [s] the paper's second disturbance time
PUSH_DURATION = 0.5   # [s]

GRID = {
    'first_push_linear': (0.0, 0.03, 0.06, 0.1),     # [m/s]
    'first_push_angular': (0.0, 0.02, 0.04, 0.06),   # [rad/s]
    'wheel_radius_scale': (1.0, 0.99, 0.98, 0.97),
    'track_width_scale': (1.0, 1.02, 1.04),
    'second_push_angular': (0.0, -0.02, -0.04),      # [rad/s]
}


class Candidate(NamedTuple):
    """One grid point and how close its FF run lands to the paper."""

    deviation: float                  # worst |ours / paper - 1| over x and y
    magnitudes: Tuple[float, ...]     # in the order of GRID
    rmse: Tuple[float, float]         # FF RMSE x, y [m]


def schedule_for(magnitudes: Tuple[float, ...]) -> DisturbanceSchedule:
    """Return the paper-structured disturbance schedule for one grid point."""
    linear, angular, radius, track, second = magnitudes
    # the second push is there also at zero magnitude (it adds nothing then), so that
    # every grid point has the same events and the whole grid runs as one batch
    return DisturbanceSchedule((
        VelocityDisturbance(FIRST_EVENT, PUSH_DURATION, linear, angular),
        ModelUncertainty(SECOND_EVENT, wheel_radius_scale=radius, track_width_scale=track),
        VelocityDisturbance(SECOND_EVENT, PUSH_DURATION, 0.0, second)))


def calibrate(scenario: Scenario, target: Tuple[float, float], *,
              grid: Mapping[str, Sequence[float]] = GRID) -> List[Candidate]:
    """
    Run FF on every grid point and return the candidates, closest to ``target`` first.

    :param scenario: the scenario whose disturbances are replaced
    :param target: the paper's FF RMSE (x, y) [m]
    :param grid: the values to try per magnitude, keyed and ordered as :data:`GRID`
    :return: all candidates, sorted by deviation
    """
    points = list(itertools.product(*grid.values()))
    ff = scenario.with_law(Law.FF)
    runs = simulate_batch([replace(ff, disturbances=schedule_for(magnitudes))
                           for magnitudes in points])
    candidates = []
    for magnitudes, m in zip(points, runs.metrics):
        deviation = max(abs(m.rmse_x / target[0] - 1.0), abs(m.rmse_y / target[1] - 1.0))
        candidates.append(Candidate(deviation, magnitudes, (m.rmse_x, m.rmse_y)))
    return sorted(candidates)


def format_calibration(name: str, target: Tuple[float, float],
                       candidates: Sequence[Candidate]) -> str:
    """Return the ranked candidates as the table ``ddt calibrate`` prints."""
    lines = [f'{name}: FF target x {target[0]:.4f} m, y {target[1]:.4f} m',
             f'{"deviation":>10}  ' + '  '.join(GRID) + '  rmse_x  rmse_y']
    for candidate in candidates:
        values = '  '.join(f'{v:>{len(k)}g}' for k, v in zip(GRID, candidate.magnitudes))
        lines.append(f'{candidate.deviation:>10.3f}  {values}  '
                     f'{candidate.rmse[0]:.4f}  {candidate.rmse[1]:.4f}')
    return '\n'.join(lines)
