"""
The state the law works on: a filtered pose and a speed consistent with it, predicted ahead.

The paper's law takes X = [x, xdot, y, ydot] (eq. 9). On a real base the pose and the
speed come from different places: the speed from the wheel encoders, the pose from the
same encoders (dead reckoning) or from a localization source. When the wheels slip or their
radius is not the model's, the encoder speed is not the speed at which the pose moves, and
the velocity term k2 (xdot_d - xdot) of eq. (12) then holds a steady position error of
about (speed error) k2 / k1 along the track. Two parts remove that:

- :class:`SpeedScaleFilter`, an extended Kalman filter on [x, y, theta, s_v, s_w]. It
  dead-reckons with the measured twist scaled by s_v and s_w (how fast the base really
  moves per unit of reported speed), and corrects with every pose measurement. The scales
  are what makes the pose move as measured; the speed it gives for X is s_v times the
  measured speed, so X agrees with the pose. A pose that jumps beyond the innovation gate
  (the robot was pushed or re-localized) resets the pose and keeps the scales. Poses that
  arrive late (localization latency) are fused at the instant they describe, and the
  twists since then are replayed.
- :func:`predict`, the latency compensation: the state at the odometry stamp is moved
  forward to the instant the new command will act (now plus the actuator dead time),
  using the commands already sent, through a first-order model of the wheels' lag.

:class:`EstimatorConfig` says which source the law's speed comes from: ``odometry`` (the
paper: the measured twist), ``estimate`` (the filter) or ``commanded`` (the last command).
"""

from collections import deque
from dataclasses import dataclass
import math
from typing import Deque, List, NamedTuple, Optional, Sequence, Tuple


from .model import Pose2D, Twist2D, unicycle_step, wrap_angle
from .schema import check_fields, parameter

SPEED_SOURCES = ('odometry', 'estimate', 'commanded')
POSE_SOURCES = ('odometry', 'localization')
HISTORY = 200           # filter states kept for late poses (4 s at 50 Hz)
PREDICTION_STEP = 0.005  # [s] longest integration step of the latency prediction


@dataclass(frozen=True)
class EstimatorConfig:
    """What the law's state is made of; the defaults are the paper's (raw odometry)."""

    # the paper's state (raw odometry); the node's defaults for a real base are
    # core.defaults' REAL_BASE. Each field states its range and meaning once
    speed_source: str = parameter(
        'odometry', 'Where the speed in X (eq. 9) comes from: estimate (a filter that makes '
        'it agree with the pose; wheel odometry that slips or has a wrong wheel radius '
        'otherwise holds a steady position error), odometry (the raw twist, the paper) or '
        'commanded (the last command).', choices=SPEED_SOURCES)
    pose_source: str = parameter(
        'odometry', 'Where the pose comes from: odometry, or localization '
        '(geometry_msgs/PoseWithCovarianceStamped on "localization", e.g. AMCL or motion '
        'capture, fused with the odometry twist, late poses at their own stamp). With '
        'localization the robot holds still until the first pose.', choices=POSE_SOURCES,
        read_only=True)
    latency_compensation: bool = parameter(
        False, 'Predict the state from the odometry stamp to when the new command acts '
        '(now plus actuator_dead_time) with the commands already sent; off, the command '
        'answers a state that is already old.')
    actuator_dead_time: float = parameter(
        0.0, 'Command dead time of the base [s] (bus, firmware); the prediction looks this '
        'far ahead. Too large overshoots.', 0.0, 1.0, unit='s')
    actuator_time_constant: float = parameter(
        0.0, "First-order lag of the base's speed [s], as the prediction models it.", 0.0,
        2.0, unit='s')
    actuator_identification: bool = parameter(
        False, 'With latency_compensation: identify the dead time and the lag from the '
        'commands sent and the odometry while tracking, starting from actuator_dead_time '
        'and actuator_time_constant and moving from them at most 50 ms/s and 100 ms/s, '
        'within [0, 0.3] s and [0, 0.5] s (the values in force are on /diagnostics and '
        'tracking_error); off, the configured values hold.')
    # the speed-scale filter (speed_source estimate, pose_source localization)
    scale_drift: float = parameter(
        0.01, 'How fast the speed scales may change [1/sqrt(s)]; too small and a changing '
        'slip is followed slowly, too large and noise moves them.', 0.0, 10.0,
        unit='1/sqrt(s)', group='estimator')
    initial_scale_std: float = parameter(
        0.2, 'Prior spread of the speed scales around 1.', 0.0, 10.0, group='estimator')
    pose_std: float = parameter(
        0.01, 'Pose noise [m] assumed when a message has no covariance.', 0.0, 100.0,
        unit='m', group='estimator')
    heading_std: float = parameter(
        0.01, 'Heading noise [rad] assumed when a message has no covariance.', 0.0, 10.0,
        unit='rad', group='estimator')
    twist_std: float = parameter(
        0.01, 'Twist noise [m/s, rad/s] assumed when a message has no covariance.', 0.0,
        100.0, unit='m/s, rad/s', group='estimator')
    slip_std: float = parameter(
        0.002, 'Unmodelled pose wander [m/sqrt(s)].', 0.0, 10.0, unit='m/sqrt(s)',
        group='estimator')
    gate: float = parameter(
        8.0, 'A pose further than this many standard deviations from the prediction resets '
        'the pose (a push, a re-localization).', 1.0, 1e3, group='estimator')
    max_dead_reckoning: float = parameter(
        1.0, 'pose_source localization: once the robot has travelled this far [m] on '
        'odometry alone since the last pose (localization stopped, or lost), it is stopped '
        'until a pose comes. AMCL publishes only after update_min_d of travel: keep this '
        'above it.', 0.0, 1e6, exclusive_minimum=True, unit='m', group='estimator')

    def __post_init__(self):
        check_fields(self)

    @property
    def filtered(self) -> bool:
        """Return whether the law's pose and speed come from the filter."""
        return self.speed_source == 'estimate' or self.pose_source == 'localization'


