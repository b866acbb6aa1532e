"""
The base's actuators identified from what was commanded and what its odometry shows.

The model, per axis (the linear speed v and the yaw rate omega), is the one the latency
compensation predicts with (:func:`.estimation.predict`): the base follows the command
u(t) after a dead time d through a first-order lag tau, with a gain K,

    tau x'(t) + x(t) = u(t - d),        speed = K x(t).

A command holds from the instant it was sent to the next one (zero-order hold), so x has a
closed form between two commands, and so has its integral (:func:`lag_integral`). The fit
compares *displacements*: the distance driven along the heading (linear) and the heading
change (angular) between two odometry stamps a window apart, against the model's integral
of K x over the same stretch. A displacement is what the speed did over the window whatever
the driver does to the twist it reports (diff_drive_controller's rolling mean, an encoder
difference over one period, a filter), so none of that biases the dead time.

:func:`fit_axis` finds, on a grid of (d, tau), the least-squares gain K of each pair in closed
form (variable projection), refines the best pair with scipy's least_squares on (d, tau, K),
drops the windows that no command explains (a kick, a localization correction), and gives
each number an uncertainty: the spread of the fit over the run cut into blocks, one left out
at a time (jackknife), so noise, correlated windows and a model that fits only roughly all
show in it. An axis whose command hardly changed, or whose fit leaves d or tau unknown, is
reported as not excited, with the reason.
"""

from dataclasses import dataclass
import math
from typing import Dict, NamedTuple, Optional, Sequence, Tuple

import numpy as np
from scipy.optimize import least_squares

from .model import wrap_angle

AXES = ('linear', 'angular')
WINDOW = 0.1             # [s] the stretch a displacement is taken over
SCALE_WINDOW = 1.0       # [s] the same, for the speed scales
MAX_DEAD_TIME = 0.4      # [s] the longest dead time looked for
MAX_TIME_CONSTANT = 0.6  # [s] the longest lag looked for
DEAD_TIME_STEP = 0.002   # [s] grid step of the dead time
TIME_CONSTANTS = (0.0, 0.005, 0.01, 0.015, 0.02, 0.03, 0.04, 0.05, 0.06, 0.08, 0.1, 0.12,
                  0.15, 0.18, 0.21, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6)   # [s] grid of the lag
BLOCKS = 10              # stretches of the run for the jackknife
OUTLIER = 6.0            # windows beyond this many robust standard deviations are dropped
# an axis counts as excited when its command spans at least this (m/s, rad/s) and the fit
# knows the dead time and the lag to within these
MIN_COMMAND_RANGE = {'linear': 0.02, 'angular': 0.1}
MAX_DEAD_TIME_STD = 0.01          # [s]
MAX_TIME_CONSTANT_STD = 0.02      # [s], or a quarter of the lag when that is more
ACCELERATION_WINDOW = 0.2         # [s] span of the local fits that give the acceleration
UNITS = {'linear': 'm/s', 'angular': 'rad/s'}
ACCELERATION_UNITS = {'linear': 'm/s^2', 'angular': 'rad/s^2'}


class IdentificationError(ValueError):
    """Data that no fit can be made from: too short, no motion, stamps out of order."""


def lag_integral(t_switch: np.ndarray, u: np.ndarray, tau, queries, x0: float = 0.0
                 ) -> np.ndarray:
    """
    Return the integral of the lagged command x from the first switch to each query.

    x starts at ``x0`` and follows u (held from each switch) with time constant tau (at
    once where tau is 0). Before the first switch it holds x0 (the integral is negative
    there).

    :param t_switch: the instants the commands start [s], increasing, shape (n,)
    :param u: the commands, shape (n,)
    :param tau: one time constant [s] or an array of them, shape (m,)
    :param queries: instants [s], any shape
    :param x0: x before the first command
    :return: the integrals, shape queries.shape + (m,) (or queries.shape for a scalar tau)
    """
    scalar = np.ndim(tau) == 0
    taus = np.atleast_1d(np.asarray(tau, dtype=float))
    x, integral = _switch_states(t_switch, u, taus, x0)
    q = np.asarray(queries, dtype=float)
    index = np.searchsorted(t_switch, q, side='right') - 1
    before = index < 0
    index = np.maximum(index, 0)
    delta = (q - t_switch[index])[..., None]
    held = u[index][..., None]
    gap = x[index] - held
    safe = np.where(taus > 0.0, taus, 1.0)
    with np.errstate(divide='ignore', over='ignore', invalid='ignore'):
        decayed = np.where(taus > 0.0, taus * -np.expm1(-delta / safe), 0.0)
    out = integral[index] + held * delta + gap * decayed
    out = np.where(before[..., None], x0 * (q - t_switch[0])[..., None], out)
    return out[..., 0] if scalar else out


