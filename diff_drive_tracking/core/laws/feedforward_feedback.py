"""
The feedforward-feedback tracking law of the paper (``shared/PAPER.md``, section 3).

One member of :mod:`diff_drive_tracking.core.laws` (:class:`FeedforwardFeedback`); its
memory is the speed integrator of eq. (16).

The robot's position is treated as two double integrators, eq. (9): state
X = [x, xdot, y, ydot], input U = [xdd, ydd], output Y = [x, y] (eq. 10). The law is

    U = K (X_d - X) + u_inv                                              (eq. 12)

with u_inv = [xdd_d, ydd_d] the reference acceleration (eq. 11) and K block-diagonal
(eq. 13): k1, k2 act on the x error and its rate, k3, k4 on y. U is mapped to the unicycle
inputs by inverting eqs. (14)-(15):

    vdot  =  cos(theta) u1 + sin(theta) u2
    omega = (-sin(theta) u1 + cos(theta) u2) / v                         (eq. 16)

omega is sent to the robot directly; vdot is integrated into the commanded speed v (the
dynamic extension of Fig. 2). The three controllers the paper compares share this one code
path and differ only in which terms of eq. (12) are kept: ``ff`` keeps u_inv, ``fb`` keeps
K (X_d - X), ``ff_fb`` keeps both.

Corner cases handled here, not by the caller:

- **Zero speed.** eq. (16) divides by v, which is 0 at a standstill. Above ``min_speed``
  the law is the paper's, 1 / v. Below it, 1 / v is replaced by sigma / min_speed, where
  sigma = clip(v_d / min_speed, -1, 1) follows the reference's signed speed v_d: so
  omega stays finite (at most |U| / min_speed), turns the robot towards where the
  reference goes when it leaves, and passes smoothly through zero where the reference
  reverses (a cusp: v_d crosses zero, and so does sigma, instead of the divisor's sign
  flipping from +min_speed to -min_speed, which would flip omega). A reference at rest
  (a goal, a dwell) gives sigma = 0: the robot does not spin on the spot. vdot needs no
  guard.
- **Turn gain** (``turn_gain`` k_t > 0). Near a standstill the guard's yaw rate is
  |U| sin(phi) / min_speed, phi the angle from the heading to U: a heading loop of gain
  |U| / min_speed, 60 1/s for a 3 m/s^2 demand, faster than a lagging base or poses that
  arrive 100 ms late can follow (omega then swings between its limits, and a
  curvature-keeping saturation scales v down to almost nothing each period). With k_t the
  floor of the divisor is max(min_speed, |U| / k_t), so below that speed
  omega = sigma k_t sin(phi): the robot turns towards U at most at rate k_t, then pulls
  away. Where |v| >= |U| / k_t, eq. (16) is unchanged. 0 leaves the floor at min_speed
  (the paper's law).
- **Direction** (``direction: reference``). X of eq. (9) holds no heading: (v, theta) and
  (-v, theta + pi) have the same velocity, so eq. (16) can follow the reference backwards,
  and does once it is there (after a turn of the robot by about pi, or a late start).
  With ``reference``, when the integrated v has the sign opposite to sigma while the
  robot faces away from the reference's heading (sigma (cos(theta) xdot_d +
  sin(theta) ydot_d) < 0), v is still eq. (16)'s, but omega is the guard's heading loop
  towards the reference's heading instead: omega = (|U| / floor) wrap(theta_d - theta),
  the gain the guard has towards U (k_t once |U| / k_t is above min_speed), the
  shorter way round; facing within ``NEARLY_AWAY`` (18 degrees) of exactly away, where
  the two ways are about as long, the way U points (to the side where the reference is,
  as Kanayama's e_y term decides where sin(e_theta) vanishes). So the robot backs on
  towards the reference while it turns to face its way, as a robot turned round behind
  the reference does with Kanayama's law; once it faces the reference's way
  (|theta_d - theta| < pi / 2) the rule ends, v passes through zero where U asks, and it
  drives the reference's way. Braking to rest first and turning on the spot instead
  leaves the robot standing while the reference runs on (docs/robustness.md, section 4).
  A robot facing the reference's way may still back off (it is ahead of the reference,
  say); ``free`` (the paper's) allows either sense always.
- **Saturation.** vdot is clamped to max_linear_acceleration. Then, with ``saturation:
  independent`` (the paper's), the speed integrator is clamped to max_linear_speed and omega
  to max_angular_speed, each on its own; with ``saturation: curvature`` v and omega are
  scaled by one factor that keeps every limit, the wheels' included
  (:func:`.limits.limit_scale`), so the curvature omega / v stays the commanded one. Below
  the divisor's floor, though, omega is the zero-speed guard's heading loop, and omega / v
  is no arc the robot is to follow: there v and omega are each clamped to their own limit
  first, and only the wheels' limit scales both (so too where the reference direction
  sets omega). Scaling v down by the yaw-rate limit as well stalled the robot while it
  turned towards a reference it had to catch up with.
  Either way the integrator holds the speed that was sent (back-calculation: it cannot
  wind up beyond what the base was asked to do).
- **Integral action** (``integral_time`` T_i > 0, with feedback only). A persistent
  disturbance (a speed the base does not reach, a push, a slope) leaves a steady error
  with eq. (12) alone. The position error is integrated in the reference's frame (along
  and across the direction of travel, where such errors stay constant on a curve) and
  ki = min(k1, k3) / T_i times the integral is added to U, rotated back, as the integral
  time of a PID adds e / T_i to the proportional term. The error polynomial
  s^3 + k2 s^2 + k1 s + ki of each axis is stable for k1 k2 > ki, that is for
  T_i > 1 / k2 (and 1 / k4). Anti-windup: the integral stops while the command is
  saturated, and its term is bounded by ``integral_limit``. It is also conditional: it
  integrates only while the robot is near the reference, |e| + |e'| / w_n within
  ``integral_band`` (w_n = sqrt(min(k1, k3)), so |e'| / w_n is about where the error is
  heading within one time constant of the loop). A persistent disturbance leaves a small
  error, which it removes; a transient (a kick, a localization correction, a late start)
  leaves a large one, which the proportional and derivative terms remove, and which would
  otherwise wind the integral up and take tens of seconds to unwind.
- **Non-finite input.** A NaN or Inf in the measured state or the reference raises
  ValueError instead of producing a NaN command.
"""