class Estimate(NamedTuple):
    """The filter's state at one instant."""

    t: float              # [s]
    pose: Pose2D
    scale_v: float        # true speed / reported speed
    scale_omega: float    # true yaw rate / reported yaw rate


def _variances(given: Optional[Sequence[float]],
               configured: Tuple[float, ...]) -> Tuple[float, ...]:
    """Use a message's variances when it gives usable ones, else the configured ones."""
    if given is not None and all(math.isfinite(v) and v > 0.0 for v in given):
        return tuple(float(v) for v in given)
    return configured


def _started(pose: Pose2D, variances: Sequence[float],
             scale_std: float) -> Tuple[List[float], List[List[float]]]:
    """Return the first state (the pose, scales 1) and its diagonal covariance."""
    diagonal = [*variances, scale_std ** 2, scale_std ** 2]
    cov = [[diagonal[i] if i == j else 0.0 for j in range(5)] for i in range(5)]
    return [float(pose.x), float(pose.y), float(pose.theta), 1.0, 1.0], cov


class _Entry(NamedTuple):
    t: float
    state: List[float]       # [x, y, theta, s_v, s_w]
    cov: List[List[float]]   # 5x5, rows
    twist: Twist2D           # reported twist used from this instant on
    twist_var: Tuple[float, float]


# The filter's two steps are written out entry by entry: a 5x5 state is too small for
# numpy's matrix products to pay in the scalar filter, and the same expressions, applied
# elementwise to arrays, are the batch runner's filter of N runs (core/batch.py), to the
# bit. The cores below take each entry as a float or as an array of N runs.