def _switch_states(t_switch: np.ndarray, u: np.ndarray, taus: np.ndarray, x0: float
                   ) -> Tuple[np.ndarray, np.ndarray]:
    """Return x and its integral at every switch, shape (n, m), for each time constant."""
    n = len(t_switch)
    dt = np.diff(t_switch)[:, None]
    positive = taus > 0.0
    with np.errstate(divide='ignore', over='ignore', invalid='ignore'):
        decay = np.where(positive, np.exp(-dt / np.where(positive, taus, 1.0)), 0.0)
    settled = taus * (1.0 - decay)
    if len(taus) == 1:
        # one lag (the refinement): the recursion on floats is several times faster
        xs, integrals = [float(x0)], [0.0]
        x, total = float(x0), 0.0
        for held, step, e, s in zip(u[:-1].tolist(), dt[:, 0].tolist(), decay[:, 0].tolist(),
                                    settled[:, 0].tolist()):
            gap = x - held
            total += held * step + gap * s
            x = held + gap * e
            xs.append(x)
            integrals.append(total)
        return np.array(xs)[:, None], np.array(integrals)[:, None]
    x = np.empty((n, len(taus)))
    integral = np.empty((n, len(taus)))
    x[0], integral[0] = x0, 0.0
    for i in range(n - 1):
        gap = x[i] - u[i]
        x[i + 1] = u[i] + gap * decay[i]
        integral[i + 1] = integral[i] + u[i] * dt[i] + gap * settled[i]
    return x, integral


# --- the data of one axis -----------------------------------------------------------------

@dataclass(frozen=True)
class AxisData:
    """One axis of a run: the commands as sent, and the odometry's position on that axis."""

    axis: str                   # 'linear' or 'angular'
    command_t: np.ndarray       # [s] send times, increasing
    command: np.ndarray         # [m/s] or [rad/s]
    stamps: np.ndarray          # [s] odometry stamps, increasing
    position: np.ndarray        # [m] distance along the heading, or [rad] unwrapped heading

    def __post_init__(self):
        if self.axis not in AXES:
            raise ValueError(f'axis must be one of {", ".join(AXES)}, got {self.axis!r}')
        for name in ('command_t', 'command', 'stamps', 'position'):
            values = np.asarray(getattr(self, name), dtype=float)
            if values.ndim != 1 or not np.all(np.isfinite(values)):
                msg = f'{self.axis}: {name} must be a finite 1-D series'
                raise IdentificationError(msg)
            object.__setattr__(self, name, values)
        if len(self.command_t) != len(self.command) or len(self.stamps) != len(self.position):
            raise IdentificationError(f'{self.axis}: times and values differ in length')
        if len(self.command_t) < 2 or len(self.stamps) < 2:
            msg = (f'{self.axis}: {len(self.command_t)} commands and {len(self.stamps)} '
                   'odometry samples; a fit needs a run of them')
            raise IdentificationError(msg)
        for name in ('command_t', 'stamps'):
            if np.any(np.diff(getattr(self, name)) <= 0.0):
                msg = f'{self.axis}: {name} must increase strictly'
                raise IdentificationError(msg)

    @property
    def initial_speed(self) -> float:
        """
        Return the speed the base had when the first command was sent, from the odometry.

        The mean over the last tenth of a second before it, or, where the odometry starts
        with the commands, over the first 50 ms (before most dead times are over).
        """
        first = self.command_t[0]
        before = (self.stamps >= first - WINDOW) & (self.stamps <= first)
        if before.sum() < 2:
            before = (self.stamps >= first) & (self.stamps <= first + 0.5 * WINDOW)
        if before.sum() < 2:
            return 0.0
        t, p = self.stamps[before], self.position[before]
        return float((p[-1] - p[0]) / (t[-1] - t[0]))


