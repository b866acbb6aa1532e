"""
The command limits every law shares: one place that knows speeds, yaw rate and wheels.

:func:`limit_scale` returns the single factor that brings a command (v, omega) within the
linear speed, yaw rate and wheel speed limits. Scaling both by one factor keeps the
curvature omega / v, so a saturated robot slows down along the arc it was commanded to
follow instead of leaving it (clamping v and omega separately bends the path).
:func:`clamp` is the plain symmetric clamp. :func:`limit_command` applies them to a law
that computes v itself (the peer laws): the change of v is bounded by the acceleration
limit, then v and omega by ``saturation``, as the paper's law does with its integrator.
"""

from typing import Tuple

import numpy as np

from ..model import DiffDriveGeometry, Twist2D

SATURATIONS = ('independent', 'curvature')


def clamp(value: float, limit: float) -> float:
    """Return value clamped to [-limit, limit] (NaN stays NaN)."""
    return -limit if value < -limit else limit if value > limit else value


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


def limit_command(v: float, omega: float, v_last: float, dt: float, max_linear_speed: float,
                  max_angular_speed: float, max_linear_acceleration: float,
                  saturation: str, geometry: DiffDriveGeometry) -> Tuple[Twist2D, bool]:
    """
    Return the command (v, omega) within every limit, and whether a limit cut it.

    :param v_last: the speed sent the period before [m/s]
    :param dt: the control period [s], > 0
    :param saturation: ``independent`` (clamp v and omega each) or ``curvature`` (scale both
        by :func:`limit_scale`)
    """
    rate = (v - v_last) / dt
    limited_rate = clamp(rate, max_linear_acceleration)
    speed = v_last + limited_rate * dt if limited_rate != rate else v
    if saturation == 'curvature':
        scale = limit_scale(Twist2D(speed, omega), max_linear_speed, max_angular_speed,
                            geometry)
        command = Twist2D(speed * scale, omega * scale)
        cut = scale < 1.0
    else:
        command = Twist2D(clamp(speed, max_linear_speed), clamp(omega, max_angular_speed))
        cut = command.v != speed or command.omega != omega
    return command, cut or limited_rate != rate


def clamp_batch(value, limit):
    """Return :func:`clamp` elementwise."""
    return np.minimum(np.maximum(value, -limit), limit)


def limit_scale_batch(v: np.ndarray, omega: np.ndarray, max_linear_speed: float,
                      max_angular_speed: float, geometry: DiffDriveGeometry) -> np.ndarray:
    """Return :func:`limit_scale` of every run's command (v, omega)."""
    scale = np.ones_like(v)
    with np.errstate(divide='ignore', invalid='ignore'):
        speed, rate = np.abs(v), np.abs(omega)
        scale = np.where(speed > max_linear_speed,
                         np.minimum(scale, max_linear_speed / speed), scale)
        scale = np.where(rate > max_angular_speed,
                         np.minimum(scale, max_angular_speed / rate), scale)
        left, right = geometry.wheel_speeds(Twist2D(v, omega))
        peak = np.maximum(np.abs(left), np.abs(right))
        return np.where(peak > geometry.max_wheel_speed,
                        np.minimum(scale, geometry.max_wheel_speed / peak), scale)


def limit_command_batch(v, omega, v_last, dt: float, max_linear_speed: float,
                        max_angular_speed: float, max_linear_acceleration: float,
                        saturation: str, geometry: DiffDriveGeometry):
    """Return :func:`limit_command` of every run: v, omega and the cut flags (arrays)."""
    rate = (v - v_last) / dt
    limited_rate = clamp_batch(rate, max_linear_acceleration)
    speed = np.where(limited_rate != rate, v_last + limited_rate * dt, v)
    if saturation == 'curvature':
        scale = limit_scale_batch(speed, omega, max_linear_speed, max_angular_speed, geometry)
        out_v, out_omega = speed * scale, omega * scale
        cut = scale < 1.0
    else:
        out_v = clamp_batch(speed, max_linear_speed)
        out_omega = clamp_batch(omega, max_angular_speed)
        cut = (out_v != speed) | (out_omega != omega)
    return out_v, out_omega, cut | (limited_rate != rate)