def moved_covariance(cov, jacobian, noise, twist_var, slip: float, drift: float):
    """
    Return J P J^T + Q, entry by entry (rows of floats or of arrays).

    ``jacobian`` is (a02, a12, a03, a13, a04, a14, a24), the entries of J besides its unit
    diagonal (rows 3 and 4 of J are those of I); ``noise`` is (n0, n1, n2), how the twist's
    noise enters x, y (the speed's) and theta (the yaw rate's); ``slip`` and ``drift`` the
    pose's wander and the scales' drift over the step (variances).
    """
    a02, a12, a03, a13, a04, a14, a24 = jacobian
    (p00, p01, p02, p03, p04), (p10, p11, p12, p13, p14), (p20, p21, p22, p23, p24), \
        (p30, p31, p32, p33, p34), (p40, p41, p42, p43, p44) = cov
    # M = J P, row by row
    m00 = p00 + a02 * p20 + a03 * p30 + a04 * p40
    m01 = p01 + a02 * p21 + a03 * p31 + a04 * p41
    m02 = p02 + a02 * p22 + a03 * p32 + a04 * p42
    m03 = p03 + a02 * p23 + a03 * p33 + a04 * p43
    m04 = p04 + a02 * p24 + a03 * p34 + a04 * p44
    m10 = p10 + a12 * p20 + a13 * p30 + a14 * p40
    m11 = p11 + a12 * p21 + a13 * p31 + a14 * p41
    m12 = p12 + a12 * p22 + a13 * p32 + a14 * p42
    m13 = p13 + a12 * p23 + a13 * p33 + a14 * p43
    m14 = p14 + a12 * p24 + a13 * p34 + a14 * p44
    m20 = p20 + a24 * p40
    m21 = p21 + a24 * p41
    m22 = p22 + a24 * p42
    m23 = p23 + a24 * p43
    m24 = p24 + a24 * p44
    (n0, n1, n2), (tv, tw) = noise, twist_var
    # J P J^T = M J^T, and Q
    o00 = (m00 + a02 * m02 + a03 * m03 + a04 * m04) + (n0 * tv * n0 + slip)
    o01 = (m01 + a12 * m02 + a13 * m03 + a14 * m04) + n0 * tv * n1
    o02 = m02 + a24 * m04
    o03 = m03
    o04 = m04
    o10 = (m10 + a02 * m12 + a03 * m13 + a04 * m14) + n1 * tv * n0
    o11 = (m11 + a12 * m12 + a13 * m13 + a14 * m14) + (n1 * tv * n1 + slip)
    o12 = m12 + a24 * m14
    o13 = m13
    o14 = m14
    o20 = m20 + a02 * m22 + a03 * m23 + a04 * m24
    o21 = m21 + a12 * m22 + a13 * m23 + a14 * m24
    o22 = (m22 + a24 * m24) + n2 * tw * n2
    o23 = m23
    o24 = m24
    o30 = p30 + a02 * p32 + a03 * p33 + a04 * p34
    o31 = p31 + a12 * p32 + a13 * p33 + a14 * p34
    o32 = p32 + a24 * p34
    o33 = p33 + drift
    o34 = p34
    o40 = p40 + a02 * p42 + a03 * p43 + a04 * p44
    o41 = p41 + a12 * p42 + a13 * p43 + a14 * p44
    o42 = p42 + a24 * p44
    o43 = p43
    o44 = p44 + drift
    return [[o00, o01, o02, o03, o04],
            [o10, o11, o12, o13, o14],
            [o20, o21, o22, o23, o24],
            [o30, o31, o32, o33, o34],
            [o40, o41, o42, o43, o44]]


def motion_terms(sv, sw, v, w, dt: float, cos_mid, sin_mid):
    """Return the Jacobian's entries and the noise's of :func:`moved_covariance`."""
    jacobian = (-sv * v * dt * sin_mid, sv * v * dt * cos_mid,
                v * dt * cos_mid, v * dt * sin_mid,
                -sv * v * dt * sin_mid * 0.5 * w * dt, sv * v * dt * cos_mid * 0.5 * w * dt,
                w * dt)
    return jacobian, (sv * dt * cos_mid, sv * dt * sin_mid, sw * dt)


