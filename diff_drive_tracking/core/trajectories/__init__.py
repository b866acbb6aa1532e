"""
References for the controller to track, each sampled as a :class:`ReferenceSample`.

- :mod:`.reference`: :class:`ReferenceSample` (a point with its exact derivatives and the
  quantities of eqs. 1, 9 and 11 derived from them) and :func:`sample_times`;
- :mod:`.analytic`: closed-form curves (circle, figure-eight, line).

A trajectory is any value with ``sample(t) -> ReferenceSample`` for scalar or array t [s];
``TRAJECTORY_TYPES`` names the kinds a scenario file can give.
"""

from typing import Union

from .analytic import Circle, FigureEight, Line
from .reference import ReferenceSample, sample_times, Time

Trajectory = Union[Circle, FigureEight, Line]

TRAJECTORY_TYPES = {
    'circle': Circle,
    'figure_eight': FigureEight,
    'line': Line,
}


__all__ = ['Circle', 'FigureEight', 'Line', 'ReferenceSample', 'sample_times', 'Time',
           'Trajectory', 'TRAJECTORY_TYPES']
