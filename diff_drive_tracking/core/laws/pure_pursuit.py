"""
Pure pursuit on the timed reference: steer along the arc to a point ahead on the trajectory.

R. C. Coulter, "Implementation of the Pure Pursuit Path Tracking Algorithm", CMU-RI-TR-92-01
(1992). The robot drives the circular arc, tangent to its heading, that passes through a
goal point on the path ahead; with the goal at (x_l, y_l) in the robot's frame and
L^2 = x_l^2 + y_l^2, that arc has the curvature

    kappa = 2 y_l / L^2

(Coulter's eq. for the arc through the goal point), and the command is omega = v kappa.

On a timed reference the goal point is the reference ``lookahead_time`` ahead of the
present (:meth:`..trajectories.ReferenceSample.shifted`, exact to the jerk), and the speed
is the reference's, v = v_r: no feedback on the error along the path (a robot pushed back
stays behind in time). L^2 is floored at ``min_lookahead`` squared, so that a goal point on
top of the robot gives no unbounded turn. Driven in reverse (v_r < 0) the goal point lies
behind the robot, and the same curvature, driven backwards, reaches it.

The command goes through the limits every law shares (:func:`.limits.limit_command`).
Its parameters are ``pure_pursuit.lookahead_time`` and ``pure_pursuit.min_lookahead``.
"""

from dataclasses import dataclass
import math
from typing import Tuple

import numpy as np

from . import registry
from .base import MeasuredState
from .feedforward_feedback import ControllerConfig
from .kanayama import BatchPeerMemory, start_peer_batch, TwistLaw
from .limits import limit_command_batch
from ..schema import check_fields, parameter
from ..trajectories import ReferenceSample


@dataclass(frozen=True)
class PurePursuitParameters:
    """Where the goal point is, and how close it may be."""

    lookahead_time: float = parameter(
        0.5, 'The goal point is the reference this far ahead [s]; short oscillates, long '
        'cuts corners.', 0.0, 10.0, exclusive_minimum=True, unit='s')
    min_lookahead: float = parameter(
        0.05, 'Floor of the goal distance [m]; bounds the turn when the goal is on the '
        'robot.', 0.0, 10.0, exclusive_minimum=True, unit='m')

    def __post_init__(self):
        check_fields(self, 'pure_pursuit')


def goal_point(reference: ReferenceSample, lookahead_time: float) -> Tuple[float, float]:
    """Return the goal point (x, y) [m]: the reference ``lookahead_time`` [s] ahead."""
    ahead = reference.shifted(lookahead_time)
    return float(ahead.x), float(ahead.y)


def pursuit_curvature(x: float, y: float, theta: float, goal: Tuple[float, float],
                      min_lookahead: float) -> float:
    """Return kappa = 2 y_l / L^2 [1/m] of the arc from the pose to the goal point."""
    dx, dy = goal[0] - x, goal[1] - y
    c, s = math.cos(theta), math.sin(theta)
    x_l, y_l = c * dx + s * dy, -s * dx + c * dy
    return 2.0 * y_l / max(x_l * x_l + y_l * y_l, min_lookahead * min_lookahead)


@dataclass(frozen=True)
class PurePursuit(TwistLaw):
    """Pure pursuit as a :class:`~.base.TrackingLaw` (lookahead in ``config``)."""

    config: ControllerConfig

    def twist(self, measured: MeasuredState, reference: ReferenceSample) -> Tuple[float, float]:
        """Return the reference speed and the yaw rate that arcs to the goal point."""
        p = self.config.parameters
        goal = goal_point(reference, p.lookahead_time)
        v = float(reference.speed)
        return v, v * pursuit_curvature(*measured.pose, goal, p.min_lookahead)


def step_batch(config: ControllerConfig, gains: Tuple[np.ndarray, ...], x, y, theta, v,
               reference: ReferenceSample, memory: BatchPeerMemory, dt: float):
    """
    Run :meth:`PurePursuit.step` for N runs at once (``gains``: the lookahead time per run).

    :return: v [m/s], omega [rad/s] and the new memories
    """
    (lookahead,) = gains
    half, sixth = 0.5 * lookahead * lookahead, lookahead * lookahead * lookahead / 6.0
    # the goal point of every run: ReferenceSample.shifted with its lookahead time
    goal_x = reference.x + reference.vx * lookahead + reference.ax * half + \
        reference.jx * sixth
    goal_y = reference.y + reference.vy * lookahead + reference.ay * half + \
        reference.jy * sixth
    dx, dy = goal_x - x, goal_y - y
    c, s = np.cos(theta), np.sin(theta)
    x_l, y_l = c * dx + s * dy, -s * dx + c * dy
    floor = config.parameters.min_lookahead * config.parameters.min_lookahead
    v_r = float(reference.speed)
    omega = v_r * (2.0 * y_l / np.maximum(x_l * x_l + y_l * y_l, floor))
    v_law = np.full_like(x, v_r)
    out_v, out_omega, cut = limit_command_batch(
        v_law, omega, memory.v, dt, config.max_linear_speed, config.max_angular_speed,
        config.max_linear_acceleration, config.saturation, config.geometry)
    return out_v, out_omega, BatchPeerMemory(out_v, cut)


PLUGIN = registry.LawPlugin(
    'pure_pursuit', 'PP', 'pure pursuit on the timed reference', PurePursuit,
    PurePursuitParameters,
    batch=(start_peer_batch, step_batch, lambda c: (c.parameters.lookahead_time,)),
    tuned=('lookahead_time',),
    space=registry.TuningSpace(
        'lookahead', registry.geometric(0.05, 3.0, 9), (None,), lambda a, b: (a,), ((0,),),
        (('lookahead_time', 0.05, 3.0),), lambda a: (a,)))
