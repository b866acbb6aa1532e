"""
References for the controller to track, each sampled as a :class:`ReferenceSample`.

- :mod:`.reference`: :class:`ReferenceSample` (a point with its exact derivatives and the
  quantities of eqs. 1, 9 and 11 derived from them) and :func:`sample_times`;
- :mod:`.analytic`: closed-form curves (circle, figure-eight, line; the line's speed
  profiles are timed like waypoints);
- :mod:`.sampled`: references from samples: a C2 spline through time-stamped poses,
  dwells and reverse stretches, and the time law for untimed poses (:class:`Waypoints`);
- :mod:`.identification`: steps and chirps in speed and yaw rate inside a square, the run
  ``ddt identify`` fits a base's dead time and lag from.

A trajectory is any value with ``sample(t) -> ReferenceSample`` for scalar or array t [s];
``TRAJECTORY_TYPES`` names the kinds a scenario file can give.
"""

from typing import Union

from .analytic import Circle, FigureEight, Line
from .identification import Identification
from .reference import ReferenceSample, sample_times, Time
from .sampled import SampledReference, SampleError, timed_reference, TimedPoint, Waypoints

Trajectory = Union[Circle, FigureEight, Line, Identification, Waypoints]

TRAJECTORY_TYPES = {
    'circle': Circle,
    'figure_eight': FigureEight,
    'line': Line,
    'identification': Identification,
    'waypoints': Waypoints,
}


__all__ = ['Circle', 'FigureEight', 'Identification', 'Line', 'ReferenceSample',
           'SampledReference', 'SampleError', 'sample_times', 'Time', 'timed_reference',
           'TimedPoint', 'Trajectory', 'TRAJECTORY_TYPES', 'Waypoints']