def predicted(state: Sequence[float], cov: Sequence[Sequence[float]], twist: Twist2D,
              twist_var: Sequence[float], dt: float, drift: float,
              slip: float) -> Tuple[List[float], List[List[float]]]:
    """
    Return the filter's state and covariance moved on by one twist over ``dt``.

    The unicycle step with the twist scaled by (s_v, s_w), and P' = J P J^T + Q with J its
    Jacobian about the step's mid heading and Q the twist's noise through the scales plus
    the slip (x, y) and the scales' drift (``drift``, ``slip``: variances per second).
    """
    x, y, theta, sv, sw = state
    v, w = twist
    pose = unicycle_step(Pose2D(x, y, theta), Twist2D(sv * v, sw * w), dt)
    mid = theta + 0.5 * sw * w * dt
    jacobian, noise = motion_terms(sv, sw, v, w, dt, math.cos(mid), math.sin(mid))
    out = moved_covariance(cov, jacobian, noise, twist_var, slip * dt, drift * dt)
    return [pose.x, pose.y, theta + sw * w * dt, sv, sw], out


def _inverse3(s):
    """Return the inverse of a 3x3 matrix by its cofactors (floats or arrays)."""
    (a, b, c), (d, e, f), (g, h, i) = s
    co = [[e * i - f * h, c * h - b * i, b * f - c * e],
          [f * g - d * i, a * i - c * g, c * d - a * f],
          [d * h - e * g, b * g - a * h, a * e - b * d]]
    det = a * co[0][0] + b * co[1][0] + c * co[2][0]
    return [[value / det for value in row] for row in co]


