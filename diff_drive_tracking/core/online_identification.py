"""
The base's dead time and lag identified while the controller tracks (``actuator_identification``).

The model and the comparison are those of :mod:`.identification`: per axis the base follows
its command after a dead time d through a first-order lag tau, with a gain K, and what the
odometry shows is the displacement over a window of 0.1 s (the distance along the heading,
the heading change), set against the integral of the lagged command over the same stretch.
Here the fit is kept up to date as the run goes instead of made once: for every pair of a
grid of dead times (0 to MAX_DEAD_TIME) and lags (0 to MAX_TIME_CONSTANT), each axis keeps
the three sums of the least-squares fit of its gain (sum y^2, sum y m, sum m^2 over the
windows, exponentially forgotten over MEMORY), so the cost of each pair,
sum y^2 - (sum y m)^2 / sum m^2, is known at any time. The estimate is the least of a
quadratic surface through the cost about the grid's least (dead time and lag are found
together: their errors trade off), and the surface's curvature against the residual gives
its uncertainty. Windows that no command explains (a kick, a re-localization) are left out.

What the latency compensation is given moves slowly and stays within bounds:

- an axis counts once its estimate says something: the model explains most of what the
  odometry shows, and the dead time and the lag are known to MAX_DEAD_TIME_STD and
  MAX_TIME_CONSTANT_STD (on a straight line the yaw rate never changes and explains
  nothing; a smooth command pins down no dead time);
- the values in force start at the configured ones, and those stay the prior: the target
  is the estimate (the axes that count combined by the inverse of their variances) combined
  with the configured values, each weighed by the inverse of its variance, the configured
  ones with a spread of PRIOR_DEAD_TIME_STD and PRIOR_TIME_CONSTANT_STD; an estimate as
  uncertain as that moves the values half way to it, a sharp one all the way;
- they move towards the target at most DEAD_TIME_RATE and TIME_CONSTANT_RATE per second,
  a little at every odometry message (the target is worked out every UPDATE_PERIOD);
- within [0, MAX_DEAD_TIME] and [0, MAX_TIME_CONSTANT].

The gain of each axis (what the odometry reports of a command held long enough: 1 for
wheel odometry, the slip where the odometry's twist is the ground's) goes to the
prediction as well, from 1 at GAIN_RATE per second within [MIN_GAIN, MAX_GAIN], once the
model explains most of what the odometry shows.

On a reference that excites nothing (a circle at constant speed, after its start) every
pair explains the odometry alike, the estimate's uncertainty is large and the values stay
where they are. The work is done every
UPDATE_PERIOD of odometry time on what came since, with the odometry taken at most every
MIN_SPACING: its cost per second is the same at 50 Hz and at 1 kHz.
"""

import functools
import math
from typing import List, NamedTuple, Optional, Tuple

import numpy as np

from .identification import WINDOW
from .model import wrap_angle

# [s] the grid of dead times; it reaches below 0 so that a least at 0 lies inside it, and
# the parabola about it puts it there (the values in force never go below 0)
DEAD_TIMES = np.arange(-0.04, 0.3001, 0.02)
AHEAD = -float(DEAD_TIMES[0])     # [s] a window is taken once commands came this long after
TIME_CONSTANTS = np.array([0.0, 0.02, 0.04, 0.07, 0.1, 0.14, 0.2, 0.28, 0.38,
                           0.5])                  # [s] the grid of lags
