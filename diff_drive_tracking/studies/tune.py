"""
Gain design by search: the gains of a law that track a set of scenarios best.

Every law is tuned by the same procedure, in the space of its own gains (:func:`spaces`):

- ``poles``: the paper's law (``fb``, ``ff_fb``), K of eq. (13) from the closed-loop poles
  per axis (:meth:`..core.laws.Gains.from_poles`): natural frequency and damping;
- ``lqr``: the same K from LQR weights per axis (:meth:`..core.laws.Gains.from_lqr`,
  r = 1: only the ratios of the weights matter): position and velocity weight;
- ``kanayama``: K_x and K_y of :mod:`..core.laws.kanayama`, with K_th a factor times the
  critically damped 2 sqrt(K_y);
- ``lookahead``: the lookahead time of :mod:`..core.laws.pure_pursuit`;
- ``mpc``: the weights of the position error, the heading error and the yaw rate in the
  cost of :mod:`..core.laws.mpc` (the speed's weight 1 sets the scale);
- ``rpp``: the speed, the lookahead time and the least lookahead of
  :mod:`..core.laws.rpp` (Nav2's desired_linear_vel, lookahead_time, min_lookahead_dist;
  everything else at Nav2's defaults).

All candidates of one scenario run as one batch (:func:`..core.batch.simulate_batch`). The
cost of a candidate, averaged over the scenarios, is

    J = rmse_position + effort_weight * effort                         [m]

with rmse_position the RMS distance to the reference (eq. 17 on both axes at once) and
effort the RMS rate of change of the faster wheel's commanded rim speed [m/s^2]: a twitchy
command costs as much as a position error, by ``effort_weight`` [s^2]. A candidate is
admissible only within the base's limits: in at most MAX_OVER_LIMIT of the control periods
may a commanded wheel speed exceed the wheel limit (or its change the wheel acceleration
limit, when the base has one), and every run must stay finite.

Two searches:

- ``grid`` (:func:`tune`): first a grid of two parameters (for the paper's law the same on
  both axes), grown by one step beyond an edge while the best lies on it; then a local
  search around the best, each parameter scaled in turn (for the paper's law both axes
  together, see :data:`BOTH_AXES`; for Kanayama the heading gain as well), repeated around
  each new best until none of its neighbours is better;
- ``tpe`` (:func:`optimize`): Optuna's TPE sampler over the box of the law's space, the
  same budget of points for every law.

Tuned on one scenario, the best gains fit that scenario (its noise decides between
candidates within a tenth of a percent); tuned on a family of randomized scenarios
(:mod:`.family`, ``ddt tune --family``), they fit what the family varies, and
``--held-out`` reports their cost on a family drawn with another seed.
"""

from dataclasses import dataclass, replace
import math
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .pool import chunks, Pool
from ..core.batch import BatchResult, simulate_batch
from ..core.laws import ControllerConfig, Gains, Law, PAPER_LAWS, registry
from ..core.laws.registry import geometric
from ..core.scenario import Scenario

EFFORT_WEIGHT = 1e-3       # [s^2] 1 m/s^2 of RMS wheel acceleration costs as much as 1 mm
MAX_OVER_LIMIT = 0.01      # share of control periods a command may exceed a wheel limit
STEPS = (0.7, 0.85, 1.2, 1.4)   # the local search's factors on one parameter
LOCAL_ROUNDS = 6
EXTEND_ROUNDS = 4
TRIALS = 48                # the optimizer's budget per law: points tried in all
TRIAL_BATCH = 12           # points it proposes at a time (one batch per scenario)
INADMISSIBLE = 1e3         # [m] the cost told to the optimizer of a point beyond a limit

Point = Tuple[float, ...]
# the paper's law: both axes alike, the position gains together, the damping (or velocity
# weight) together. The x and y of the odom frame say nothing of the direction of travel:
# gains that differ between them fit the training trajectory's orientation (tuned apart
# on a figure-eight, a stiffer x than y made the paper's law diverge on turtlebot_encoders)
BOTH_AXES = ((0, 2), (1, 3))