def along_track(stamps: np.ndarray, poses: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return the distance driven along the heading and the unwrapped heading at each pose.

    Each step between two poses is projected on the heading half-way between them, so
    driving backwards counts negative; the heading is unwrapped by the shorter turn.

    :param stamps: [s], shape (n,)
    :param poses: (x, y, theta), shape (n, 3)
    :return: distance [m] and heading [rad], shape (n,) each, both 0 at the first pose
    """
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    turn = wrap_angle(np.diff(poses[:, 2]))      # elementwise on the array
    middle = poses[:-1, 2] + 0.5 * turn
    step = np.diff(poses[:, 0]) * np.cos(middle) + np.diff(poses[:, 1]) * np.sin(middle)
    return (np.concatenate([[0.0], np.cumsum(step)]),
            np.concatenate([[0.0], np.cumsum(turn)]))


class _Windows(NamedTuple):
    """The displacements a fit compares: from stamp ``start`` to stamp ``end``."""

    start: np.ndarray           # [s]
    end: np.ndarray             # [s]
    measured: np.ndarray        # the position's change over each window
    block: np.ndarray           # which stretch of the run each window is in


def _windows(data: AxisData, window: float) -> _Windows:
    """Return the windows of about ``window`` seconds over the commanded part of the run."""
    stamps, position = data.stamps, data.position
    period = float(np.median(np.diff(stamps)))
    lag = max(1, int(round(window / period)))
    start, end = stamps[:-lag], stamps[lag:]
    measured = position[lag:] - position[:-lag]
    # only windows that the commands cover, and no gap in the odometry inside one
    gaps = np.diff(stamps) > 3.0 * period
    holes = np.convolve(gaps.astype(float), np.ones(lag), mode='valid') > 0.0
    keep = (start >= data.command_t[0]) & ~holes
    start, end, measured = start[keep], end[keep], measured[keep]
    if len(start) < 4 * BLOCKS:
        msg = (f'{data.axis}: {len(start)} odometry windows of {lag * period:.3g} s within the '
               f'commanded time; at least {4 * BLOCKS} are needed (a run of a few seconds)')
        raise IdentificationError(msg)
    block = np.minimum((np.arange(len(start)) * BLOCKS) // len(start), BLOCKS - 1)
    return _Windows(start, end, measured, block)


def model_displacement(data: AxisData, windows: _Windows, dead_time: float, tau
                       ) -> np.ndarray:
    """Return the integral of x over each window for the dead time and lag(s) given."""
    x0 = data.initial_speed
    ends = lag_integral(data.command_t, data.command, tau, windows.end - dead_time, x0)
    starts = lag_integral(data.command_t, data.command, tau, windows.start - dead_time, x0)
    return ends - starts


# --- the fit ------------------------------------------------------------------------------

class AxisFit(NamedTuple):
    """What one axis's fit found, each number with its standard uncertainty."""

    axis: str
    excited: bool
    reason: str                 # why the axis is not excited ('' when it is)
    dead_time: float            # [s]
    dead_time_std: float
    time_constant: float        # [s]
    time_constant_std: float
    gain: float                 # the speed reached per unit commanded
    gain_std: float
    fit: float                  # the share of the displacements' variance the model explains
    windows: int                # windows used (after the outliers were dropped)
    command_range: float        # [m/s] or [rad/s] max - min of the command

    def as_dict(self) -> Dict[str, object]:
        """Return the fit as plain values (for JSON)."""
        return self._asdict()


def _grid_fit(data: AxisData, windows: _Windows, weight: np.ndarray
              ) -> Tuple[float, float, float]:
    """Return (d, tau, K) of the least cost on the grid, K in closed form per pair."""
    dead_times = np.arange(0.0, MAX_DEAD_TIME + 0.5 * DEAD_TIME_STEP, DEAD_TIME_STEP)
    taus = np.array(TIME_CONSTANTS)
    y = windows.measured * weight
    yy = float(y @ y)
    best = (math.inf, 0.0, 0.0, 1.0)
    x0 = data.initial_speed
    for tau in taus:
        ends = lag_integral(data.command_t, data.command, float(tau),
                            windows.end[:, None] - dead_times[None, :], x0)
        starts = lag_integral(data.command_t, data.command, float(tau),
                              windows.start[:, None] - dead_times[None, :], x0)
        m = (ends - starts) * weight[:, None]
        mm = np.einsum('ij,ij->j', m, m)
        ym = y @ m
        with np.errstate(divide='ignore', invalid='ignore'):
            cost = np.where(mm > 0.0, yy - ym * ym / mm, yy)
        j = int(np.argmin(cost))
        if cost[j] < best[0]:
            best = (float(cost[j]), float(dead_times[j]), float(tau),
                    float(ym[j] / mm[j]) if mm[j] > 0.0 else 1.0)
    return best[1], best[2], best[3]


def _refine(data: AxisData, windows: _Windows, weight: np.ndarray,
            start: Tuple[float, float, float]) -> Tuple[float, float, float]:
    """Return (d, tau, K) of least squares from ``start``, within the grid's bounds."""
    def residuals(p):
        return (windows.measured - p[2] * model_displacement(data, windows, p[0], p[1])) * weight

    lower, upper = (0.0, 0.0, -np.inf), (MAX_DEAD_TIME, MAX_TIME_CONSTANT, np.inf)
    x0 = np.clip(np.array(start, dtype=float), np.array(lower) + 1e-9,
                 np.array(upper) - 1e-9)
    result = least_squares(residuals, x0, bounds=(lower, upper), x_scale=(0.01, 0.01, 0.1),
                           diff_step=1e-4)
    d, tau, gain = (float(v) for v in result.x)
    return d, tau, gain


def fit_axis(data: AxisData, *, window: float = WINDOW) -> AxisFit:
    """
    Fit dead time, lag and gain of one axis (see the module doc).

    :param data: the commands and the odometry's position on the axis
    :param window: [s] the stretch each displacement is taken over
    :raises IdentificationError: when the run is too short to make windows of
    """
    windows = _windows(data, window)
    command_range = float(np.ptp(data.command)) if len(data.command) else 0.0
    if command_range < MIN_COMMAND_RANGE[data.axis]:
        reason = (f'the command spans {command_range:.3g} {UNITS[data.axis]} only (at least '
                  f'{MIN_COMMAND_RANGE[data.axis]:g} is needed: steps or a chirp)')
        return AxisFit(data.axis, False, reason, *([math.nan] * 6), 0.0, len(windows.start),
                       command_range)
    weight = np.ones(len(windows.start))
    first = _grid_fit(data, windows, weight)
    residual = windows.measured - first[2] * model_displacement(data, windows, *first[:2])
    spread = 1.4826 * float(np.median(np.abs(residual - np.median(residual))))
    if spread > 0.0:
        weight = (np.abs(residual) <= OUTLIER * spread).astype(float)
    d, tau, gain = _refine(data, windows, weight, first)
    # the jackknife: the fit again with each block of the run left out
    leave_out = []
    for b in range(BLOCKS):
        kept = weight * (windows.block != b)
        leave_out.append(_refine(data, windows, kept, (d, tau, gain)))
    spread_d, spread_tau, spread_gain = (
        math.sqrt((BLOCKS - 1) / BLOCKS * sum((p[i] - mean) ** 2 for p in leave_out))
        for i, mean in enumerate(np.mean(leave_out, axis=0)))
    used = weight > 0.0
    fitted = gain * model_displacement(data, windows, d, tau)
    total = float(np.var(windows.measured[used]))
    explained = 1.0 - float(np.var((windows.measured - fitted)[used])) / total \
        if total > 0.0 else 0.0
    reason = ''
    if spread_d > MAX_DEAD_TIME_STD or spread_tau > max(MAX_TIME_CONSTANT_STD, 0.25 * tau):
        reason = (f'the run leaves the dead time known to +-{1e3 * spread_d:.0f} ms and the '
                  f'lag to +-{1e3 * spread_tau:.0f} ms only (drive steps or a chirp: '
                  'trajectory.type identification)')
    return AxisFit(data.axis, not reason, reason, d, spread_d, tau, spread_tau, gain,
                   spread_gain, explained, int(used.sum()), command_range)


def model_speed(data: AxisData, fit: AxisFit, times: np.ndarray) -> np.ndarray:
    """Return the fitted model's speed K x(t - d) at ``times`` [s] (for the figures)."""
    x0 = data.initial_speed
    step = 1e-4
    ahead = lag_integral(data.command_t, data.command, fit.time_constant,
                         times - fit.dead_time + step, x0)
    behind = lag_integral(data.command_t, data.command, fit.time_constant,
                          times - fit.dead_time - step, x0)
    return fit.gain * (ahead - behind) / (2.0 * step)


def measured_speed(data: AxisData, window: float = WINDOW) -> Tuple[np.ndarray, np.ndarray]:
    """Return the window centres [s] and the mean speed over each window (the figures)."""
    windows = _windows(data, window)
    return 0.5 * (windows.start + windows.end), windows.measured / (windows.end - windows.start)


# --- what the base reached, and how fast it really moved -----------------------------------

class Reached(NamedTuple):
    """The largest speed and acceleration of one axis, with their uncertainties."""

    axis: str
    speed: float                 # [m/s] or [rad/s]
    speed_std: float
    acceleration: float          # [m/s^2] or [rad/s^2]
    acceleration_std: float


def reached(data: AxisData, span: float = ACCELERATION_WINDOW) -> Reached:
    """
    Return the largest |speed| and |acceleration| the axis reached.

    Both come from local quadratic fits of the position over ``span`` seconds about each
    stamp; the uncertainty is that of the fit at the largest value, from the scatter of
    the position about all the local fits.
    """
    stamps, position = data.stamps, data.position
    period = float(np.median(np.diff(stamps)))
    half = max(2, int(round(0.5 * span / period)))
    if len(stamps) < 2 * half + 1:
        msg = f'{data.axis}: {len(stamps)} odometry samples; {2 * half + 1} are needed'
        raise IdentificationError(msg)
    offsets = np.arange(-half, half + 1)
    index = np.arange(half, len(stamps) - half)[:, None] + offsets[None, :]
    t = stamps[index] - stamps[index[:, half]][:, None]
    p = position[index]
    design = np.stack([np.ones_like(t), t, t * t], axis=-1)          # (n, w, 3)
    normal = np.einsum('nwi,nwj->nij', design, design)
    inverse = np.linalg.inv(normal)
    coefficients = np.einsum('nij,nwj,nw->ni', inverse, design, p)
    residual = p - np.einsum('nwi,ni->nw', design, coefficients)
    dof = max(1, index.shape[1] - 3)
    noise = float(np.median(np.sum(residual ** 2, axis=1) / dof))
    speed, acceleration = coefficients[:, 1], 2.0 * coefficients[:, 2]
    i, j = int(np.argmax(np.abs(speed))), int(np.argmax(np.abs(acceleration)))
    return Reached(data.axis, float(abs(speed[i])), math.sqrt(noise * inverse[i, 1, 1]),
                   float(abs(acceleration[j])), 2.0 * math.sqrt(noise * inverse[j, 2, 2]))


class SpeedScale(NamedTuple):
    """How far the base really moved per unit its odometry reported, on one axis."""

    axis: str
    scale: float
    scale_std: float


def speed_scale(odometry: AxisData, truth: AxisData, window: float = SCALE_WINDOW
                ) -> Optional[SpeedScale]:
    """
    Return true over reported displacement on one axis (the filter's s_v or s_w).

    The two are taken over the same windows (the truth at the odometry's stamps, by
    interpolation), a second long each, so that the reported pose's noise is small beside
    what the base moved (in short windows it would pull the ratio towards 0); None when
    the axis hardly moved.
    """
    windows = _windows(odometry, window)
    true_position = np.interp(odometry.stamps, truth.stamps, truth.position)
    start = np.searchsorted(odometry.stamps, windows.start)
    end = np.searchsorted(odometry.stamps, windows.end)
    true = true_position[end] - true_position[start]
    reported = windows.measured
    if float(reported @ reported) <= 1e-12 * len(reported):
        return None

    def ratio(mask):
        return float((true[mask] @ reported[mask]) / (reported[mask] @ reported[mask]))

    scale = ratio(np.ones(len(true), dtype=bool))
    leave_out = [ratio(windows.block != b) for b in range(BLOCKS)]
    spread = math.sqrt((BLOCKS - 1) / BLOCKS * sum((s - np.mean(leave_out)) ** 2
                                                   for s in leave_out))
    return SpeedScale(odometry.axis, scale, spread)


# --- the base as a whole ------------------------------------------------------------------

class BaseIdentification(NamedTuple):
    """Both axes of one run: the fits, what was reached and, with a true pose, the scales."""

    fits: Tuple[AxisFit, AxisFit]               # linear, angular
    reached: Tuple[Reached, Reached]
    scales: Tuple[Optional[SpeedScale], ...]    # empty without a pose of the truth

    def controller_values(self) -> Tuple[float, float]:
        """
        Return the dead time and the lag [s] to give the controller, both axes combined.

        The controller has one of each: the mean of the excited axes, each weighted by the
        inverse of its variance.

        :raises IdentificationError: when no axis was excited
        """
        excited = [f for f in self.fits if f.excited]
        if not excited:
            msg = 'neither axis was excited enough to fit: ' + '; '.join(
                f'{f.axis}: {f.reason}' for f in self.fits)
            raise IdentificationError(msg)

        def combined(value, std):
            weights = [1.0 / max(getattr(f, std), 1e-4) ** 2 for f in excited]
            return sum(w * getattr(f, value) for w, f in zip(weights, excited)) / sum(weights)

        return combined('dead_time', 'dead_time_std'), combined('time_constant',
                                                                'time_constant_std')


def identify(linear: AxisData, angular: AxisData, *,
             truth: Optional[Tuple[AxisData, AxisData]] = None,
             window: float = WINDOW) -> BaseIdentification:
    """Fit both axes; with the true positions, also the speed scales."""
    fits = (fit_axis(linear, window=window), fit_axis(angular, window=window))
    scales: Tuple[Optional[SpeedScale], ...] = ()
    if truth is not None:
        scales = tuple(speed_scale(o, t) for o, t in zip((linear, angular), truth))
    return BaseIdentification(fits, (reached(linear), reached(angular)), scales)


def axis_data(command_t: Sequence[float], commands: Sequence[Tuple[float, float]],
              stamps: Sequence[float], poses: Sequence[Tuple[float, float, float]]
              ) -> Tuple[AxisData, AxisData]:
    """Return the linear and angular data of a run from its commands and odometry poses."""
    command_t = np.asarray(command_t, dtype=float)
    commands = np.asarray(commands, dtype=float).reshape(-1, 2)
    stamps = np.asarray(stamps, dtype=float)
    distance, heading = along_track(stamps, np.asarray(poses, dtype=float))
    return (AxisData('linear', command_t, commands[:, 0], stamps, distance),
            AxisData('angular', command_t, commands[:, 1], stamps, heading))