MAX_DEAD_TIME = float(DEAD_TIMES[-1])             # [s] the bounds of the values in force
MIN_DEAD_TIME = 0.0
MAX_TIME_CONSTANT = float(TIME_CONSTANTS[-1])     # [s]
MEMORY = 60.0                 # [s] the sums forget with this time constant
UPDATE_PERIOD = 0.5           # [s] of odometry stamps between two updates
MIN_SPACING = 0.019           # [s] odometry kept at most every this long (about 50 Hz)
# [s] stamps this close count as one instant: the node's clock starts anywhere and rounds
# to the nanosecond, the offline runner's starts at 0, and the same run takes the same
# decisions (an update at 0.5 s, a window once the commands reach it) on both
SAME_INSTANT = 1e-6
CHUNK = 32                    # commands taken in at once
PRIOR_DEAD_TIME_STD = 0.05    # [s] how far off the configured values may be, as a prior
PRIOR_TIME_CONSTANT_STD = 0.1  # [s]
MIN_WINDOWS = 100             # an axis's estimate counts once the sums hold this many
MIN_FIT = 0.5                 # windows (2 s), the model explains this share of them,
MIN_MOTION = (1e-4, 1e-3)     # [m, rad] whose spread is at least this (a speed that varied),
MAX_DEAD_TIME_STD = 0.03      # [s] and the dead time and the lag are known this well
MAX_TIME_CONSTANT_STD = 0.05  # [s] (or to MAX_TIME_CONSTANT_SHARE of the lag, when more)
MAX_TIME_CONSTANT_SHARE = 0.3
DEAD_TIME_RATE = 0.05         # [s/s] the values in force move at most this fast
TIME_CONSTANT_RATE = 0.1      # [s/s]
GAIN_RATE = 0.2               # [1/s]
MIN_GAIN, MAX_GAIN = 0.5, 2.0   # the bounds of the gains in force
MIN_GAIN_FIT = 0.75           # a gain counts once the model explains this of the sum y^2
OUTLIER = 6.0                 # windows beyond this many residual deviations are left out
HISTORY = MAX_DEAD_TIME + 2.0 * WINDOW + 0.5   # [s] commands kept for the windows
MAX_WAITING = 500             # odometry samples kept at most for windows to come
AXES = np.arange(2)
TINY = 1e-300
# 1 / tau, with tau 0 as 1e-12 s: x then takes each command at once, and exp(-0 / tau) = 1
INVERSE_TIME_CONSTANTS = 1.0 / np.maximum(TIME_CONSTANTS, 1e-12)


class AxisEstimate(NamedTuple):
    """What one axis's sums say now."""

    dead_time: float           # [s]
    dead_time_std: float
    time_constant: float       # [s]
    time_constant_std: float
    gain: float
    fit: float                 # the share of the displacements' variance explained
    usable: bool               # enough windows, and an uncertainty to weigh it by


def _refined(cost: np.ndarray, j: int, i: int, variance: float
             ) -> Tuple[Tuple[float, float], Tuple[float, float]]:
    """
    Return the least of a quadratic surface through the cost about grid point (j, i).

    The surface c + b . e + e' A e (e the offset from the point in dead time and lag) is
    fitted to the 3 x 3 grid points about (j, i), moved inwards at an edge of the grid, so
    that a dead time and a lag that trade off against each other (the cost's valley runs
    across the grid) are found together. The uncertainties are those of a least-squares fit
    whose cost has that curvature: the residual variance times A^-1. Where the surface is
    no bowl, or its least lies outside the block (the grid's least at an edge, where the
    cost is no bowl), the least along each axis alone, within the three points about it.

    :return: (dead time, lag) [s] and their standard uncertainties [s]
    """
    j0 = min(max(j - 1, 0), len(DEAD_TIMES) - 3)        # the 3 x 3 block, inside the grid
    i0 = min(max(i - 1, 0), len(TIME_CONSTANTS) - 3)
    c = _surface(j0, i0, j, i) @ cost[j0:j0 + 3, i0:i0 + 3].ravel()
    a, b, d = c[3], 0.5 * c[4], c[5]                   # the curvature [[a, b], [b, d]]
    det = a * d - b * b
    if a > 0.0 and det > 0.0:
        g0, g1 = -0.5 * c[1], -0.5 * c[2]              # curvature . offset = -gradient / 2
        least = (DEAD_TIMES[j] + (d * g0 - b * g1) / det,
                 TIME_CONSTANTS[i] + (a * g1 - b * g0) / det)
        # the surface stands for the cost only about its block: a least beyond it (where
        # the grid's least is at an edge the cost is no bowl) is no estimate
        if (DEAD_TIMES[j0] <= least[0] <= DEAD_TIMES[j0 + 2] and
                TIME_CONSTANTS[i0] <= least[1] <= TIME_CONSTANTS[i0 + 2]):
            return ((max(float(least[0]), MIN_DEAD_TIME), max(float(least[1]), 0.0)),
                    (math.sqrt(variance * d / det), math.sqrt(variance * a / det)))
    dead, dead_std = _along(DEAD_TIMES, cost[:, i], j, variance)
    tau, tau_std = _along(TIME_CONSTANTS, cost[j, :], i, variance)
    return (max(dead, MIN_DEAD_TIME), tau), (dead_std, tau_std)


