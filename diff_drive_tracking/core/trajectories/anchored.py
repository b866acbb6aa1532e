"""
A trajectory moved and turned so that it starts at a given pose (``anchor: robot``).

A user who puts a robot on the floor expects the reference to start where the robot is,
facing where it faces. :func:`anchored` returns the trajectory under the rigid motion of
the plane that maps its start pose (the position at t = 0 and the heading there) onto the
robot's pose: every position is rotated about the start and moved, every velocity,
acceleration and jerk rotated. A rigid motion keeps the speed, the curvature and the yaw
rate, so the trajectory is the same trajectory, only elsewhere.
"""

from dataclasses import dataclass
import math
from typing import Any

import numpy as np

from .reference import ReferenceSample, Time
from ..model import Pose2D


@dataclass(frozen=True)
class Anchored:
    """``trajectory`` under the rigid motion (rotation ``turn``, then the shift)."""

    trajectory: Any        # anything with sample(t) -> ReferenceSample
    turn: float            # [rad] the rotation about the origin
    shift_x: float         # [m] then this shift
    shift_y: float         # [m]

    def sample(self, t: Time) -> ReferenceSample:
        """Return the moved trajectory's sample at t [s] (scalar or array)."""
        s = self.trajectory.sample(t)
        c, n = math.cos(self.turn), math.sin(self.turn)

        def rotated(a, b):
            return c * a - n * b, n * a + c * b

        x, y = rotated(s.x, s.y)
        vx, vy = rotated(s.vx, s.vy)
        ax, ay = rotated(s.ax, s.ay)
        jx, jy = rotated(s.jx, s.jy)
        rest = s.rest_heading + self.turn
        if isinstance(s.x, float):
            x, y, vx, vy = float(x), float(y), float(vx), float(vy)
            ax, ay, jx, jy, rest = float(ax), float(ay), float(jx), float(jy), float(rest)
        else:
            rest = np.asarray(rest)[()]
        return ReferenceSample(s.t, x + self.shift_x, y + self.shift_y, vx, vy, ax, ay, jx, jy,
                               s.direction, rest)


def anchored(trajectory: Any, pose: Pose2D) -> Anchored:
    """
    Return ``trajectory`` moved and turned so that it starts at ``pose``, heading included.

    :param trajectory: any trajectory (``sample(t) -> ReferenceSample``)
    :param pose: where the robot stands [m, m, rad]
    """
    start = trajectory.sample(0.0)
    turn = pose.theta - float(start.heading)
    c, n = math.cos(turn), math.sin(turn)
    x0, y0 = float(start.x), float(start.y)
    return Anchored(trajectory, turn, pose.x - (c * x0 - n * y0), pose.y - (n * x0 + c * y0))
