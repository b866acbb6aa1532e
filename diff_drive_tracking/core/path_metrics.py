"""
Path metrics: how well a run follows the reference's path, whatever its timing.

The timed errors (eq. 17, :mod:`.metrics`) compare the robot with where the reference is
*now*; a law that follows the path but not the clock (pure pursuit, Nav2's Regulated Pure
Pursuit) lags behind it and shows a large timed error on a path it follows closely. These
metrics read such a run fairly:

- ``cross_track_rmse``, ``cross_track_max``: the distance from the robot to the nearest point
  of the path (the polyline through the reference's positions, all of it), RMS and largest
  [m];
- ``lag_end``: at the end of the run, how much earlier the reference reached where the
  robot is along the path than where the reference itself is (0 when level or ahead; a
  reference that came to rest at its end counts from its arrival, so that a robot just
  short of the end is not behind by the whole rest) [s];
- ``completion_time``: the first time the robot is within ARRIVED of the path's end,
  having gone along it to there [s]; None if it never is within the run.

Where the robot is *along* the path (its progress, for the lag and the completion) is
followed sample by sample: the nearest point on the stretch about the last match (BEHIND
metres of path behind it, AHEAD ahead; from the path's start at the first sample). A path
that passes the same place twice (a second lap, a cusp, the crossing of a figure eight) is
then matched where the robot is on it, not where it passes again, and a robot ahead of the
reference's clock (a law that keeps its own speed) as well as one behind it. A robot more
than LOST from that stretch (it cut a corner or a cusp, and the stretch is behind it) is
found again on the nearest point of the path ahead of the last match, when that is nearer
by more than SWITCH. Of points equally near (within 1 um: a path that goes out and back
over one line), the first from the last match on is taken.
"""

from typing import NamedTuple, Optional, Tuple

import numpy as np

from .metrics import rmse

ARRIVED = 0.05      # [m] within this of the path's end (along it too): the path is done
BEHIND = 0.5        # [m] of path behind the last match searched for the progress
AHEAD = 0.5         # [m] and ahead of it (a robot moves far less in one sample)
LOST = 0.1          # [m] further than this from that stretch, the path ahead is searched
SWITCH = 0.05       # [m] and a point there nearer by this is the robot's place
CHUNK = 128         # samples whose distance to the whole path is found at once
TIE = 1e-6          # [m] points this much farther than the nearest count as equally near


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

    :param t: the sample times [s], increasing, shape (n,), n >= 2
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
    path = _Path(x_ref, y_ref)
    nearest = np.concatenate([path.distance(x[i:i + CHUNK], y[i:i + CHUNK])
                              for i in range(0, n, CHUNK)])
    progress = np.empty(n)
    last = 0.0
    for i in range(n):
        progress[i] = last = path.progress(x[i], y[i], last)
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

    def distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Return the distance of each (x, y) to the nearest point of the whole path [m]."""
        dx, dy = self.dx[None, :], self.dy[None, :]
        length2 = dx * dx + dy * dy
        with np.errstate(divide='ignore', invalid='ignore'):
            u = ((x[:, None] - self.ax) * dx + (y[:, None] - self.ay) * dy) / length2
        u = np.where(length2 > 0.0, np.clip(u, 0.0, 1.0), 0.0)
        return np.hypot(x[:, None] - (self.ax + u * dx),
                        y[:, None] - (self.ay + u * dy)).min(axis=1)

    def progress(self, x: float, y: float, around: float) -> float:
        """Return how far along the path [m] the robot at (x, y) is, last at ``around``."""
        first = max(int(np.searchsorted(self.arc, around - BEHIND, side='right')) - 1, 0)
        end = min(int(np.searchsorted(self.arc, around + AHEAD, side='right')), self.dx.size)
        near, along = self._closest(np.arange(first, max(end, first + 1)), x, y, around)
        if near > LOST and end < self.dx.size:
            # lost (a cut corner or cusp): the nearest point of the path ahead, if nearer
            ahead_near, ahead_along = self._closest(np.arange(end, self.dx.size), x, y, around)
            if ahead_near < near - SWITCH:
                along = ahead_along
        return along

    def _closest(self, k: np.ndarray, x: float, y: float,
                 around: float) -> Tuple[float, float]:
        """Return the distance to the nearest of segments ``k`` and the arc length there."""
        dx, dy = self.dx[k], self.dy[k]
        length2 = dx * dx + dy * dy
        with np.errstate(divide='ignore', invalid='ignore'):
            u = ((x - self.ax[k]) * dx + (y - self.ay[k]) * dy) / length2
        u = np.where(length2 > 0.0, np.clip(u, 0.0, 1.0), 0.0)
        distance = np.hypot(x - (self.ax[k] + u * dx), y - (self.ay[k] + u * dy))
        nearest = float(distance.min())
        along = self.arc[k] + u * self.length[k]
        # of the equally near, the first from the last match on (a robot on a line the path
        # goes out and back over has come on to the way back), else the last before it
        ahead = np.where(along >= around, along - around, 2.0 * BEHIND + around - along)
        pick = int(np.argmin(np.where(distance <= nearest + TIE, ahead, np.inf)))
        return nearest, float(along[pick])

    def time_at(self, s: float, t: np.ndarray) -> float:
        """Return the first time [s] the reference had come ``s`` [m] along its path."""
        first = int(np.searchsorted(self.arc, s, side='left'))
        if first == 0:
            return float(t[0])
        share = (s - self.arc[first - 1]) / self.length[first - 1]
        return float(t[first - 1] + share * (t[first] - t[first - 1]))
