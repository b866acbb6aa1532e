"""
The stable tracking law of Kanayama, Kimura, Miyazaki and Noguchi (1990).

Y. Kanayama, Y. Kimura, F. Miyazaki, T. Noguchi, "A stable tracking control method for an
autonomous mobile robot", Proc. IEEE ICRA 1990, pp. 384-389. The posture error is taken in
the robot's frame,

    e_x  =  cos(theta) (x_r - x) + sin(theta) (y_r - y)
    e_y  = -sin(theta) (x_r - x) + cos(theta) (y_r - y)
    e_th =  theta_r - theta                                  (wrapped to [-pi, pi))

and the command is

    v     = v_r cos(e_th) + K_x e_x
    omega = omega_r + v_r (K_y e_y + K_th sin(e_th))

with v_r, omega_r the reference's speed and yaw rate (feedforward of the reference twist,
no acceleration). The paper proves e = 0 asymptotically stable (a Lyapunov function) for
K_x, K_y, K_th > 0 and v_r > 0; K_th = 2 sqrt(K_y) damps the lateral error critically.

Driven in reverse (v_r < 0) the lateral term keeps the sign of v_r, as it must (backing
up, the robot turns the other way to close a lateral gap), but the heading term takes
|v_r|: with v_r itself it would turn the robot away from the reference's heading. For
v_r >= 0 this is the paper's law unchanged.

The command goes through the limits every law shares (:func:`.limits.limit_command`).
The gains are the parameters ``kanayama.kx``, ``kanayama.ky`` and ``kanayama.kth``
(:class:`KanayamaParameters`).
"""

import abc
from dataclasses import dataclass
import math
from typing import NamedTuple, Optional, Tuple

import numpy as np

from . import registry
from .base import LawStep, MeasuredState, Preview, TrackingLaw
from .feedforward_feedback import ControllerConfig
from .limits import limit_command, limit_command_batch
from ..model import wrap_angle
from ..schema import check_fields, parameter
from ..trajectories import ReferenceSample


@dataclass(frozen=True)
class KanayamaParameters:
    """The law's gains (Kanayama et al. 1990, eq. of the module doc)."""

    kx: float = parameter(10.0, 'Gain on the along-track error [1/s] (v = v_r cos e_th + '
                          'kx e_x).', 0.0, 1e3, exclusive_minimum=True, unit='1/s')
    ky: float = parameter(64.0, 'Gain on the cross-track error [1/m^2] (omega = omega_r + '
                          'v_r (ky e_y + kth sin e_th)).', 0.0, 1e5, exclusive_minimum=True,
                          unit='1/m^2')
    kth: float = parameter(16.0, 'Gain on the heading error [1/m]; 2 sqrt(ky) damps '
                           'critically.', 0.0, 1e3, exclusive_minimum=True, unit='1/m')

    def __post_init__(self):
        check_fields(self, 'kanayama')


class PeerMemory(NamedTuple):
    """What a peer law keeps between periods: the speed it sent (for the rate limit)."""

    v: float                  # [m/s] the last commanded speed
    saturated: bool = False   # a limit cut the last command


class TwistLaw(TrackingLaw):
    """
    A law that gives (v, omega) directly (the peer laws): the shared limits and memory.

    :meth:`twist` is the law; :meth:`step` sends it through :func:`.limits.limit_command`
    from the speed sent last, which is all such a law remembers.
    """

    config: ControllerConfig

    @abc.abstractmethod
    def twist(self, measured: MeasuredState, reference: ReferenceSample) -> Tuple[float, float]:
        """Return the law's (v [m/s], omega [rad/s]) before the limits."""

    def start(self, measured: MeasuredState) -> PeerMemory:
        """Start from the measured speed."""
        return PeerMemory(measured.v)

    def step(self, measured: MeasuredState, reference: ReferenceSample, memory: PeerMemory,
             dt: float, preview: Optional[Preview] = None) -> LawStep:
        """Return the command of one period and the speed it sends."""
        v, omega = self.twist(measured, reference)
        c = self.config
        command, cut = limit_command(v, omega, memory.v, dt, c.max_linear_speed,
                                     c.max_angular_speed, c.max_linear_acceleration,
                                     c.saturation, c.geometry)
        return LawStep(command, PeerMemory(command.v, cut))


