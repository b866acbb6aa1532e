"""
Path metrics: how well a run follows the reference's path, whatever its timing.

The timed errors (eq. 17, :mod:`.metrics`) compare the robot with where the reference is
*now*; a law that follows the path but not the clock (pure pursuit, Nav2's Regulated Pure
Pursuit) lags behind it and shows a large timed error on a path it follows closely. These
metrics read such a run fairly:

- ``cross_track_rmse``, ``cross_track_max``: the distance from the robot to the nearest
  point of the path (the polyline through the reference's positions), RMS and largest [m];
- ``lag_end``: at the end of the run, how much earlier the reference reached where the
  robot is along the path than where the reference itself is (0 when level or ahead; a
  reference that came to rest at its end counts from its arrival, so that a robot just
  short of the end is not behind by the whole rest) [s];
- ``completion_time``: the first time the robot is within ARRIVED of the path's end,
  having gone along it to there [s]; None if it never is within the run.

The nearest point is looked for within a window of the path around the reference's own
position at the same time (LOOK_BACK behind, LOOK_AHEAD ahead): a path that passes the same
place twice (a second lap, a cusp, the crossing of a figure eight) is then matched where the
robot is on it, not where it passes again. Of points equally near (within 1 um: a path
that goes out and back over one line), the one nearest in time to the reference is taken.
"""

from typing import NamedTuple, Optional

import numpy as np

from .metrics import rmse

ARRIVED = 0.05      # [m] within this of the path's end (along it too): the path is done
LOOK_BACK = 10.0    # [s] of the path behind the reference searched for the nearest point
LOOK_AHEAD = 2.0    # [s] and ahead of it
TIE = 1e-6          # [m] points this much farther than the nearest count as equally near
CHUNK = 256         # samples whose nearest points are found at once (bounds the memory)


class PathMetrics(NamedTuple):
    """How a run followed the reference's path (see the module doc)."""

    cross_track_rmse: float            # [m]
    cross_track_max: float             # [m]
    lag_end: float                     # [s]
    completion_time: Optional[float]   # [s] from the first sample; None: not reached


def path_metrics(t: np.ndarray, x: np.ndarray, y: np.ndarray, x_ref: np.ndarray,
                 y_ref: np.ndarray) -> PathMetrics:
    """
    Return the path metrics of a run from its true and reference positions.

    :param t: the sample times [s], increasing, shape (n,), n >= 2; the window is counted
        in samples of their median step
    :param x: the robot's x at those times [m], and y
    :param x_ref: the reference's x at those times [m] (its path), and y_ref
    :raises ValueError: on series of unequal length, fewer than 2 samples, or times that do
        not increase
    """
    t, x, y, x_ref, y_ref = (np.asarray(a, dtype=float) for a in (t, x, y, x_ref, y_ref))
    n = t.size
    sizes = [a.size for a in (t, x, y, x_ref, y_ref)]
    if len(set(sizes)) != 1 or n < 2:
        msg = f'path_metrics needs series of one length, at least 2, got {sizes}'
        raise ValueError(msg)
    dt = np.diff(t)
    if not (dt > 0.0).all():
        msg = 'path_metrics needs increasing sample times'
        raise ValueError(msg)
    step = float(np.median(dt))
    path = _Path(x_ref, y_ref)
    offsets = np.arange(-int(round(LOOK_BACK / step)), int(round(LOOK_AHEAD / step)) + 1)
    nearest, progress = np.empty(n), np.empty(n)
    for start in range(0, n, CHUNK):
        rows = np.arange(start, min(start + CHUNK, n))
        nearest[rows], progress[rows] = path.nearest(rows, x[rows], y[rows], offsets)
    # the lag at the end: between the reference reaching the robot's place and its own
    lag = 0.0
    if progress[-1] < path.arc[-1]:
        lag = path.time_at(path.arc[-1], t) - path.time_at(progress[-1], t)
    done = (np.hypot(x - x_ref[-1], y - y_ref[-1]) <= ARRIVED) & \
        (progress >= path.arc[-1] - ARRIVED)
    reached = np.nonzero(done)[0]
    completion = float(t[reached[0]] - t[0]) if reached.size else None
    return PathMetrics(rmse(nearest, np.zeros(n)), float(nearest.max()), lag, completion)


class _Path:
    """The polyline through the reference's positions, one segment per sample step."""

    def __init__(self, x_ref: np.ndarray, y_ref: np.ndarray):
        self.ax, self.ay = x_ref[:-1], y_ref[:-1]
        self.dx, self.dy = np.diff(x_ref), np.diff(y_ref)
        self.length = np.hypot(self.dx, self.dy)
        self.arc = np.concatenate(([0.0], np.cumsum(self.length)))   # [m] at each sample

    def nearest(self, rows: np.ndarray, x: np.ndarray, y: np.ndarray, offsets: np.ndarray):
        """Return the distance to the path and the arc length there, of the robot at rows."""
        last = self.dx.size - 1
        k = np.clip(rows[:, None] + offsets[None, :], 0, last)      # the segments searched
        dx, dy = self.dx[k], self.dy[k]
        length2 = dx * dx + dy * dy
        with np.errstate(divide='ignore', invalid='ignore'):
            u = ((x[:, None] - self.ax[k]) * dx + (y[:, None] - self.ay[k]) * dy) / length2
        u = np.where(length2 > 0.0, np.clip(u, 0.0, 1.0), 0.0)
        distance = np.hypot(x[:, None] - (self.ax[k] + u * dx),
                            y[:, None] - (self.ay[k] + u * dy))
        nearest = distance.min(axis=1)
        # of the equally near, the one nearest in time to the reference's own position
        apart = np.abs(k - np.minimum(rows, last)[:, None])
        pick = np.argmin(np.where(distance <= nearest[:, None] + TIE, apart, k.shape[1] * 4),
                         axis=1)
        chosen = k[np.arange(rows.size), pick]
        progress = self.arc[chosen] + u[np.arange(rows.size), pick] * self.length[chosen]
        return nearest, progress

    def time_at(self, s: float, t: np.ndarray) -> float:
        """Return the first time [s] the reference had come ``s`` [m] along its path."""
        first = int(np.searchsorted(self.arc, s, side='left'))
        if first == 0:
            return float(t[0])
        share = (s - self.arc[first - 1]) / self.length[first - 1]
        return float(t[first - 1] + share * (t[first] - t[first - 1]))