from dataclasses import dataclass, replace
import math
from typing import Any, NamedTuple, Optional, Tuple

import numpy as np

from . import registry
from .base import Law, LawStep, MeasuredState, Preview, TrackingLaw
from .limits import clamp, clamp_batch, limit_scale, limit_scale_batch, SATURATIONS
from ..estimation import EstimatorConfig
from ..model import DiffDriveGeometry, Twist2D, wrap_angle
from ..schema import check_fields, parameter
from ..trajectories import ReferenceSample
from ..trajectories.reference import MOVING

# [rad] facing away from the reference's heading within this of exactly, the two ways
# round differ by less than 2 NEARLY_AWAY: the reference direction turns the way U points
NEARLY_AWAY = 0.1 * math.pi

DIRECTIONS = ('free', 'reference')   # the sense of travel: any (eq. 16), the reference's


@dataclass(frozen=True)
class Gains:
    """The four non-zero entries of K in eq. (13)."""

    k1: float   # [1/s^2] x position error
    k2: float   # [1/s]   x velocity error
    k3: float   # [1/s^2] y position error
    k4: float   # [1/s]   y velocity error

    def __post_init__(self):
        for name in ('k1', 'k2', 'k3', 'k4'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                msg = f'{name} must be > 0 for a stable closed loop, got {value!r}'
                raise ValueError(msg)
            # plain floats (a gain from a numpy search would make every product numpy's)
            object.__setattr__(self, name, float(value))

    @classmethod
    def from_poles(cls, natural_frequency_x: float, damping_x: float,
                   natural_frequency_y: float, damping_y: float) -> 'Gains':
        """
        Place the closed-loop poles of each axis.

        With U = K (X_d - X) + u_inv the error e of one axis obeys
        e'' + k2 e' + k1 e = 0, so k1 = wn^2 and k2 = 2 zeta wn give the characteristic
        polynomial s^2 + 2 zeta wn s + wn^2 (likewise k3, k4 for y).

        :param natural_frequency_x: wn of the x axis [rad/s], > 0
        :param damping_x: zeta of the x axis, > 0
        :param natural_frequency_y: wn of the y axis [rad/s], > 0
        :param damping_y: zeta of the y axis, > 0
        :return: the gains
        """
        return cls(k1=natural_frequency_x ** 2, k2=2.0 * damping_x * natural_frequency_x,
                   k3=natural_frequency_y ** 2, k4=2.0 * damping_y * natural_frequency_y)

    @classmethod
    def from_lqr(cls, q_position_x: float, q_velocity_x: float, r_x: float,
                 q_position_y: float, q_velocity_y: float, r_y: float) -> 'Gains':
        """
        Return the continuous LQR gains of each double-integrator axis of eq. (9).

        Each axis is e' = A e + B u with A = [[0, 1], [0, 0]], B = [0, 1]^T (e the error
        of position and velocity, u the feedback part of U in eq. 12) and the cost
        integral of q_p e_p^2 + q_v e_v^2 + r u^2. The algebraic Riccati equation
        A^T P + P A - P B B^T P / r + Q = 0 has, for this pair, the closed-form solution
        with K = B^T P / r = [k_p, k_v]:

            k_p = sqrt(q_p / r),    k_v = sqrt(q_v / r + 2 k_p)

        (from the three entries of the Riccati equation: k_p^2 = q_p / r,
        k_v^2 = q_v / r + 2 k_p). The closed loop is s^2 + k_v s + k_p, stable for every
        q_p > 0, q_v >= 0, r > 0; with q_v = 0 its damping is 1 / sqrt(2).

        :param q_position_x: weight of the x position error [1/m^2], > 0
        :param q_velocity_x: weight of the x velocity error [s^2/m^2], >= 0
        :param r_x: weight of the x acceleration input [s^4/m^2], > 0
        :return: k1 = k_p, k2 = k_v of x; k3, k4 likewise of y
        """
        def axis(q_position: float, q_velocity: float, r: float, name: str):
            if not (q_position > 0.0 and q_velocity >= 0.0 and r > 0.0 and
                    all(math.isfinite(v) for v in (q_position, q_velocity, r))):
                msg = (f'LQR weights of {name} must be q_position > 0, q_velocity >= 0, '
                       f'r > 0, got {q_position!r}, {q_velocity!r}, {r!r}')
                raise ValueError(msg)
            k_position = math.sqrt(q_position / r)
            return k_position, math.sqrt(q_velocity / r + 2.0 * k_position)
        k1, k2 = axis(q_position_x, q_velocity_x, r_x, 'x')
        k3, k4 = axis(q_position_y, q_velocity_y, r_y, 'y')
        return cls(k1, k2, k3, k4)

    @property
    def matrix(self) -> np.ndarray:
        """Return K as the 2x4 matrix of eq. (13)."""
        return np.array([[self.k1, self.k2, 0.0, 0.0],
                         [0.0, 0.0, self.k3, self.k4]])


@dataclass(frozen=True)
class ControllerConfig:
    """Everything the law needs besides the state: variant, gains, guard and limits."""

    law: Law = Law.FF_FB
    gains: Gains = Gains.from_poles(2.0, 1.0, 2.0, 1.0)
    # the paper's law as written; the node's defaults for a real base are core.defaults'
    # REAL_BASE. Each field states its range and meaning once (the node's rows come from
    # them, core.parameters.controller)
    min_speed: float = parameter(
        0.05, 'Zero-speed guard of eq. (16) [m/s]: the divisor of omega is never smaller; '
        'too small gives violent turns at standstill.', 0.0, 10.0, exclusive_minimum=True,
        unit='m/s')
    max_linear_speed: float = parameter(
        1.0, 'Commanded speed limit [m/s]; above the base limit the base saturates '
        'instead.', 0.0, 20.0, exclusive_minimum=True, unit='m/s')
    max_angular_speed: float = parameter(
        3.0, 'Commanded yaw rate limit [rad/s].', 0.0, 50.0, exclusive_minimum=True,
        unit='rad/s')
    max_linear_acceleration: float = parameter(
        2.0, 'Limit of vdot [m/s^2], also the deceleration used to bring the robot to '
        'rest.', 0.0, 50.0, exclusive_minimum=True, unit='m/s^2')
    integral_time: float = parameter(
        0.0, 'Integral time T_i of the integral action on the position error [s] (ki = k1 '
        '/ T_i); 0 switches it off and a persistent disturbance then leaves a steady '
        'error; must exceed 1 / k2 and 1 / k4, or the loop is unstable.', 0.0, 1e4,
        unit='s')
    integral_limit: float = parameter(
        0.5, 'Bound of the integral term [m/s^2] (anti-windup).', 0.0, 50.0,
        exclusive_minimum=True, unit='m/s^2')
    integral_band: float = parameter(
        0.02, 'The integral action integrates only while the position error plus its rate '
        'over the loop frequency is within this [m] (conditional integration); too large '
        'and a kick or a late start winds it up for tens of seconds, too small and a slip '
        'larger than it is left to the speed estimate.', 0.0, 100.0,
        exclusive_minimum=True, unit='m')
    saturation: str = parameter(
        'independent', 'curvature: scale v and omega together so that no limit (wheels '
        'included) is passed and the robot stays on the commanded arc (laws ff, fb, ff_fb: '
        'below the floor of eq. (16), where omega is the turn of the zero-speed guard and '
        'no arc, each is clamped alone and only the wheels scale both); independent: clamp '
        'each alone (the paper), which bends the path.', choices=SATURATIONS)
    turn_gain: float = parameter(
        0.0, 'laws ff, fb, ff_fb: bound of the heading loop at low speed [1/s]: the divisor '
        'of eq. (16) is floored at |U| / turn_gain too, so a robot at rest turns at '
        'turn_gain sin(angle to U) at most, which late localization or a lagging base can '
        'follow; 0 leaves only min_speed (the paper).', 0.0, 1e3, unit='1/s')
    direction: str = parameter(
        'free', 'laws ff, fb, ff_fb: reference: a robot driving the reference backwards '
        '(facing away from it) backs on while it turns to the reference heading, then '
        'drives its way; free: either sense, as eq. (16) allows (the paper).',
        choices=DIRECTIONS)
    geometry: DiffDriveGeometry = DiffDriveGeometry()   # the base's wheels and limit
    estimator: EstimatorConfig = EstimatorConfig()      # where the law's state comes from
    # the law's own parameters (a peer law's dataclass, :mod:`.registry`); None: its
    # defaults. Those of another law (left from a change of law) give way to the defaults
    parameters: Any = None

    def __post_init__(self):
        object.__setattr__(self, 'law', Law(self.law))
        own = registry.plugin(self.law).parameters
        if own is None:
            object.__setattr__(self, 'parameters', None)
        elif not isinstance(self.parameters, own):
            object.__setattr__(self, 'parameters', own())
        check_fields(self, '')
        shortest = 1.0 / min(self.gains.k2, self.gains.k4)
        if not (self.integral_time == 0.0 or shortest < self.integral_time <= 1e4):
            msg = (f'integral_time must be 0 (off) or in ({shortest:g}, 1e4] s (longer than '
                   f'1 / k2 and 1 / k4, or the loop is unstable), got {self.integral_time!r}')
            raise ValueError(msg)

    def with_parameters(self, **changes) -> 'ControllerConfig':
        """Return the same configuration with some of the law's own parameters changed."""
        return replace(self, parameters=replace(self.parameters, **changes))

    @property
    def integral_gain(self) -> float:
        """Return ki = min(k1, k3) / T_i [1/s^3] (0 without integral action)."""
        if self.integral_time == 0.0:
            return 0.0
        return min(self.gains.k1, self.gains.k3) / self.integral_time


class ControlOutput(NamedTuple):
    """One step of the law: the command to send and its intermediate terms."""

    command: Twist2D     # (v, omega) to send for the next control period
    v_integrated: float  # [m/s] new state of the speed integrator (== command.v)
    vdot: float          # [m/s^2] the integrated rate from eq. (16), after limiting
    u: Tuple[float, float]   # [m/s^2] U = (u1, u2) of eq. (12)
    saturated: bool = False   # a limit cut the command this step


def measured_state_vector(measured: MeasuredState) -> Tuple[float, float, float, float]:
    """Return X = [x, xdot, y, ydot] of eq. (9) from pose and body speed (eq. 1)."""
    x, y, theta = measured.pose
    return x, measured.v * math.cos(theta), y, measured.v * math.sin(theta)


def _input(config: ControllerConfig, x: float, y: float, v: float, c: float, s: float,
           reference: ReferenceSample, extra) -> Tuple[float, float]:
    """Return U = (u1, u2) of eq. (12) in floats; c, s are cos and sin of the heading."""
    u1 = u2 = 0.0
    law = config.law
    if law.uses_feedforward:
        # feedforward: reference acceleration (eq. 11)
        u1, u2 = u1 + reference.ax, u2 + reference.ay
    if law.uses_feedback:
        # feedback on position and velocity error (eqs. 12, 13); K is block-diagonal, so
        # K (X_d - X) is k1 e_x + k2 e_xdot on x and k3 e_y + k4 e_ydot on y, with
        # X = [x, v cos(theta), y, v sin(theta)] of eq. (9)
        k = config.gains
        u1 += k.k1 * (reference.x - x) + k.k2 * (reference.vx - v * c)
        u2 += k.k3 * (reference.y - y) + k.k4 * (reference.vy - v * s)
        if extra is not None:
            # integral action on the position error (see the module doc)
            u1, u2 = u1 + extra[0], u2 + extra[1]
    return u1, u2


def control_input(config: ControllerConfig, measured: MeasuredState,
                  reference: ReferenceSample, extra=None) -> np.ndarray:
    """
    Return U of eq. (12) for the configured variant.

    :param config: law variant and gains
    :param measured: the robot's pose and speed
    :param reference: the reference at the same time
    :param extra: a further acceleration term [m/s^2] in the odom frame (the integral
        action), added when the variant uses feedback
    :return: U = [u1, u2] [m/s^2]
    """
    x, y, theta = measured.pose
    return np.array(_input(config, x, y, measured.v, math.cos(theta), math.sin(theta),
                           reference, extra))


def control_step(config: ControllerConfig, measured: MeasuredState,
                 reference: ReferenceSample, v_integrated: float, dt: float,
                 extra=None) -> ControlOutput:
    """
    Run one control period of the law.

    Plain floats throughout (one cycle costs a few microseconds; numpy on 2-vectors cost
    more than the arithmetic it did).

    :param config: law variant, gains, zero-speed guard and limits
    :param measured: the robot's pose and speed at the sampling instant
    :param reference: the reference sampled at the same instant (scalar sample)
    :param v_integrated: the speed integrator's state [m/s] (the last commanded v)
    :param dt: the control period [s], > 0
    :param extra: the integral action's acceleration [m/s^2] (odom frame), or None
    :return: the command to hold for the next period and the new integrator state
    :raises ValueError: on a non-finite input or a non-positive dt
    """
    _check_step(measured, reference, v_integrated, dt)
    x, y, theta = measured.pose
    v = measured.v
    c, s = math.cos(theta), math.sin(theta)
    u1, u2 = _input(config, x, y, v, c, s, reference, extra)
    # zero-speed guard: eq. (16) divides by v; below the floor the inverse follows the
    # reference's signed speed, continuous through a cusp (see the module doc)
    # transform of eq. (16): U -> (vdot, omega)
    vdot = c * u1 + s * u2
    lateral = -s * u1 + c * u2
    floor = config.min_speed
    if config.turn_gain:
        # the heading loop at low speed no faster than turn_gain (see the module doc)
        floor = max(floor, math.hypot(u1, u2) / config.turn_gain)
    sigma = clamp(float(reference.speed) / config.min_speed, 1.0)
    guarded = not abs(v_integrated) >= floor    # omega is the guard's, not eq. (16)'s
    if not guarded:
        omega = lateral / v_integrated
    else:
        omega = lateral * sigma / floor
    # saturation: acceleration first
    limited_vdot = clamp(vdot, config.max_linear_acceleration)
    v = unlimited_v = v_integrated + limited_vdot * dt
    if (config.direction == 'reference' and sigma * v < 0.0 and
            sigma * (c * reference.vx + s * reference.vy) < 0.0):
        # driving the reference backwards, facing away from it: back on towards it, and
        # turn towards the reference's heading with the guard's heading loop (module doc)
        turn = wrap_angle(reference.heading - theta)            # the shorter way round
        if abs(turn) > math.pi - NEARLY_AWAY and lateral * sigma * turn < 0.0:
            turn -= math.copysign(2.0 * math.pi, turn)           # the way U points
        omega = math.hypot(u1, u2) / floor * turn
        guarded = True
    v, limited_omega, saturated = _limited(config, v, omega, guarded)
    saturated = saturated or limited_vdot != vdot or v != unlimited_v
    # back-calculation: the integrator holds what is sent, and vdot says how it moved
    rate = limited_vdot if v == unlimited_v else (v - v_integrated) / dt
    return ControlOutput(Twist2D(v, limited_omega), v, rate, (u1, u2), saturated)


def _check_step(measured: MeasuredState, reference: ReferenceSample, v_integrated: float,
                dt: float) -> None:
    """Raise ValueError unless the state, the reference and dt are finite and dt > 0."""
    if not (all(map(math.isfinite, measured.pose)) and all(map(math.isfinite, reference)) and
            math.isfinite(measured.v) and math.isfinite(v_integrated) and math.isfinite(dt)):
        msg = 'control_step got a non-finite value in the state, reference or time step'
        raise ValueError(msg)
    if dt <= 0.0:
        msg = f'dt must be > 0 s, got {dt!r}'
        raise ValueError(msg)


def _limited(config: ControllerConfig, v: float, omega: float,
             guarded: bool) -> Tuple[float, float, bool]:
    """Return (v, omega) within the speed, yaw-rate and wheel limits, and whether cut."""
    if config.saturation == 'curvature':
        # one factor for v and omega keeps the curvature; the wheels' limit included.
        # Below the floor omega is the guard's heading loop, no arc: it and v are clamped
        # each alone first, and the wheels' limit then scales both (module doc)
        turning = omega
        if guarded:
            v = clamp(v, config.max_linear_speed)
            turning = clamp(omega, config.max_angular_speed)
        scale = limit_scale(Twist2D(v, turning), config.max_linear_speed,
                            config.max_angular_speed, config.geometry)
        return v * scale, turning * scale, scale < 1.0 or turning != omega
    # the paper's: the integrated speed (anti-windup), then the yaw rate, each alone
    unlimited_v = v
    v = clamp(v, config.max_linear_speed)
    limited_omega = clamp(omega, config.max_angular_speed)
    return v, limited_omega, v != unlimited_v or limited_omega != omega


class Memory(NamedTuple):
    """What the law keeps between periods."""

    v_integrated: float   # [m/s] the speed integrator of eq. (16) (the last commanded v)
    integral_along: float = 0.0    # [m s] integral of the error along the reference
    integral_cross: float = 0.0    # [m s] and across it (to its left)
    heading: float = 0.0           # [rad] the reference direction last seen moving
    saturated: bool = False        # the last command was cut by a limit


@dataclass(frozen=True)
class FeedforwardFeedback(TrackingLaw):
    """The paper's law as a :class:`~.base.TrackingLaw`; the variant is ``config.law``."""

    config: ControllerConfig

    def __post_init__(self):
        # asked every period: decided once
        integral = self.config.integral_gain != 0.0 and self.config.law.uses_feedback
        object.__setattr__(self, '_integral', integral)
        # [rad/s] the slower axis' natural frequency, sqrt(k1) or sqrt(k3)
        object.__setattr__(self, '_frequency',
                           math.sqrt(min(self.config.gains.k1, self.config.gains.k3)))

    def _near(self, measured: MeasuredState, reference: ReferenceSample, ex: float,
              ey: float) -> bool:
        """Return whether the error, with its rate over the loop's frequency, is in band."""
        theta, v = measured.pose.theta, measured.v
        rate = math.hypot(reference.vx - v * math.cos(theta), reference.vy - v * math.sin(theta))
        return math.hypot(ex, ey) + rate / self._frequency <= self.config.integral_band

    def start(self, measured: MeasuredState) -> Memory:
        """Start the speed integrator from the measured speed, the integral from zero."""
        return Memory(v_integrated=measured.v, heading=measured.pose.theta)

    def step(self, measured: MeasuredState, reference: ReferenceSample, memory: Memory,
             dt: float, preview: Optional[Preview] = None) -> LawStep:
        """Run :func:`control_step` with the integrator and integral action of ``memory``."""
        c = self.config
        if not self._integral:
            out = control_step(c, measured, reference, memory.v_integrated, dt)
            return LawStep(out.command, Memory(out.v_integrated, memory.integral_along,
                                               memory.integral_cross, memory.heading,
                                               out.saturated))
        heading = memory.heading
        if math.hypot(reference.vx, reference.vy) > MOVING:
            heading = math.atan2(reference.vy, reference.vx)
        cos_h, sin_h = math.cos(heading), math.sin(heading)
        ex, ey = reference.x - measured.pose.x, reference.y - measured.pose.y
        along, cross = memory.integral_along, memory.integral_cross
        if not memory.saturated and self._near(measured, reference, ex, ey):
            # anti-windup: integrate only while the last command was within the limits and
            # the robot is near the reference (conditional integration, module doc)
            along += (ex * cos_h + ey * sin_h) * dt
            cross += (-ex * sin_h + ey * cos_h) * dt
        bound = c.integral_limit / c.integral_gain
        along, cross = clamp(along, bound), clamp(cross, bound)
        a_along, a_cross = c.integral_gain * along, c.integral_gain * cross
        extra = (a_along * cos_h - a_cross * sin_h, a_along * sin_h + a_cross * cos_h)
        out = control_step(c, measured, reference, memory.v_integrated, dt, extra)
        return LawStep(out.command, Memory(out.v_integrated, along, cross, heading,
                                           out.saturated))


# --- the same law for many runs at once (:mod:`..batch`) ----------------------------------


class BatchMemory(NamedTuple):
    """:class:`Memory` of N runs, one array entry per run."""

    v_integrated: np.ndarray   # [m/s]
    integral_along: np.ndarray  # [m s]
    integral_cross: np.ndarray  # [m s]
    heading: np.ndarray        # [rad]
    saturated: np.ndarray      # bool


def start_batch(x: np.ndarray, theta: np.ndarray, v: np.ndarray) -> BatchMemory:
    """Return :meth:`FeedforwardFeedback.start` for every run (integrator from v)."""
    zero = np.zeros_like(x)
    return BatchMemory(v.copy(), zero, zero.copy(), theta.copy(), np.zeros(x.shape, bool))


def step_batch(config: ControllerConfig, gains: Tuple[np.ndarray, ...], x: np.ndarray,
               y: np.ndarray, theta: np.ndarray, v: np.ndarray, reference: ReferenceSample,
               memory: BatchMemory, dt: float) -> Tuple[np.ndarray, np.ndarray, BatchMemory]:
    """
    Run :meth:`FeedforwardFeedback.step` for N runs at once, as arrays over the runs.

    The same operations in the same order as :func:`control_step` and the integral action
    of :meth:`FeedforwardFeedback.step`, each branch as a choice per run, so a run of the
    batch follows its scalar run to rounding. Non-finite values are not checked here: the
    caller tests the command (the scalar step raises instead).

    :param config: variant, guard, limits and integral time, shared by the runs
    :param gains: (k1, k2, k3, k4) of eq. (13), each a scalar or one entry per run
    :param x: the law's state (x, y, theta and v: pose and speed), one entry per run
    :param reference: the reference at the same instant, scalar fields (shared)
    :param memory: the runs' memories; dt: the control period [s]
    :return: v [m/s], omega [rad/s] and the new memories
    """
    k1, k2, k3, k4 = gains
    extra = None
    along, cross, heading = memory.integral_along, memory.integral_cross, memory.heading
    integral = config.integral_gain != 0.0 and config.law.uses_feedback
    if integral:
        extra, along, cross, heading = _integral_batch(config, k1, k3, x, y, theta, v,
                                                       reference, memory, dt)
    # U of eq. (12), as control_input
    u1 = u2 = 0.0
    if config.law.uses_feedforward:
        u1, u2 = u1 + reference.ax, u2 + reference.ay
    c, s = np.cos(theta), np.sin(theta)
    if config.law.uses_feedback:
        xdot, ydot = v * c, v * s
        u1 = u1 + (k1 * (reference.x - x) + k2 * (reference.vx - xdot))
        u2 = u2 + (k3 * (reference.y - y) + k4 * (reference.vy - ydot))
        if extra is not None:
            u1, u2 = u1 + extra[0], u2 + extra[1]
    # eq. (16) with the zero-speed guard, then the limits, as control_step
    v_integrated = memory.v_integrated
    vdot = c * u1 + s * u2
    lateral = -s * u1 + c * u2
    floor = config.min_speed
    if config.turn_gain:
        floor = np.maximum(floor, np.hypot(u1, u2) / config.turn_gain)
    sigma = min(max(float(reference.speed) / config.min_speed, -1.0), 1.0)
    guarded = ~(np.abs(v_integrated) >= floor)     # omega is the guard's, not eq. (16)'s
    with np.errstate(divide='ignore', invalid='ignore'):
        omega = np.where(guarded, lateral * sigma / floor, lateral / v_integrated)
    limited_vdot = clamp_batch(vdot, config.max_linear_acceleration)
    command_v = unlimited_v = v_integrated + limited_vdot * dt
    if config.direction == 'reference' and sigma != 0.0:
        opposed = (sigma * command_v < 0.0) & (sigma * (c * reference.vx + s * reference.vy)
                                               < 0.0)
        turn = wrap_angle(reference.heading - theta)
        other_way = (np.abs(turn) > math.pi - NEARLY_AWAY) & (lateral * sigma * turn < 0.0)
        turn = np.where(other_way, turn - np.copysign(2.0 * math.pi, turn), turn)
        omega = np.where(opposed, np.hypot(u1, u2) / floor * turn, omega)
        guarded = guarded | opposed
    command_v, command_omega, saturated = _limited_batch(config, command_v, omega, guarded)
    saturated = saturated | (limited_vdot != vdot) | (command_v != unlimited_v)
    return command_v, command_omega, BatchMemory(command_v, along, cross, heading, saturated)


def _integral_batch(config: ControllerConfig, k1, k3, x, y, theta, v,
                    reference: ReferenceSample, memory: 'BatchMemory', dt: float):
    """Return the integral action's term and its new state, as FeedforwardFeedback.step."""
    along, cross, heading = memory.integral_along, memory.integral_cross, memory.heading
    if math.hypot(reference.vx, reference.vy) > MOVING:
        heading = np.full_like(x, math.atan2(reference.vy, reference.vx))
    cos_h, sin_h = np.cos(heading), np.sin(heading)
    ex, ey = reference.x - x, reference.y - y
    rate = np.hypot(reference.vx - v * np.cos(theta), reference.vy - v * np.sin(theta))
    near = np.hypot(ex, ey) + rate / np.sqrt(np.minimum(k1, k3)) <= config.integral_band
    free = ~memory.saturated & near
    along = np.where(free, along + (ex * cos_h + ey * sin_h) * dt, along)
    cross = np.where(free, cross + (-ex * sin_h + ey * cos_h) * dt, cross)
    ki = np.minimum(k1, k3) / config.integral_time     # integral_gain, per run
    bound = config.integral_limit / ki
    along, cross = clamp_batch(along, bound), clamp_batch(cross, bound)
    a_along, a_cross = ki * along, ki * cross
    extra = (a_along * cos_h - a_cross * sin_h, a_along * sin_h + a_cross * cos_h)
    return extra, along, cross, heading


def _limited_batch(config: ControllerConfig, command_v, omega, guarded):
    """Return (v, omega) within the limits and whether cut, per run, as :func:`_limited`."""
    if config.saturation == 'curvature':
        command_v = np.where(guarded, clamp_batch(command_v, config.max_linear_speed),
                             command_v)
        turning = np.where(guarded, clamp_batch(omega, config.max_angular_speed), omega)
        scale = limit_scale_batch(command_v, turning, config.max_linear_speed,
                                  config.max_angular_speed, config.geometry)
        return command_v * scale, turning * scale, (scale < 1.0) | (turning != omega)
    unlimited_v = command_v
    command_v = clamp_batch(command_v, config.max_linear_speed)
    command_omega = clamp_batch(omega, config.max_angular_speed)
    return command_v, command_omega, (command_v != unlimited_v) | (command_omega != omega)


def _paper_gains(config: ControllerConfig) -> Tuple[float, float, float, float]:
    """Return K of eq. (13) as the batch reads it per run: (k1, k2, k3, k4)."""
    g = config.gains
    return (g.k1, g.k2, g.k3, g.k4)


# the paper's three variants; their gains are the controller's own (poles, gains, lqr)
PLUGINS = tuple(
    registry.LawPlugin(law, label, description, FeedforwardFeedback,
                       batch=(start_batch, step_batch, _paper_gains))
    for law, label, description in (
        ('ff', 'FF', 'the paper, feedforward only (eq. 12 without K; cannot correct a '
         'disturbance)'),
        ('fb', 'FB', 'the paper, feedback only'),
        ('ff_fb', 'FF+FB', 'the paper, feedforward plus feedback (eqs. 9-16)')))