def robot_frame_error(x: float, y: float, theta: float,
                      reference: ReferenceSample) -> Tuple[float, float, float]:
    """Return (e_x, e_y, e_th) of the reference in the robot's frame [m, m, rad]."""
    c, s = math.cos(theta), math.sin(theta)
    dx, dy = reference.x - x, reference.y - y
    return c * dx + s * dy, -s * dx + c * dy, wrap_angle(reference.heading - theta)


def kanayama_twist(config: ControllerConfig, e_x: float, e_y: float, e_th: float,
                   v_r: float, omega_r: float) -> Tuple[float, float]:
    """Return (v, omega) of the law before the limits [m/s, rad/s]."""
    k = config.parameters
    v = v_r * math.cos(e_th) + k.kx * e_x
    omega = omega_r + v_r * k.ky * e_y + abs(v_r) * k.kth * math.sin(e_th)
    return v, omega


@dataclass(frozen=True)
class Kanayama(TwistLaw):
    """Kanayama et al. 1990 as a :class:`~.base.TrackingLaw` (gains in ``config``)."""

    config: ControllerConfig

    def twist(self, measured: MeasuredState, reference: ReferenceSample) -> Tuple[float, float]:
        """Return Kanayama's (v, omega) from the posture error in the robot's frame."""
        x, y, theta = measured.pose
        e_x, e_y, e_th = robot_frame_error(x, y, theta, reference)
        return kanayama_twist(self.config, e_x, e_y, e_th, float(reference.speed),
                              float(reference.angular_rate))


class BatchPeerMemory(NamedTuple):
    """:class:`PeerMemory` of N runs."""

    v: np.ndarray
    saturated: np.ndarray


def start_peer_batch(x: np.ndarray, theta: np.ndarray, v: np.ndarray) -> BatchPeerMemory:
    """Return the peer laws' start memory for every run."""
    return BatchPeerMemory(v.copy(), np.zeros(x.shape, bool))


def step_batch(config: ControllerConfig, gains: Tuple[np.ndarray, ...], x, y, theta, v,
               reference: ReferenceSample, memory: BatchPeerMemory, dt: float):
    """
    Run :meth:`Kanayama.step` for N runs at once (gains (K_x, K_y, K_th) per run).

    :return: v [m/s], omega [rad/s] and the new memories
    """
    kx, ky, kth = gains
    c, s = np.cos(theta), np.sin(theta)
    dx, dy = reference.x - x, reference.y - y
    e_x, e_y = c * dx + s * dy, -s * dx + c * dy
    e_th = wrap_angle(reference.heading - theta)
    v_r, omega_r = float(reference.speed), float(reference.angular_rate)
    v_law = v_r * np.cos(e_th) + kx * e_x
    omega = omega_r + v_r * ky * e_y + abs(v_r) * kth * np.sin(e_th)
    out_v, out_omega, cut = limit_command_batch(
        v_law, omega, memory.v, dt, config.max_linear_speed, config.max_angular_speed,
        config.max_linear_acceleration, config.saturation, config.geometry)
    return out_v, out_omega, BatchPeerMemory(out_v, cut)


PLUGIN = registry.LawPlugin(
    'kanayama', 'Kanayama', 'Kanayama et al. 1990, the classic stable tracking law',
    Kanayama, KanayamaParameters,
    batch=(start_peer_batch, step_batch, lambda c: (c.parameters.kx, c.parameters.ky,
                                                    c.parameters.kth)),
    tuned=('kx', 'ky', 'kth'),
    space=registry.TuningSpace(
        'kanayama', registry.geometric(0.3, 30.0, 9), registry.geometric(1.0, 1000.0, 7),
        lambda a, b: (a, b, 2.0 * math.sqrt(b)), ((2,), (0,), (1,)),
        (('kx', 0.3, 30.0), ('ky', 1.0, 1000.0), ('kth_over_critical', 0.25, 4.0)),
        lambda kx, ky, factor: (kx, ky, factor * 2.0 * math.sqrt(ky))))