@dataclass(frozen=True)
class Space:
    """The gains of one law as a search space (see the module doc)."""

    name: str
    names: Tuple[str, ...]             # the controller parameters a point sets
    first: Tuple[float, ...]           # the grid of the first parameter
    second: Tuple[float, ...]          # and of the second ((None,) without one)
    point: Callable[[float, Optional[float]], Point]    # grid values -> point
    config: Callable[[ControllerConfig, Point], ControllerConfig]
    own: Callable[[ControllerConfig], Point]            # a config's gains as a point
    moves: Tuple[Tuple[int, ...], ...]  # the local search: which entries scale together
    fixed: Tuple[Tuple[str, object], ...] = ()          # parameters set besides the point
    # the optimizer's search box: (name, low, high) of each free value, sampled on a log
    # scale, and how they make a point (for the paper's law both axes alike)
    box: Tuple[Tuple[str, float, float], ...] = ()
    from_box: Optional[Callable[..., Point]] = None

    def parameters(self, point: Point) -> Dict[str, object]:
        """Return the controller parameters, name to value, that give ``point``."""
        return {**dict(self.fixed), **dict(zip(self.names, point))}


def _poles_config(c: ControllerConfig, p: Point) -> ControllerConfig:
    return replace(c, gains=Gains.from_poles(*p))


def _lqr_config(c: ControllerConfig, p: Point) -> ControllerConfig:
    return replace(c, gains=Gains.from_lqr(p[0], p[1], 1.0, p[2], p[3], 1.0))


def _poles_of(c: ControllerConfig) -> Point:
    g = c.gains
    wn_x, wn_y = math.sqrt(g.k1), math.sqrt(g.k3)
    return (wn_x, g.k2 / (2.0 * wn_x), wn_y, g.k4 / (2.0 * wn_y))


def _lqr_of(c: ControllerConfig) -> Point:
    # r = 1: q_p = k1^2, q_v = k2^2 - 2 k1 (below 0 the gains are no LQR solution)
    g = c.gains
    return (g.k1 ** 2, g.k2 ** 2 - 2.0 * g.k1, g.k3 ** 2, g.k4 ** 2 - 2.0 * g.k3)


def _law_space(plugin: registry.LawPlugin) -> Space:
    """Return the space of a law's own parameters (its plugin's :attr:`tuned`)."""
    names, own = plugin.tuned, plugin.space

    def configured(c: ControllerConfig, point: Point) -> ControllerConfig:
        start = c.parameters if isinstance(c.parameters, plugin.parameters) \
            else plugin.defaults()
        return replace(c, parameters=replace(start, **dict(zip(names, point))))

    return Space(own.name, tuple(f'{plugin.name}.{name}' for name in names), own.first,
                 own.second, own.point, configured,
                 lambda c: tuple(getattr(c.parameters, name) for name in names), own.moves,
                 (), own.box, own.from_box)


PAPER_SPACES: Dict[str, Space] = {
    'poles': Space(
        'poles', ('natural_frequency_x', 'damping_x', 'natural_frequency_y', 'damping_y'),
        geometric(0.5, 8.0, 9), (0.5, 0.7, 1.0, 1.4, 2.0, 3.0, 5.0),
        lambda a, b: (a, b, a, b), _poles_config, _poles_of, BOTH_AXES,
        (('gain_source', 'poles'),),
        (('natural_frequency', 0.5, 8.0), ('damping', 0.5, 5.0)), lambda a, b: (a, b, a, b)),
    'lqr': Space(
        'lqr', ('lqr_q_position_x', 'lqr_q_velocity_x', 'lqr_q_position_y',
                'lqr_q_velocity_y'),
        geometric(0.1, 1000.0, 9), (0.0, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0),
        lambda a, b: (a, b, a, b), _lqr_config, _lqr_of, BOTH_AXES,
        (('gain_source', 'lqr'), ('lqr_r_x', 1.0), ('lqr_r_y', 1.0)),
        (('q_position', 0.1, 1000.0), ('q_velocity', 0.01, 100.0)), lambda a, b: (a, b, a, b)),
}


def spaces() -> Dict[str, Space]:
    """Return every search space by name: the paper's law's two and each law's own."""
    return {**PAPER_SPACES, **{p.space.name: _law_space(p) for p in registry.plugins()
                               if p.space is not None}}


def space_for(law: Law, requested: Optional[str] = None) -> Space:
    """
    Return the search space of ``law``: poles (or lqr) for the paper's law, its own else.

    :raises ValueError: for a law without gains, or a space that is not the law's
    """
    plugin = registry.plugin(law)
    if law is Law.FF:
        msg = f'law {law.value} has no gains to tune (K of eq. 13 is feedback)'
        raise ValueError(msg)
    if law in PAPER_LAWS:
        allowed: Tuple[str, ...] = tuple(PAPER_SPACES)
    elif plugin.space is not None:
        allowed = (plugin.space.name,)
    else:
        msg = f'law {law.value} has no tuning space'
        raise ValueError(msg)
    name = requested or allowed[0]
    if name not in allowed:
        msg = f'law {law.value} is tuned in {" or ".join(allowed)}, not {name}'
        raise ValueError(msg)
    return spaces()[name]