def _along(grid: np.ndarray, values: np.ndarray, k: int, variance: float
           ) -> Tuple[float, float]:
    """Return the least of the parabola through three grid points about k, and its std."""
    k0 = min(max(k - 1, 0), len(grid) - 3)
    (x0, x1, x2), (y0, y1, y2) = grid[k0:k0 + 3], values[k0:k0 + 3]
    a = ((y2 - y1) / (x2 - x1) - (y1 - y0) / (x1 - x0)) / (x2 - x0)
    if not a > 0.0:
        return float(grid[k]), math.inf
    slope = (y1 - y0) / (x1 - x0) - a * (x0 + x1)      # y = a x^2 + slope x + c
    least = min(max(-slope / (2.0 * a), x0), x2)        # within the three points
    return float(least), math.sqrt(variance / a)


@functools.lru_cache(maxsize=None)
def _surface(j0: int, i0: int, j: int, i: int) -> np.ndarray:
    """Return the least-squares map from the 3 x 3 block's costs to the surface's terms."""
    e_d = np.repeat(DEAD_TIMES[j0:j0 + 3] - DEAD_TIMES[j], 3)
    e_t = np.tile(TIME_CONSTANTS[i0:i0 + 3] - TIME_CONSTANTS[i], 3)
    design = np.stack([np.ones(9), e_d, e_t, e_d * e_d, e_d * e_t, e_t * e_t], axis=1)
    return np.linalg.pinv(design)


