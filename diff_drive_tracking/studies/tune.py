"""
Gain design by search: the poles, or the LQR weights, that track a set of scenarios best.

Every candidate gives K of eq. (13), either from closed-loop poles per axis
(:meth:`..core.laws.Gains.from_poles`) or from LQR weights per axis
(:meth:`..core.laws.Gains.from_lqr`, r = 1: only the ratios of the weights matter). All
candidates of one scenario run as one batch (:func:`..core.batch.simulate_batch`). The
cost of a candidate, averaged over the scenarios, is

    J = rmse_position + effort_weight * effort                         [m]

with rmse_position the RMS distance to the reference (eq. 17 on both axes at once) and
effort the RMS rate of change of the faster wheel's commanded rim speed [m/s^2]: a twitchy
command costs as much as a position error, by ``effort_weight`` [s^2]. A candidate is
admissible only within the base's limits: in at most MAX_OVER_LIMIT of the control periods
may a commanded wheel speed exceed the wheel limit (or its change the wheel acceleration
limit, when the base has one), and every run must stay finite.

The search has two stages. First a grid shared by both axes (natural frequency and damping,
or position and velocity weight), grown beyond its edge while the best lies there; then,
around the best of it, the position gain of each axis on its own (the x axis acts along
the odom frame's x, which a trajectory may use differently from y), repeated around the
new best while it lies on the edge.
"""

from dataclasses import dataclass, replace
import math
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..core.batch import BatchResult, simulate_batch
from ..core.laws import Gains, Law
from ..core.scenario import Scenario

SPACES = ('poles', 'lqr')
EFFORT_WEIGHT = 1e-3       # [s^2] 1 m/s^2 of RMS wheel acceleration costs as much as 1 mm
MAX_OVER_LIMIT = 0.01      # share of control periods a command may exceed a wheel limit
# stage 1: both axes alike
FREQUENCIES = tuple(float(f) for f in np.geomspace(0.5, 8.0, 9))    # [rad/s]
DAMPINGS = (0.5, 0.7, 1.0, 1.4, 2.0, 3.0, 5.0)
POSITION_WEIGHTS = tuple(float(q) for q in np.geomspace(0.1, 1000.0, 9))   # q_p / r
VELOCITY_WEIGHTS = (0.0, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0)                           # q_v / r
# stage 2: each axis around the best
REFINE = (0.7, 0.85, 1.0, 1.2, 1.4)
REFINE_ROUNDS = 4
EXTEND_ROUNDS = 4


@dataclass(frozen=True)
class Candidate:
    """One point of the search and how it did over the scenarios."""

    parameters: Tuple[float, float, float, float]   # (a_x, b_x, a_y, b_y): wn, zeta or q_p, q_v
    gains: Gains
    cost: float               # [m] J, mean over the scenarios (inf: not admissible)
    rmse_position: float      # [m] mean over the scenarios
    effort: float             # [m/s^2] mean over the scenarios
    over_limit: float         # largest share of periods beyond a wheel limit
    admissible: bool

    def as_dict(self, space: str) -> Dict[str, float]:
        """Return the candidate as a flat dict (JSON)."""
        names = _names(space)
        return {**dict(zip(names, self.parameters)), 'k1': self.gains.k1,
                'k2': self.gains.k2, 'k3': self.gains.k3, 'k4': self.gains.k4,
                'cost': self.cost, 'rmse_position': self.rmse_position,
                'effort': self.effort, 'over_limit': self.over_limit,
                'admissible': self.admissible}


def _names(space: str) -> Tuple[str, str, str, str]:
    if space == 'poles':
        return ('natural_frequency_x', 'damping_x', 'natural_frequency_y', 'damping_y')
    return ('lqr_q_position_x', 'lqr_q_velocity_x', 'lqr_q_position_y', 'lqr_q_velocity_y')


def gains_of(space: str, parameters: Sequence[float]) -> Gains:
    """Return K for one point of the search space."""
    a_x, b_x, a_y, b_y = parameters
    if space == 'poles':
        return Gains.from_poles(a_x, b_x, a_y, b_y)
    return Gains.from_lqr(a_x, b_x, 1.0, a_y, b_y, 1.0)


