"""
The command limits every law shares: one place that knows speeds, yaw rate and wheels.

:func:`limit_scale` returns the single factor that brings a command (v, omega) within the
linear speed, yaw rate and wheel speed limits. Scaling both by one factor keeps the
curvature omega / v, so a saturated robot slows down along the arc it was commanded to
follow instead of leaving it (clamping v and omega separately bends the path).
:func:`clamp` is the plain symmetric clamp.
"""

from ..model import DiffDriveGeometry, Twist2D

SATURATIONS = ('independent', 'curvature')


def clamp(value: float, limit: float) -> float:
    """Return value clamped to [-limit, limit]."""
    return min(max(value, -limit), limit)


def limit_scale(command: Twist2D, max_linear_speed: float, max_angular_speed: float,
                geometry: DiffDriveGeometry) -> float:
    """
    Return the factor in (0, 1] that brings ``command`` within every limit.

    :param command: the command before limiting
    :param max_linear_speed: |v| limit [m/s]
    :param max_angular_speed: |omega| limit [rad/s]
    :param geometry: wheel radius, track width and wheel speed limit (inf: none)
    :return: 1.0 when the command is within the limits, else the largest factor that is
    """
    scale = 1.0
    if abs(command.v) > max_linear_speed:
        scale = min(scale, max_linear_speed / abs(command.v))
    if abs(command.omega) > max_angular_speed:
        scale = min(scale, max_angular_speed / abs(command.omega))
    peak = max(abs(rate) for rate in geometry.wheel_speeds(command))
    if peak > geometry.max_wheel_speed:
        scale = min(scale, geometry.max_wheel_speed / peak)
    return scale