def lagged_states(times: np.ndarray, values: np.ndarray, x0: np.ndarray, i0: np.ndarray
                  ) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return x and its integral at each command of a chunk, for every lag of the grid.

    A product of decays over consecutive commands is the decay over their whole span, so
    x at command k is x0 decayed from the first instant plus, for each command l before
    it, its value times the decay since the next command minus that since its own: the
    recursion of :func:`.identification.lag_integral` for all commands at once.

    :param times: the instants [s] of the last command taken in and of the new ones, (B+1,)
    :param values: their commands, (B+1, 2)
    :param x0: x at times[0] for every lag, (lags, 2); :param i0: its integral there
    :return: x and the integral at times[1:], each (B, lags, 2)
    """
    span = times[:, None] - times[None, :]                         # (B+1, B+1)
    later = span >= 0.0
    decay = np.where(later[None], np.exp(-np.where(later, span, 0.0)[None] *
                                         INVERSE_TIME_CONSTANTS[:, None, None]), 0.0)
    # command l acts on x at command k > l only
    weight = (decay[:, 1:, 1:] - decay[:, 1:, :-1]) * np.tri(len(times) - 1)   # (lags, B, B)
    x = decay[:, 1:, 0, None] * x0[:, None, :] + np.einsum('mkl,lc->mkc', weight, values[:-1])
    # (B, lags, 2), in that order in memory: the rows are gathered by command later
    x = np.ascontiguousarray(x.transpose(1, 0, 2))
    before = np.concatenate([x0[None], x[:-1]])                    # x at each interval's start
    steps = np.diff(times)[:, None, None]
    settled = TIME_CONSTANTS[None, :, None] * (1.0 - np.exp(-steps *
                                                            INVERSE_TIME_CONSTANTS[None, :, None]))
    held = values[:-1, None, :]
    integral = i0 + np.cumsum(held * steps + (before - held) * settled, axis=0)
    return x, integral


class OnlineIdentifier:
    """The sums of every (dead time, lag) pair of both axes (see the module doc)."""

    def __init__(self, dead_time: float, time_constant: float):
        """:param dead_time: [s] and :param time_constant: [s] the configured values."""
        self.dead_time = min(max(dead_time, 0.0), MAX_DEAD_TIME)          # in force
        self.time_constant = min(max(time_constant, 0.0), MAX_TIME_CONSTANT)
        self.configured = (self.dead_time, self.time_constant)            # the prior
        self.gains = (1.0, 1.0)      # in force: what the odometry reports per unit commanded
        self._target_gains: Optional[Tuple[float, float]] = None
        self.estimates: Tuple[Optional[AxisEstimate], ...] = (None, None)
        shape = (len(DEAD_TIMES), len(TIME_CONSTANTS), 2)
        self._s_mm, self._s_ym = np.zeros(shape), np.zeros(shape)
        self._s_yy, self._s_y = np.zeros(2), np.zeros(2)
        self._count = 0.0                       # the windows in the sums, forgotten alike
        self._best: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]] = None
        self._cost: Optional[np.ndarray] = None          # every pair's cost, last update
        # the commands: when each was sent, its value, and the lagged state x and its
        # integral at that instant for every lag (one row per command, newest last)
        self._switch_t = np.zeros(0)
        self._switch_u = np.zeros((0, 2))
        self._x = np.zeros((0, len(TIME_CONSTANTS), 2))
        self._integral = np.zeros((0, len(TIME_CONSTANTS), 2))
        self._pending: List[Tuple[float, float, float]] = []
        self._base = np.zeros((len(TIME_CONSTANTS), 2))   # integral dropped with old commands
        # the odometry kept: stamp, distance along the heading, unwrapped heading; and for
        # each, the integral of x up to its stamp less every dead time (the same for every
        # window it ends or starts)
        self._odometry: List[Tuple[float, float, float]] = []
        self._rows: List[np.ndarray] = []
        self._along = (0.0, 0.0)                 # the same at the latest pose taken
        self._last_pose: Optional[Tuple[float, float, float, float]] = None
        self._taken = 0                          # samples kept since the last update
        self._target: Optional[Tuple[float, float]] = None   # where the values move to
        self._last_update: Optional[float] = None
        self._origin: Optional[int] = None       # [s] the whole second before the first stamp

    def _relative(self, t: float) -> float:
        """
        Return ``t`` [s] from the whole second before the first stamp, to the nanosecond.

        The sums then do not depend on where the clock started: a lockstep run through the
        nodes (whose clock starts at a whole second) takes the same numbers as its offline
        run, which starts at 0, and an epoch stamp loses no precision in them.
        """
        if self._origin is None:
            self._origin = math.floor(t)
        return round((t - self._origin) * 1e9) / 1e9

    def configure(self, dead_time: float, time_constant: float) -> None:
        """Put new configured values in force (a parameter set at run time); keep the sums."""
        self.dead_time = min(max(dead_time, 0.0), MAX_DEAD_TIME)
        self.time_constant = min(max(time_constant, 0.0), MAX_TIME_CONSTANT)
        self.configured = (self.dead_time, self.time_constant)
        self._target = self.target()

    # --- inputs -------------------------------------------------------------------------

    def command(self, t: float, v: float, omega: float) -> None:
        """Take the command sent at ``t`` [s] (the controller's clock)."""
        t = self._relative(t)
        last = self._pending[-1][0] if self._pending else \
            (self._switch_t[-1] if len(self._switch_t) else -math.inf)
        if t > last:                 # not the same instant again, and the clock went on
            self._pending.append((t, v, omega))

    def odometry(self, stamp: float, x: float, y: float, theta: float) -> None:
        """Take one odometry pose at its stamp [s]; every UPDATE_PERIOD, update."""
        stamp = self._relative(stamp)
        if self._last_pose is not None:
            last_stamp, px, py, ptheta = self._last_pose
            if stamp <= last_stamp:
                return
            turn = wrap_angle(theta - ptheta)
            middle = ptheta + 0.5 * turn
            along, heading = self._along
            self._along = (along + (x - px) * math.cos(middle) + (y - py) * math.sin(middle),
                           heading + turn)
            self._move(stamp - last_stamp)
        self._last_pose = (stamp, x, y, theta)
        if self._odometry and stamp - self._odometry[-1][0] < MIN_SPACING - SAME_INSTANT:
            return
        self._odometry.append((stamp, *self._along))
        self._taken += 1
        if self._last_update is None:
            self._last_update = stamp
        elif stamp - self._last_update >= UPDATE_PERIOD - SAME_INSTANT:
            self.update()

    # --- the sums -------------------------------------------------------------------------

    def _take_commands(self) -> None:
        """Append the pending commands' rows: x and its integral at each, every lag."""
        if not self._pending:
            return
        pending = np.array(self._pending)
        self._pending = []
        if not len(self._switch_t):
            # the base at its first command
            self._switch_t, self._switch_u = pending[:1, 0], pending[:1, 1:]
            self._x = np.broadcast_to(pending[0, 1:], (1, len(TIME_CONSTANTS), 2)).copy()
            self._integral = np.zeros((1, len(TIME_CONSTANTS), 2))
            pending = pending[1:]
        for start in range(0, len(pending), CHUNK):
            chunk = pending[start:start + CHUNK]
            times = np.concatenate([self._switch_t[-1:], chunk[:, 0]])
            values = np.concatenate([self._switch_u[-1:], chunk[:, 1:]])
            x, integral = lagged_states(times, values, self._x[-1], self._integral[-1])
            self._switch_t = np.concatenate([self._switch_t, chunk[:, 0]])
            self._switch_u = np.concatenate([self._switch_u, chunk[:, 1:]])
            self._x = np.concatenate([self._x, x])
            self._integral = np.concatenate([self._integral, integral])
        # forget the commands no window needs any more, and keep the integrals small
        cut = min(int(np.searchsorted(self._switch_t, self._switch_t[-1] - HISTORY)) - 1,
                  len(self._switch_t) - 2)
        if cut > 0:
            self._base = self._base + self._integral[cut]
            self._switch_t, self._switch_u = self._switch_t[cut:], self._switch_u[cut:]
            self._x, self._integral = self._x[cut:], self._integral[cut:] - self._integral[cut]

    def _integral_at(self, times: np.ndarray) -> np.ndarray:
        """Return the integral of x at ``times`` (any shape) for every lag: (..., lags, 2)."""
        index = np.maximum(np.searchsorted(self._switch_t, times, side='right') - 1, 0)
        delta = (times - self._switch_t[index])[..., None, None]
        held = self._switch_u[index][..., None, :]
        decay = np.exp(-delta * INVERSE_TIME_CONSTANTS[:, None])
        settled = TIME_CONSTANTS[:, None] * (1.0 - decay)
        gap = self._x[index] - held
        return self._base + self._integral[index] + held * delta + gap * settled

    def update(self) -> None:
        """Add the windows that ended since the last update to the sums; re-estimate."""
        self._take_commands()
        self._taken = 0
        samples, rows = self._odometry, self._rows
        if len(self._switch_t) < 2:
            return
        # the integrals at every dead time before each new sample's stamp, once per sample,
        # once the commands reach AHEAD beyond it (the grid's negative dead times)
        known = self._switch_t[-1] - AHEAD + SAME_INSTANT
        new = [s[0] for s in samples[len(rows):] if s[0] <= known]
        if new:
            queries = np.array(new)[:, None] - DEAD_TIMES
            covered = queries[:, -1] >= self._switch_t[0] - SAME_INSTANT   # commands kept
            values = iter(self._integral_at(queries[covered]))
            rows.extend(next(values) if inside else None for inside in covered)
        if len(samples) < 2:
            return
        spacing = (samples[-1][0] - samples[0][0]) / (len(samples) - 1)
        lag = max(1, int(round(WINDOW / spacing)))
        first = max(lag, len(rows) - len(new))
        windows = [(k - lag, k) for k in range(first, len(rows))
                   if rows[k - lag] is not None and rows[k] is not None and
                   samples[k][0] - samples[k - lag][0] < 3.0 * lag * spacing]
        if windows:
            measured = np.array([[samples[k][1] - samples[b][1], samples[k][2] - samples[b][2]]
                                 for b, k in windows])
            model = np.array([rows[k] for _, k in windows]) - \
                np.array([rows[b] for b, _ in windows])
            self._add(measured, model, spacing)
            self._estimate(lag)
            self._target = self.target()
            self._target_gains = self._gain_target()
        self._last_update = samples[-1][0]
        drop = max(0, len(rows) - lag - 1)
        # odometry the commands never reach (stamped far ahead of the controller's clock)
        # waits no longer than MAX_WAITING samples
        drop = max(drop, len(samples) - MAX_WAITING)
        del samples[:drop], rows[:drop]

    def _add(self, measured: np.ndarray, model: np.ndarray, spacing: float) -> None:
        """Add windows (measured (w, 2), model (w, dead times, lags, 2)) to the sums."""
        if self._best is not None and self._count > MIN_WINDOWS:
            # a window no command explains (a kick): off the best model by far more than the
            # noise and by as much as it moved; a model still wrong misses informative
            # windows by a part of their motion only, and must learn from them
            j, i, gain = self._best
            predicted = gain * model[:, j, i, AXES]
            residual = np.abs(measured - predicted)
            spread = np.sqrt(self._residual_variance())
            outlier = (residual > OUTLIER * spread) & \
                (residual > 0.5 * (np.abs(measured) + np.abs(predicted)))
            inside = ~np.any(outlier, axis=1)
            measured, model = measured[inside], model[inside]
        count = len(measured)
        if not count:
            return
        forget = math.exp(-spacing / MEMORY)
        weights = forget ** np.arange(count - 1, -1, -1)          # the newest counts most
        old = forget ** count
        self._s_mm = old * self._s_mm + np.einsum('w,wdlk->dlk', weights, model * model)
        self._s_ym = old * self._s_ym + np.einsum('w,wk,wdlk->dlk', weights, measured, model)
        self._s_yy = old * self._s_yy + weights @ (measured * measured)
        self._s_y = old * self._s_y + weights @ measured
        self._count = old * self._count + float(weights.sum())

    def _residual_variance(self) -> np.ndarray:
        """Return each axis's residual variance per window at its least cost."""
        j, i, _ = self._best
        return np.maximum(self._cost[j, i, AXES], 0.0) / max(self._count - 3.0, 1.0)

    # --- the estimate and the values in force ---------------------------------------------

    def _estimate(self, lag: int) -> None:
        # where a pair's model never moved (sum m^2 = 0) its cost is all of sum y^2
        cost = self._cost = self._s_yy - self._s_ym ** 2 / np.maximum(self._s_mm, TINY)
        j, i = np.unravel_index(cost.reshape(-1, 2).argmin(axis=0), cost.shape[:2])
        moved = self._s_mm[j, i, AXES]
        gain = np.where(moved > TINY, self._s_ym[j, i, AXES] / np.maximum(moved, TINY), 1.0)
        self._best = (j, i, gain)
        # consecutive windows overlap in all but one sample: about a window's worth of them
        # share their noise, which the variance of a fit from them must count
        variance = self._residual_variance() * lag
        self.estimates = tuple(self._axis(cost[:, :, axis], int(j[axis]), int(i[axis]),
                                          float(gain[axis]), float(variance[axis]), axis)
                               for axis in (0, 1))

    def _axis(self, cost: np.ndarray, j: int, i: int, gain: float, variance: float,
              axis: int) -> AxisEstimate:
        """Return one axis's estimate from its cost over the grid and its least (j, i)."""
        (dead, tau), (dead_std, tau_std) = _refined(cost, j, i, variance)
        total = self._s_yy[axis] - self._s_y[axis] ** 2 / max(self._count, 1.0)
        moved = total > (MIN_MOTION[axis] ** 2) * max(self._count, 1.0)
        fit = 1.0 - float(cost[j, i]) / total if moved else 0.0
        usable = (self._count >= MIN_WINDOWS and moved and fit >= MIN_FIT and
                  dead_std <= MAX_DEAD_TIME_STD and
                  tau_std <= max(MAX_TIME_CONSTANT_STD, MAX_TIME_CONSTANT_SHARE * tau))
        return AxisEstimate(dead, dead_std, tau, tau_std, gain, fit, usable)

    def target(self) -> Optional[Tuple[float, float]]:
        """
        Return what the values in force move towards: the estimate, weighed with the prior.

        Each axis's estimate with a finite uncertainty, the axes combined by the inverse of
        their variances, then combined in the same way with the configured values taken as
        a prior of spread PRIOR_DEAD_TIME_STD and PRIOR_TIME_CONSTANT_STD: an estimate as
        uncertain as the prior moves the values half way, a sharp one all the way. None
        until the sums hold MIN_WINDOWS windows.
        """
        usable = [e for e in self.estimates if e is not None and e.usable]
        if not usable:
            return None

        def combined(value: str, std: str, prior: float, prior_std: float) -> float:
            weights = [1.0 / max(getattr(e, std), 1e-4) ** 2 for e in usable]
            total = sum(weights) + 1.0 / prior_std ** 2
            return (sum(w * getattr(e, value) for w, e in zip(weights, usable)) +
                    prior / prior_std ** 2) / total

        return (combined('dead_time', 'dead_time_std', self.configured[0],
                         PRIOR_DEAD_TIME_STD),
                combined('time_constant', 'time_constant_std', self.configured[1],
                         PRIOR_TIME_CONSTANT_STD))

    def _gain_target(self) -> Optional[Tuple[float, float]]:
        """
        Return the gains the values in force move towards: each axis's own, where it counts.

        A gain is known once the model, whatever its dead time and lag, explains most of
        the displacements' sum of squares (a command held steady pins the gain down and
        nothing else); else the gain in force stays.
        """
        if self._count < MIN_WINDOWS:
            return None
        j, i, gain = self._best
        explained = 1.0 - self._cost[j, i, AXES] / np.maximum(self._s_yy, TINY)
        return tuple(min(max(float(g), MIN_GAIN), MAX_GAIN) if e >= MIN_GAIN_FIT else held
                     for g, e, held in zip(gain, explained, self.gains))

    def _move(self, elapsed: float) -> None:
        """Move the values in force ``elapsed`` [s] towards the target, at the bounded rates."""
        if self._target_gains is not None and elapsed > 0.0:
            step = GAIN_RATE * elapsed
            self.gains = tuple(g + min(max(target - g, -step), step)
                               for g, target in zip(self.gains, self._target_gains))
        if self._target is None or elapsed <= 0.0:
            return
        dead, tau = self._target
        step = DEAD_TIME_RATE * elapsed
        self.dead_time = min(max(self.dead_time + min(max(dead - self.dead_time, -step), step),
                                 0.0), MAX_DEAD_TIME)
        step = TIME_CONSTANT_RATE * elapsed
        self.time_constant = min(max(self.time_constant + min(max(
            tau - self.time_constant, -step), step), 0.0), MAX_TIME_CONSTANT)
