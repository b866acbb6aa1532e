"""
Tracking-error metrics; eq. (17) of the paper and what an engineer asks next.

``rmse`` is eq. (17) for one axis, sqrt(mean((p_i - p_ref,i)^2)). :func:`tracking_metrics`
applies it per axis (the paper's Table 1) and adds the position RMSE, the largest position
error, the heading RMSE, and the error split along and across the reference direction of
travel. Every metric can be restricted to a time window.
"""

from dataclasses import asdict, dataclass
import math
from typing import Dict, NamedTuple, Optional

import numpy as np


STEADY_FROM = 10.0   # [s] the steady state of a run: after the start-up transient


class ErrorComponents(NamedTuple):
    """Tracking error of the actual pose against the reference, in metres and radians."""

    x: np.ndarray        # [m] x - x_ref
    y: np.ndarray        # [m] y - y_ref
    heading: np.ndarray  # [rad] theta - theta_ref, wrapped to [-pi, pi)
    along: np.ndarray    # [m] along the reference direction of travel
    cross: np.ndarray    # [m] to the left of it


def error_components(x, y, theta, x_ref, y_ref, theta_ref) -> ErrorComponents:
    """Return the error of (x, y, theta) against the reference; scalars or arrays."""
    if (isinstance(x, float) and isinstance(y, float) and isinstance(theta, float) and
            isinstance(x_ref, float) and isinstance(y_ref, float) and
            isinstance(theta_ref, float)):
        # one sample (a control cycle): math, not numpy on 0-d arrays
        ex, ey = x - x_ref, y - y_ref
        heading = (theta - theta_ref + math.pi) % (2.0 * math.pi) - math.pi
        c, s = math.cos(theta_ref), math.sin(theta_ref)
        return ErrorComponents(ex, ey, heading, ex * c + ey * s, -ex * s + ey * c)
    ex = np.subtract(x, x_ref)
    ey = np.subtract(y, y_ref)
    heading = np.mod(np.subtract(theta, theta_ref) + np.pi, 2.0 * np.pi) - np.pi
    c, s = np.cos(theta_ref), np.sin(theta_ref)
    return ErrorComponents(ex, ey, heading, ex * c + ey * s, -ex * s + ey * c)


def rmse(actual: np.ndarray, reference: np.ndarray) -> float:
    """
    Return the root-mean-square error of eq. (17).

    :param actual: the actual values p_i, shape (n,)
    :param reference: the reference values p_ref,i, shape (n,)
    :return: sqrt(1/n sum (p_i - p_ref,i)^2)
    :raises ValueError: if the shapes differ or there are no samples
    """
    actual = np.asarray(actual, dtype=float)
    reference = np.asarray(reference, dtype=float)
    if actual.shape != reference.shape or actual.size == 0:
        msg = (f'rmse needs two equally long, non-empty series, got shapes '
               f'{actual.shape} and {reference.shape}')
        raise ValueError(msg)
    return float(np.sqrt(np.mean((actual - reference) ** 2)))


@dataclass(frozen=True)
class TrackingMetrics:
    """The errors of one run, all in SI units."""

    rmse_x: float             # [m] eq. (17) on x
    rmse_y: float             # [m] eq. (17) on y
    rmse_position: float      # [m] sqrt(mean(ex^2 + ey^2))
    max_position_error: float  # [m]
    rmse_heading: float       # [rad] on the wrapped heading error
    rmse_along_track: float   # [m] error component along the reference velocity
    rmse_cross_track: float   # [m] error component left of the reference velocity
    samples: int              # number of samples used
    t_start: float            # [s] first sample time used
    t_end: float              # [s] last sample time used

    def as_dict(self) -> Dict[str, float]:
        """Return the metrics as a plain dict (for JSON)."""
        return asdict(self)


def tracking_metrics(t: np.ndarray, x: np.ndarray, y: np.ndarray, theta: np.ndarray,
                     x_ref: np.ndarray, y_ref: np.ndarray, theta_ref: np.ndarray, *,
                     window_start: Optional[float] = None,
                     window_end: Optional[float] = None) -> TrackingMetrics:
    """
    Compute the metrics of a run from time-aligned actual and reference series.

    The reference heading theta_ref defines the along-track direction
    (cos theta_ref, sin theta_ref) and the cross-track direction to its left.

    :param t: sample times [s], shape (n,)
    :param x: actual x [m]
    :param y: actual y [m]
    :param theta: actual heading [rad]
    :param x_ref: reference x [m]
    :param y_ref: reference y [m]
    :param theta_ref: reference heading [rad]
    :param window_start: first time [s] to include (inclusive), None for the start
    :param window_end: last time [s] to include (inclusive), None for the end
    :return: the metrics over the window
    :raises ValueError: if the window holds no sample
    """
    t = np.asarray(t, dtype=float)
    keep = np.ones(t.shape, dtype=bool)
    if window_start is not None:
        keep &= t >= window_start
    if window_end is not None:
        keep &= t <= window_end
    if not keep.any():
        msg = f'no samples in the window [{window_start}, {window_end}] s'
        raise ValueError(msg)
    series = [np.asarray(a, dtype=float)[keep] for a in (x, y, theta, x_ref, y_ref, theta_ref)]
    e = error_components(*series)
    distance = np.hypot(e.x, e.y)
    zeros = np.zeros_like(distance)
    tk = t[keep]
    return TrackingMetrics(
        rmse_x=rmse(series[0], series[3]),
        rmse_y=rmse(series[1], series[4]),
        rmse_position=rmse(distance, zeros),
        max_position_error=float(distance.max()),
        rmse_heading=rmse(e.heading, zeros),
        rmse_along_track=rmse(e.along, zeros),
        rmse_cross_track=rmse(e.cross, zeros),
        samples=int(tk.size),
        t_start=float(tk[0]),
        t_end=float(tk[-1]),
    )


@dataclass
class RunningRmse:
    """Eq. (17) accumulated sample by sample, for a live run (one pass, O(1) memory)."""

    sum_x2: float = 0.0   # [m^2]
    sum_y2: float = 0.0   # [m^2]
    samples: int = 0

    def add(self, error_x: float, error_y: float) -> None:
        """Add one sample's x and y error [m]."""
        self.sum_x2 += error_x * error_x
        self.sum_y2 += error_y * error_y
        self.samples += 1

    @property
    def rmse_x(self) -> float:
        """Return the RMSE on x so far [m] (0 before the first sample)."""
        return math.sqrt(self.sum_x2 / self.samples) if self.samples else 0.0

    @property
    def rmse_y(self) -> float:
        """Return the RMSE on y so far [m] (0 before the first sample)."""
        return math.sqrt(self.sum_y2 / self.samples) if self.samples else 0.0