def command_effort(batch: BatchResult, scenario: Scenario) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return per run the effort [m/s^2] and the share of periods beyond a wheel limit.

    The effort is the RMS rate of the faster wheel's commanded rim speed; a period is beyond
    a limit when its commanded wheel speed exceeds max_wheel_speed (1e-9 of slack), or its
    change max_wheel_acceleration.
    """
    g, log = scenario.robot, batch.log
    half = 0.5 * g.track_width * log.omega_cmd
    left, right = (log.v_cmd - half) / g.wheel_radius, (log.v_cmd + half) / g.wheel_radius
    dt = scenario.control_period
    rates = np.maximum(np.abs(np.diff(left, axis=1)), np.abs(np.diff(right, axis=1))) / dt
    effort = g.wheel_radius * np.sqrt(np.mean(rates ** 2, axis=1))
    over = np.maximum(np.abs(left), np.abs(right)) > g.max_wheel_speed * (1.0 + 1e-9)
    share = over.mean(axis=1)
    limit = scenario.actuators.max_wheel_acceleration
    if math.isfinite(limit):
        share = np.maximum(share, (rates > limit * (1.0 + 1e-9)).mean(axis=1))
    return effort, share


def evaluate(scenarios: Sequence[Scenario], points: Sequence[Tuple[float, float, float, float]],
             gains: Sequence[Gains], *, effort_weight: float = EFFORT_WEIGHT
             ) -> List[Candidate]:
    """Run every candidate's gains on every scenario (a batch per scenario); score them."""
    rmse = np.zeros((len(scenarios), len(points)))
    effort, share = np.zeros_like(rmse), np.zeros_like(rmse)
    finite = np.ones(len(points), dtype=bool)
    for i, scenario in enumerate(scenarios):
        batch = simulate_batch([replace(scenario, controller=replace(scenario.controller,
                                                                     gains=k))
                                for k in gains])
        rmse[i] = [m.rmse_position for m in batch.metrics]
        effort[i], share[i] = command_effort(batch, scenario)
        finite &= np.isfinite(rmse[i]) & np.isfinite(effort[i])
    mean_rmse, mean_effort = rmse.mean(axis=0), effort.mean(axis=0)
    worst = share.max(axis=0)
    out = []
    for j, point in enumerate(points):
        admissible = bool(finite[j] and worst[j] <= MAX_OVER_LIMIT)
        cost = float(mean_rmse[j] + effort_weight * mean_effort[j]) if admissible else math.inf
        out.append(Candidate(tuple(float(v) for v in point), gains[j], cost,
                             float(mean_rmse[j]), float(mean_effort[j]), float(worst[j]),
                             admissible))
    return out


@dataclass(frozen=True)
class Tuning:
    """A finished search: every candidate, best first, and the scenarios' own gains."""

    space: str
    law: Law
    candidates: Tuple[Candidate, ...]     # sorted by cost
    baseline: Candidate                   # the gains the first scenario comes with

    @property
    def best(self) -> Candidate:
        """Return the cheapest admissible candidate."""
        return self.candidates[0]


def tune(scenarios: Sequence[Scenario], law: Law, space: str = 'poles', *,
         effort_weight: float = EFFORT_WEIGHT) -> Tuning:
    """
    Search the gains of ``law`` that minimize J over ``scenarios`` (see the module doc).

    :raises ValueError: for an unknown space, no scenario, or no admissible candidate
    """
    if space not in SPACES:
        msg = f'space must be one of {", ".join(SPACES)}, got {space!r}'
        raise ValueError(msg)
    if not scenarios:
        msg = 'tuning needs at least one scenario'
        raise ValueError(msg)
    runs = [s.with_law(law) for s in scenarios]
    first, second = (FREQUENCIES, DAMPINGS) if space == 'poles' else \
        (POSITION_WEIGHTS, VELOCITY_WEIGHTS)
    found = _shared_grid(runs, space, list(first), list(second), effort_weight)
    best = min(found, key=lambda c: c.cost)
    if not best.admissible:
        msg = ('no candidate of the search stays within the wheel limits on every '
               'scenario; lower the reference speed or raise the limits')
        raise ValueError(msg)
    # each axis on its own: the position gain of x and of y scaled by REFINE (the
    # frequency, or the square root of the position weight), again around the best while
    # the best lies on the edge of the last refinement (at most REFINE_ROUNDS times)
    seen = {c.parameters for c in found}
    for _ in range(REFINE_ROUNDS):
        a_x, b_x, a_y, b_y = best.parameters
        power = 1 if space == 'poles' else 2
        axes = [(a_x * fx ** power, b_x, a_y * fy ** power, b_y)
                for fx in REFINE for fy in REFINE]
        axes = [p for p in axes if p not in seen]
        seen.update(axes)
        found += evaluate(runs, axes, [gains_of(space, p) for p in axes],
                          effort_weight=effort_weight)
        previous, best = best, min(found, key=lambda c: c.cost)
        edge = {a_x * REFINE[i] ** power for i in (0, -1)} | \
            {a_y * REFINE[i] ** power for i in (0, -1)}
        if best is previous or not ({best.parameters[0], best.parameters[2]} & edge):
            break
    baseline = _baseline(runs, space, effort_weight)
    ranked = tuple(sorted(found, key=lambda c: (c.cost, c.parameters)))
    return Tuning(space, law, ranked, baseline)