@dataclass(frozen=True)
class Candidate:
    """One point of the search and how it did over the scenarios."""

    parameters: Point         # the space's values
    config: ControllerConfig  # the first scenario's controller with them
    cost: float               # [m] J, mean over the scenarios (inf: not admissible)
    rmse_position: float      # [m] mean over the scenarios
    effort: float             # [m/s^2] mean over the scenarios
    over_limit: float         # largest share of periods beyond a wheel limit
    admissible: bool

    @property
    def gains(self) -> Tuple[float, ...]:
        """Return the law's gains as it uses them (K of eq. 13 for the paper's law)."""
        c = self.config
        if c.law in PAPER_LAWS:
            return (c.gains.k1, c.gains.k2, c.gains.k3, c.gains.k4)
        return tuple(getattr(c.parameters, name) for name in registry.plugin(c.law).tuned)

    def as_dict(self, space: Space) -> Dict[str, object]:
        """Return the candidate as a flat dict (JSON)."""
        return {**space.parameters(self.parameters), 'gains': list(self.gains),
                'cost': self.cost, 'rmse_position': self.rmse_position,
                'effort': self.effort, 'over_limit': self.over_limit,
                'admissible': self.admissible}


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


def _scores(job) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run the points of one scenario as one batch: RMSE, effort and share beyond a limit."""
    scenario, space_name, points = job
    space = spaces()[space_name]
    batch = simulate_batch([replace(scenario, controller=space.config(scenario.controller, p))
                            for p in points])
    effort, share = command_effort(batch, scenario)
    return np.array([m.rmse_position for m in batch.metrics]), effort, share


def evaluate(scenarios: Sequence[Scenario], space: Space, points: Sequence[Point], *,
             effort_weight: float = EFFORT_WEIGHT,
             pool: Optional[Pool] = None) -> List[Candidate]:
    """
    Run every point on every scenario (a batch per scenario) and score it.

    :param pool: where the batches run (:class:`.pool.Pool`); with several workers each
        scenario's points are split into one batch per worker (the same numbers)
    """
    rmse = np.zeros((len(scenarios), len(points)))
    effort, share = np.zeros_like(rmse), np.zeros_like(rmse)
    finite = np.ones(len(points), dtype=bool)
    parts = 1 if pool is None else -(-pool.width // len(scenarios))
    pieces = chunks(list(points), parts)
    work = [(scenario, space.name, piece) for scenario in scenarios for piece in pieces]
    done = [_scores(job) for job in work] if pool is None else pool.run(_scores, work)
    scores = [tuple(np.concatenate(column) for column in
                    zip(*done[k * len(pieces):(k + 1) * len(pieces)]))
              for k in range(len(scenarios))]
    for i, (r, e, sh) in enumerate(scores):
        rmse[i], effort[i], share[i] = r, e, sh
        finite &= np.isfinite(rmse[i]) & np.isfinite(effort[i])
    mean_rmse, mean_effort = rmse.mean(axis=0), effort.mean(axis=0)
    worst = share.max(axis=0)
    out = []
    for j, point in enumerate(points):
        admissible = bool(finite[j] and worst[j] <= MAX_OVER_LIMIT)
        cost = float(mean_rmse[j] + effort_weight * mean_effort[j]) if admissible else math.inf
        out.append(Candidate(tuple(float(v) for v in point),
                             space.config(scenarios[0].controller, point), cost,
                             float(mean_rmse[j]), float(mean_effort[j]), float(worst[j]),
                             admissible))
    return out


@dataclass(frozen=True)
class Tuning:
    """A finished search: every candidate, best first, and the scenarios' own gains."""

    space: Space
    law: Law
    candidates: Tuple[Candidate, ...]     # sorted by cost
    baseline: Candidate                   # the gains the first scenario comes with

    @property
    def best(self) -> Candidate:
        """Return the cheapest admissible candidate."""
        return self.candidates[0]