def pose_update(state, cov, innovation, var):
    """
    Return the state and covariance a pose corrects them to, and the squared distance.

    The measured part is the pose (H = [I 0]): S = P[:3, :3] + R, K = P[:, :3] S^-1, and
    the covariance in the Joseph form (I - K H) P (I - K H)^T + K R K^T, which stays
    symmetric and positive (its upper triangle, mirrored). The distance is the
    innovation's, e^T S^-1 e, in squared standard deviations. Entries are floats or arrays,
    every product and sum written out in the order the matrix products give them (no
    loop, no indexing: half the time of the looped form on floats).
    """
    e0, e1, e2 = innovation
    r0, r1, r2 = var
    (p00, p01, p02, p03, p04), (p10, p11, p12, p13, p14), (p20, p21, p22, p23, p24), \
        (p30, p31, p32, p33, p34), (p40, p41, p42, p43, p44) = cov
    (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = _inverse3(
        ((p00 + r0, p01, p02), (p10, p11 + r1, p12), (p20, p21, p22 + r2)))
    w0 = i00 * e0 + i01 * e1 + i02 * e2
    w1 = i10 * e0 + i11 * e1 + i12 * e2
    w2 = i20 * e0 + i21 * e1 + i22 * e2
    # K = P[:, :3] S^-1, row by row
    k00, k01, k02 = (p00 * i00 + p01 * i10 + p02 * i20, p00 * i01 + p01 * i11 + p02 * i21,
                     p00 * i02 + p01 * i12 + p02 * i22)
    k10, k11, k12 = (p10 * i00 + p11 * i10 + p12 * i20, p10 * i01 + p11 * i11 + p12 * i21,
                     p10 * i02 + p11 * i12 + p12 * i22)
    k20, k21, k22 = (p20 * i00 + p21 * i10 + p22 * i20, p20 * i01 + p21 * i11 + p22 * i21,
                     p20 * i02 + p21 * i12 + p22 * i22)
    k30, k31, k32 = (p30 * i00 + p31 * i10 + p32 * i20, p30 * i01 + p31 * i11 + p32 * i21,
                     p30 * i02 + p31 * i12 + p32 * i22)
    k40, k41, k42 = (p40 * i00 + p41 * i10 + p42 * i20, p40 * i01 + p41 * i11 + p42 * i21,
                     p40 * i02 + p41 * i12 + p42 * i22)
    new = [state[0] + (k00 * e0 + k01 * e1 + k02 * e2),
           state[1] + (k10 * e0 + k11 * e1 + k12 * e2),
           state[2] + (k20 * e0 + k21 * e1 + k22 * e2),
           state[3] + (k30 * e0 + k31 * e1 + k32 * e2),
           state[4] + (k40 * e0 + k41 * e1 + k42 * e2)]
    out = _joseph(cov, ((k00, k01, k02), (k10, k11, k12), (k20, k21, k22), (k30, k31, k32),
                        (k40, k41, k42)), var)
    return new, out, e0 * w0 + e1 * w1 + e2 * w2


def _joseph(cov, gain, var):
    """Return (I - K H) P (I - K H)^T + K R K^T of :func:`pose_update`, written out."""
    (p00, p01, p02, p03, p04), (p10, p11, p12, p13, p14), (p20, p21, p22, p23, p24), \
        (p30, p31, p32, p33, p34), (p40, p41, p42, p43, p44) = cov
    (k00, k01, k02), (k10, k11, k12), (k20, k21, k22), (k30, k31, k32), \
        (k40, k41, k42) = gain
    r0, r1, r2 = var
    # A = (I - K H) P: the entries the Joseph form uses
    a00 = p00 - (k00 * p00 + k01 * p10 + k02 * p20)
    a01 = p01 - (k00 * p01 + k01 * p11 + k02 * p21)
    a02 = p02 - (k00 * p02 + k01 * p12 + k02 * p22)
    a03 = p03 - (k00 * p03 + k01 * p13 + k02 * p23)
    a04 = p04 - (k00 * p04 + k01 * p14 + k02 * p24)
    a10 = p10 - (k10 * p00 + k11 * p10 + k12 * p20)
    a11 = p11 - (k10 * p01 + k11 * p11 + k12 * p21)
    a12 = p12 - (k10 * p02 + k11 * p12 + k12 * p22)
    a13 = p13 - (k10 * p03 + k11 * p13 + k12 * p23)
    a14 = p14 - (k10 * p04 + k11 * p14 + k12 * p24)
    a20 = p20 - (k20 * p00 + k21 * p10 + k22 * p20)
    a21 = p21 - (k20 * p01 + k21 * p11 + k22 * p21)
    a22 = p22 - (k20 * p02 + k21 * p12 + k22 * p22)
    a23 = p23 - (k20 * p03 + k21 * p13 + k22 * p23)
    a24 = p24 - (k20 * p04 + k21 * p14 + k22 * p24)
    a30 = p30 - (k30 * p00 + k31 * p10 + k32 * p20)
    a31 = p31 - (k30 * p01 + k31 * p11 + k32 * p21)
    a32 = p32 - (k30 * p02 + k31 * p12 + k32 * p22)
    a33 = p33 - (k30 * p03 + k31 * p13 + k32 * p23)
    a34 = p34 - (k30 * p04 + k31 * p14 + k32 * p24)
    a40 = p40 - (k40 * p00 + k41 * p10 + k42 * p20)
    a41 = p41 - (k40 * p01 + k41 * p11 + k42 * p21)
    a42 = p42 - (k40 * p02 + k41 * p12 + k42 * p22)
    a44 = p44 - (k40 * p04 + k41 * p14 + k42 * p24)
    # K R, row by row
    kr00, kr01, kr02 = k00 * r0, k01 * r1, k02 * r2
    kr10, kr11, kr12 = k10 * r0, k11 * r1, k12 * r2
    kr20, kr21, kr22 = k20 * r0, k21 * r1, k22 * r2
    kr30, kr31, kr32 = k30 * r0, k31 * r1, k32 * r2
    kr40, kr41, kr42 = k40 * r0, k41 * r1, k42 * r2
    # A (I - K H)^T + K R K^T, upper triangle
    o00 = (a00 - (a00 * k00 + a01 * k01 + a02 * k02)) + (kr00 * k00 + kr01 * k01 + kr02 * k02)
    o01 = (a01 - (a00 * k10 + a01 * k11 + a02 * k12)) + (kr00 * k10 + kr01 * k11 + kr02 * k12)
    o02 = (a02 - (a00 * k20 + a01 * k21 + a02 * k22)) + (kr00 * k20 + kr01 * k21 + kr02 * k22)
    o03 = (a03 - (a00 * k30 + a01 * k31 + a02 * k32)) + (kr00 * k30 + kr01 * k31 + kr02 * k32)
    o04 = (a04 - (a00 * k40 + a01 * k41 + a02 * k42)) + (kr00 * k40 + kr01 * k41 + kr02 * k42)
    o11 = (a11 - (a10 * k10 + a11 * k11 + a12 * k12)) + (kr10 * k10 + kr11 * k11 + kr12 * k12)
    o12 = (a12 - (a10 * k20 + a11 * k21 + a12 * k22)) + (kr10 * k20 + kr11 * k21 + kr12 * k22)
    o13 = (a13 - (a10 * k30 + a11 * k31 + a12 * k32)) + (kr10 * k30 + kr11 * k31 + kr12 * k32)
    o14 = (a14 - (a10 * k40 + a11 * k41 + a12 * k42)) + (kr10 * k40 + kr11 * k41 + kr12 * k42)
    o22 = (a22 - (a20 * k20 + a21 * k21 + a22 * k22)) + (kr20 * k20 + kr21 * k21 + kr22 * k22)
    o23 = (a23 - (a20 * k30 + a21 * k31 + a22 * k32)) + (kr20 * k30 + kr21 * k31 + kr22 * k32)
    o24 = (a24 - (a20 * k40 + a21 * k41 + a22 * k42)) + (kr20 * k40 + kr21 * k41 + kr22 * k42)
    o33 = (a33 - (a30 * k30 + a31 * k31 + a32 * k32)) + (kr30 * k30 + kr31 * k31 + kr32 * k32)
    o34 = (a34 - (a30 * k40 + a31 * k41 + a32 * k42)) + (kr30 * k40 + kr31 * k41 + kr32 * k42)
    o44 = (a44 - (a40 * k40 + a41 * k41 + a42 * k42)) + (kr40 * k40 + kr41 * k41 + kr42 * k42)
    out = [[o00, o01, o02, o03, o04],
           [o01, o11, o12, o13, o14],
           [o02, o12, o22, o23, o24],
           [o03, o13, o23, o33, o34],
           [o04, o14, o24, o34, o44]]
    return out


def jumped(pose, state, cov, var):
    """
    Return the state and covariance of a pose taken as it is (a jump beyond the gate).

    The pose with its own variances, the scales and their covariance kept: a push or a
    re-localization moves the robot, not the base's wheels. Entries are floats or arrays.
    """
    fresh = [[var[i] if i == j and i < 3 else (cov[i][j] if i >= 3 and j >= 3 else 0.0)
              for j in range(5)] for i in range(5)]
    return [pose[0], pose[1], pose[2], state[3], state[4]], fresh


def corrected(state: Sequence[float], cov: Sequence[Sequence[float]], pose: Pose2D,
              var: Sequence[float], gate: float) -> Tuple[List[float], List[List[float]], int]:
    """
    Return the state and covariance corrected by a pose, and 1 if it jumped the gate.

    :func:`pose_update`; a pose further than the gate (``gate``: squared standard
    deviations) is taken as it is (:func:`jumped`).
    """
    pose = Pose2D(float(pose.x), float(pose.y), float(pose.theta))   # plain floats
    innovation = (pose.x - state[0], pose.y - state[1], wrap_angle(pose.theta - state[2]))
    new, out, distance = pose_update(state, cov, innovation, var)
    if distance > gate:
        return (*jumped(pose, state, cov, var), 1)
    return new, out, 0


class SpeedScaleFilter:
    """EKF on [x, y, theta, s_v, s_w] (see the module doc)."""

    def __init__(self, config: EstimatorConfig):
        self.config = config
        self._history: Deque[_Entry] = deque(maxlen=HISTORY)
        self.resets = 0     # poses that jumped beyond the gate

    @property
    def config(self) -> EstimatorConfig:
        """Return the settings in force; a new one (a retune) acts from the next message."""
        return self._config

    @config.setter
    def config(self, config: EstimatorConfig) -> None:
        self._config = config
        # the configured variances, for messages that give none
        self._twist_var = (float(config.twist_std) ** 2,) * 2
        self._pose_var = (float(config.pose_std) ** 2, float(config.pose_std) ** 2,
                          float(config.heading_std) ** 2)

    @property
    def started(self) -> bool:
        """Return whether a first pose has been taken."""
        return bool(self._history)

    @property
    def finite(self) -> bool:
        """Return whether the newest state and its covariance are finite numbers."""
        e = self._history[-1]
        return all(map(math.isfinite, e.state)) and \
            all(all(map(math.isfinite, row)) for row in e.cov)

    @property
    def estimate(self) -> Estimate:
        """Return the newest state of the filter (call after the first pose)."""
        e = self._history[-1]
        return Estimate(e.t, Pose2D(e.state[0], e.state[1], e.state[2]), e.state[3],
                        e.state[4])

    def speed(self, reported: Twist2D) -> Twist2D:
        """Return the true twist the filter sees behind a reported one."""
        e = self._history[-1]
        return Twist2D(e.state[3] * reported.v, e.state[4] * reported.omega)

    # --- the filter steps -----------------------------------------------------------------

    def _predict(self, state: Sequence[float], cov: Sequence[Sequence[float]],
                 twist: Twist2D, twist_var: Sequence[float],
                 dt: float) -> Tuple[List[float], List[List[float]]]:
        return predicted(state, cov, twist, twist_var, dt, self.config.scale_drift ** 2,
                         self.config.slip_std ** 2)

    def _correct(self, state: Sequence[float], cov: Sequence[Sequence[float]], pose: Pose2D,
                 var: Sequence[float]) -> Tuple[List[float], List[List[float]]]:
        new, new_cov, jumps = corrected(state, cov, pose, var, self.config.gate ** 2)
        self.resets += jumps
        return new, new_cov

    # --- inputs ---------------------------------------------------------------------------

    def add_odometry(self, t: float, pose: Optional[Pose2D], twist: Twist2D,
                     pose_var: Optional[Sequence[float]] = None,
                     twist_var: Optional[Sequence[float]] = None) -> None:
        """
        Take one odometry message: its twist moves the filter to t, its pose corrects it.

        :param t: the message stamp [s]
        :param pose: its pose, or None when the pose comes from elsewhere (localization)
        :param twist: its twist (v, omega), as the base reports it
        :param pose_var: its pose variances (x, y, yaw), None or non-positive: configured
        :param twist_var: its twist variances (v, omega), likewise
        """
        t_var = _variances(twist_var, self._twist_var)
        twist = Twist2D(float(twist.v), float(twist.omega))    # plain floats: the fast kind
        if not self._history:
            if pose is None:
                return      # nothing to start from until a first pose arrives
            state, cov = _started(pose, _variances(pose_var, self._pose_var),
                                  self.config.initial_scale_std)
            self._history.append(_Entry(t, state, cov, twist, t_var))
            return
        last = self._history[-1]
        if t <= last.t:
            return      # not newer: nothing to do
        # the twist of a message describes the period that led to it
        state, cov = self._predict(last.state, last.cov, twist, t_var, t - last.t)
        if pose is not None:
            state, cov = self._correct(state, cov, pose, _variances(pose_var, self._pose_var))
        self._history.append(_Entry(t, state, cov, twist, t_var))

    def add_pose(self, t: float, pose: Pose2D,
                 variance: Optional[Sequence[float]] = None) -> None:
        """
        Fuse a pose that describes instant t [s], also one older than the newest state.

        The states since t are recomputed from the twists they were predicted with.
        """
        var = _variances(variance, self._pose_var)
        if not self._history:
            state, cov = _started(pose, var, self.config.initial_scale_std)
            self._history.append(_Entry(t, state, cov, Twist2D(0.0, 0.0), (0.0, 0.0)))
            return
        entries = list(self._history)
        index = next((i for i in range(len(entries) - 1, -1, -1) if entries[i].t <= t), None)
        if index is None:
            return      # older than everything kept: too late to use
        base = entries[index]
        later = entries[index + 1:]
        # the twist that moved the filter from base towards the next state
        twist, t_var = (later[0].twist, later[0].twist_var) if later else \
            (base.twist, base.twist_var)
        state, cov = base.state, base.cov
        if t > base.t:
            state, cov = self._predict(state, cov, twist, t_var, t - base.t)
        state, cov = self._correct(state, cov, pose, var)
        rebuilt: List[_Entry] = [_Entry(t, state, cov, twist, t_var)]
        for entry in later:
            previous = rebuilt[-1]
            state, cov = self._predict(previous.state, previous.cov, entry.twist,
                                       entry.twist_var, entry.t - previous.t)
            rebuilt.append(_Entry(entry.t, state, cov, entry.twist, entry.twist_var))
        for _ in range(len(entries) - index - 1):
            self._history.pop()
        self._history.extend(rebuilt)


class CommandRecord(NamedTuple):
    """A command as the controller sent it."""

    t: float           # [s] when it was sent (controller clock)
    command: Twist2D


def _unseen(commands: Sequence[CommandRecord], dead: float,
            t_from: float) -> List[CommandRecord]:
    """Return the commands that act after t_from, oldest first (they are the last sent)."""
    unseen = []
    for record in reversed(commands):
        if record.t + dead <= t_from + 1e-12:
            break
        unseen.append(record)
    unseen.reverse()
    return unseen


def predict(pose: Pose2D, reported: Twist2D, t_from: float, t_to: float,
            commands: Sequence[CommandRecord], config: EstimatorConfig,
            scale: Tuple[float, float] = (1.0, 1.0),
            actuators: Optional[Tuple[float, float]] = None,
            gains: Tuple[float, float] = (1.0, 1.0)) -> Tuple[Pose2D, Twist2D]:
    """
    Move a measured state from t_from to t_to [s] with the commands already sent.

    The measurement already shows what the commands acting before t_from did; only those
    that start acting after it (sent less than ``actuator_dead_time`` before t_from, or
    later) change the speed: it relaxes from the reported one towards each such command
    (times ``gains``: what the odometry will report of it) with ``actuator_time_constant``
    (at once when 0). The true speed is the reported one
    times ``scale`` (the filter's speed scales); the pose integrates the true speed along
    exact arcs, in steps of at most PREDICTION_STEP.

    :param pose: the pose at t_from
    :param reported: the reported twist at t_from (what the wheels do)
    :param t_from: the measurement's instant [s]
    :param t_to: the instant the next command will act [s]
    :param commands: the commands sent, in the order sent (their times increasing)
    :param config: dead time and time constant of the base
    :param scale: (s_v, s_w), true over reported speed
    :param actuators: (dead time, time constant) [s] in force instead of the configured
        ones (identified while tracking)
    :param gains: what the odometry reports of a command held long enough, per unit of
        it (v, omega): 1 for wheel odometry, the slip where the twist is the ground's
    :return: the pose and the reported twist at t_to
    """
    t, wheels = t_from, reported
    if actuators is None:
        tau, dead = config.actuator_time_constant, config.actuator_dead_time
    else:
        dead, tau = actuators
    unseen = _unseen(commands, dead, t_from)
    times = [c.t + dead for c in unseen]     # when each acts, in order
    acting, index = None, 0     # the command acting at t; the next one to act
    while t < t_to - 1e-12:
        # one pass over the commands for the whole prediction, not one per step (at 1 kHz
        # with a dead time of 0.1 s, a hundred steps each scanning a hundred commands)
        while index < len(times) and times[index] <= t + 1e-12:
            sent = unseen[index].command
            acting, index = Twist2D(gains[0] * sent.v, gains[1] * sent.omega), index + 1
        t_next = min(t_to, t + PREDICTION_STEP)
        if index < len(times):
            t_next = min(t_next, times[index])
        dt = t_next - t
        target = acting if acting is not None else wheels
        if tau > 0.0:
            decay = math.exp(-dt / tau)
            mean = Twist2D(*(g + (w - g) * tau / dt * (1.0 - decay)
                             for w, g in zip(wheels, target)))
            wheels = Twist2D(*(g + (w - g) * decay for w, g in zip(wheels, target)))
        else:
            mean = wheels = target
        pose = unicycle_step(pose, Twist2D(scale[0] * mean.v, scale[1] * mean.omega), dt)
        t = t_next
    return pose, wheels