def _shared_grid(runs: Sequence[Scenario], space: str, first: List[float],
                 second: List[float], effort_weight: float) -> List[Candidate]:
    """
    Evaluate the grid shared by both axes, grown where its best lies on an edge.

    An edge of the grid is no optimum: while the best lies on the top of either list (or
    the bottom of the first), that list grows by one more step of its spacing in that
    direction (at most EXTEND_ROUNDS times).
    """
    found: List[Candidate] = []
    seen = set()
    for _ in range(EXTEND_ROUNDS + 1):
        points = [(a, b, a, b) for a in first for b in second if (a, b) not in seen]
        seen.update((a, b) for a, b, _, _ in points)
        if not points:
            break
        found += evaluate(runs, points, [gains_of(space, p) for p in points],
                          effort_weight=effort_weight)
        best = min(found, key=lambda c: c.cost)
        if not best.admissible:
            break
        a, b = best.parameters[:2]
        grown = False
        if a == first[-1]:
            first.append(first[-1] * first[-1] / first[-2])
            grown = True
        elif a == first[0]:
            first.insert(0, first[0] * first[0] / first[1])
            grown = True
        if b == second[-1]:
            second.append(second[-1] * second[-1] / second[-2])
            grown = True
        if not grown:
            break
    return found


def _baseline(runs: Sequence[Scenario], space: str, effort_weight: float) -> Candidate:
    """Score the gains the first scenario comes with, named in the search's terms."""
    gains = runs[0].controller.gains
    # as poles (k1 = wn^2, k2 = 2 zeta wn) or as LQR weights with r = 1 (q_p = k1^2,
    # q_v = k2^2 - 2 k1; below 0 the gains are no LQR solution)
    if space == 'poles':
        wn_x, wn_y = math.sqrt(gains.k1), math.sqrt(gains.k3)
        point = (wn_x, gains.k2 / (2 * wn_x), wn_y, gains.k4 / (2 * wn_y))
    else:
        point = (gains.k1 ** 2, gains.k2 ** 2 - 2 * gains.k1,
                 gains.k3 ** 2, gains.k4 ** 2 - 2 * gains.k3)
    return evaluate(runs, [point], [gains], effort_weight=effort_weight)[0]


def parameter_snippet(tuning: Tuning, command: Optional[str] = None) -> str:
    """Return the best gains as the controller's parameter YAML (config/controller.yaml)."""
    best = tuning.best
    names = _names(tuning.space)
    lines = []
    if command:
        lines.append(f'# {command}')
    lines += [f'# cost {1e3 * best.cost:.3f} mm against {1e3 * tuning.baseline.cost:.3f} mm '
              f'with the scenario gains; K = ({best.gains.k1:.4g}, {best.gains.k2:.4g}, '
              f'{best.gains.k3:.4g}, {best.gains.k4:.4g})',
              '/**/controller:', '  ros__parameters:',
              f'    law: {tuning.law.value}', f'    gain_source: {tuning.space}']
    lines += [f'    {name}: {value:.6g}' for name, value in zip(names, best.parameters)]
    if tuning.space == 'lqr':
        lines += ['    lqr_r_x: 1.0', '    lqr_r_y: 1.0']
    return '\n'.join(lines)