def tune(scenarios: Sequence[Scenario], law: Law, space: Optional[str] = None, *,
         effort_weight: float = EFFORT_WEIGHT, pool: Optional[Pool] = None) -> Tuning:
    """
    Search the gains of ``law`` that minimize J over ``scenarios`` (see the module doc).

    :param space: poles or lqr for the paper's law; None: the law's own (poles for it)
    :raises ValueError: for a law without gains, a space not the law's, no scenario, or no
        admissible candidate
    """
    chosen = space_for(law, space)
    if not scenarios:
        msg = 'tuning needs at least one scenario'
        raise ValueError(msg)
    runs = [s.with_law(law) for s in scenarios]
    found = _grid(runs, chosen, list(chosen.first), list(chosen.second), effort_weight, pool)
    best = min(found, key=lambda c: c.cost)
    if not best.admissible:
        msg = ('no candidate of the search stays within the wheel limits on every '
               'scenario; lower the reference speed or raise the limits')
        raise ValueError(msg)
    seen = {c.parameters for c in found}
    for _ in range(LOCAL_ROUNDS):
        around = []
        for move in chosen.moves:
            for factor in STEPS:
                point = tuple(v * factor if i in move else v
                              for i, v in enumerate(best.parameters))
                if point not in seen:
                    around.append(point)
                    seen.add(point)
        if not around:
            break
        found += evaluate(runs, chosen, around, effort_weight=effort_weight, pool=pool)
        previous, best = best, min(found, key=lambda c: c.cost)
        if best is previous:
            break
    baseline = evaluate(runs, chosen, [chosen.own(runs[0].controller)],
                        effort_weight=effort_weight, pool=pool)[0]
    ranked = tuple(sorted(found, key=lambda c: (c.cost, c.parameters)))
    return Tuning(chosen, law, ranked, baseline)


def optimize(scenarios: Sequence[Scenario], law: Law, space: Optional[str] = None, *,
             trials: int = TRIALS, batch: int = TRIAL_BATCH, seed: int = 0,
             effort_weight: float = EFFORT_WEIGHT, pool: Optional[Pool] = None) -> Tuning:
    """
    Search the gains of ``law`` with Optuna's TPE sampler, ``trials`` points in all.

    The sampler proposes ``batch`` points at a time (a constant liar keeps them apart), which
    run as one batch per scenario; each point is told its cost J (module doc), and the
    sampler's next points follow. Every law gets the same number of trials, in the box of
    its own space (:attr:`Space.box`, log scales). The sampler is seeded: the same seed,
    scenarios and budget give the same search.

    :raises ValueError: as :func:`tune`, or for a budget below one batch
    """
    import optuna
    chosen = space_for(law, space)
    if not scenarios:
        msg = 'tuning needs at least one scenario'
        raise ValueError(msg)
    if not (1 <= batch <= trials):
        msg = (f'the TPE sampler proposes {batch} points at a time: give at least {batch} '
               f'trials (and a batch of at least 1), got {trials}')
        raise ValueError(msg)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=batch,
                                         constant_liar=True)
    study = optuna.create_study(direction='minimize', sampler=sampler)
    runs = [s.with_law(law) for s in scenarios]
    found: List[Candidate] = []
    while len(found) < trials:
        asked = [study.ask() for _ in range(min(batch, trials - len(found)))]
        points = [chosen.from_box(*(t.suggest_float(name, low, high, log=True)
                                    for name, low, high in chosen.box)) for t in asked]
        scored = evaluate(runs, chosen, points, effort_weight=effort_weight, pool=pool)
        for trial, candidate in zip(asked, scored):
            study.tell(trial, candidate.cost if candidate.admissible else INADMISSIBLE)
        found += scored
    if not any(c.admissible for c in found):
        msg = ('no candidate of the search stays within the wheel limits on every '
               'scenario; lower the reference speed or raise the limits')
        raise ValueError(msg)
    baseline = evaluate(runs, chosen, [chosen.own(runs[0].controller)],
                        effort_weight=effort_weight, pool=pool)[0]
    ranked = tuple(sorted(found, key=lambda c: (c.cost, c.parameters)))
    return Tuning(chosen, law, ranked, baseline)


def held_out_costs(tuning: Tuning, scenarios: Sequence[Scenario], *,
                   effort_weight: float = EFFORT_WEIGHT,
                   pool: Optional[Pool] = None) -> Tuple[Candidate, Candidate]:
    """Return the best and the baseline candidate of ``tuning`` scored on other scenarios."""
    runs = [s.with_law(tuning.law) for s in scenarios]
    best, baseline = evaluate(runs, tuning.space,
                              [tuning.best.parameters, tuning.baseline.parameters],
                              effort_weight=effort_weight, pool=pool)
    return best, baseline


def _grid(runs: Sequence[Scenario], space: Space, first: List[float], second: List,
          effort_weight: float, pool: Optional[Pool] = None) -> List[Candidate]:
    """
    Evaluate the grid of the space's two parameters, grown where its best lies on an edge.

    An edge of the grid is no optimum: while the best lies on the top of either list (or
    the bottom of the first), that list grows by one more step of its spacing in that
    direction (at most EXTEND_ROUNDS times).
    """
    found: List[Candidate] = []
    pair_of: Dict[Point, Tuple[float, Optional[float]]] = {}
    for _ in range(EXTEND_ROUNDS + 1):
        pairs = [(a, b) for a in first for b in second
                 if space.point(a, b) not in pair_of]
        if not pairs:
            break
        points = [space.point(a, b) for a, b in pairs]
        pair_of.update(zip(points, pairs))
        found += evaluate(runs, space, points, effort_weight=effort_weight, pool=pool)
        best = min(found, key=lambda c: c.cost)
        if not best.admissible:
            break
        a, b = pair_of[best.parameters]
        grown = False
        if a == first[-1]:
            first.append(first[-1] * first[-1] / first[-2])
            grown = True
        elif a == first[0]:
            first.insert(0, first[0] * first[0] / first[1])
            grown = True
        if b is not None and b == second[-1]:
            second.append(second[-1] * second[-1] / second[-2])
            grown = True
        if not grown:
            break
    return found


def parameter_snippet(tuning: Tuning, command: Optional[str] = None) -> str:
    """Return the best gains as the controller's parameter YAML (config/controller.yaml)."""
    best = tuning.best
    lines = [f'# {command}'] if command else []
    lines += [f'# cost {1e3 * best.cost:.3f} mm against {1e3 * tuning.baseline.cost:.3f} mm '
              f'with the scenario gains',
              '/**/controller:', '  ros__parameters:', f'    law: {tuning.law.value}']
    for name, value in tuning.space.parameters(best.parameters).items():
        lines.append(f'    {name}: {value:.6g}' if isinstance(value, float)
                     else f'    {name}: {value}')
    return '\n'.join(lines)


def format_tuning(tuning: Tuning, scenarios: Sequence[Scenario], *, effort_weight: float,
                  top: int, held_out: Optional[Dict] = None, command: str = 'ddt tune') -> str:
    """Return the tuning as the text ``ddt tune`` prints: ranked candidates, the snippet."""
    space, law = tuning.space, tuning.law
    names = [name.replace('natural_frequency', 'wn').replace('damping', 'zeta')
             .replace('lqr_q_', 'q').replace('kanayama.', '').replace('_time', '')
             for name in space.names]
    width = max(10, *(len(n) + 2 for n in names))
    on = (f'{len(scenarios)} scenarios ({", ".join(s.name for s in scenarios[:3])}, ...)'
          if len(scenarios) > 4 else ', '.join(s.name for s in scenarios))
    lines = [f'{len(tuning.candidates)} candidates of law {law.value} on {on}; cost = '
             f'rmse_position + {effort_weight:g} s^2 x effort [m/s^2]',
             f'{"rank":>4} ' + ''.join(f'{n:>{width}}' for n in names) +
             f'{"cost mm":>9}{"rmse mm":>9}{"effort":>8}{"over":>6}   gains']

    def row(rank: str, c) -> str:
        return (f'{rank:>4} ' + ''.join(f'{v:>{width}.3g}' for v in c.parameters) +
                f'{1e3 * c.cost:>9.3f}{1e3 * c.rmse_position:>9.3f}{c.effort:>8.3f}'
                f'{100 * c.over_limit:>5.1f}%   ' + ', '.join(f'{k:.3g}' for k in c.gains))
    for rank, candidate in enumerate(tuning.candidates[:top], start=1):
        lines.append(row(str(rank), candidate))
    lines.append(row('own', tuning.baseline) + '   (the scenario gains)')
    if held_out is not None:
        lines.append(f'held-out family ({held_out["scenarios"]} scenarios, seed '
                     f'{held_out["seed"]}): cost {1e3 * held_out["best"]["cost"]:.3f} mm with '
                     f'the best, {1e3 * held_out["baseline"]["cost"]:.3f} mm with the scenario '
                     f'gains (training: {1e3 * tuning.best.cost:.3f} and '
                     f'{1e3 * tuning.baseline.cost:.3f} mm)')
    lines += ['', parameter_snippet(tuning, command)]
    return '\n'.join(lines)
