"""
Linear time-varying model predictive control about the reference, solved by OSQP.

The posture error is taken in the robot's frame, as Kanayama's law takes it
(:func:`.kanayama.robot_frame_error`):

    e = (e_x, e_y, e_th),   e_x, e_y: the reference's position seen from the robot,
                            e_th = theta_r - theta (wrapped)

With the command written as its deviation from the reference's twist,
u = (v - v_r, omega - omega_r), the unicycle (eq. 1) gives

    de_x/dt  =  omega e_y - v + v_r cos(e_th)
    de_y/dt  = -omega e_x + v_r sin(e_th)
    de_th/dt =  omega_r - omega

and about e = 0, u = 0 (the robot on the reference, driving its twist) this is linear and
time-varying, since the reference's twist changes along the trajectory:

    de/dt = A(t) e + B u,   A = [[0, omega_r, 0], [-omega_r, 0, v_r], [0, 0, 0]],
                            B = [[-1, 0], [0, 0], [0, -1]]

(the classic linearization of Kanayama et al. 1990 and of Kuehne, Lages and da Silva 2004).
Over a horizon of N steps of h seconds, with A_k the matrix of the reference at t + k h
(from the law's :class:`~.base.Preview`) and Euler steps e_{k+1} = (I + h A_k) e_k + h B u_k,
the law minimizes

    sum_{k=1..N} e_k' Q e_k + sum_{k=0..N-1} u_k' R u_k,   Q = diag(q_p, q_p, q_th),
                                                           R = diag(r_v, r_omega)

subject to the limits on the commands themselves, v_k = v_r,k + u_v,k and
omega_k = omega_r,k + u_omega,k:

- |v_k| <= max_linear_speed, |omega_k| <= max_angular_speed;
- each wheel, |v_k +- omega_k b / 2| <= r w_max (when the base has a wheel limit);
- |v_0 - v_sent| <= a_max dt (the first command acts for one control period dt), and
  |v_k - v_{k-1}| <= a_max h after it.

A reference twist beyond the speed or yaw-rate limit (the yaw rate v x a / v^2 of a
reference that all but stops while still accelerating sideways) is taken at the limit, so
that the law linearizes about a twist the base can drive. The errors are eliminated (the
condensed form: E = Phi e_0 + Gamma U), which leaves a QP in
the 2N inputs whose Hessian changes with the reference and whose constraint matrix does not.
OSQP solves it each cycle, warm-started from the last solution shifted by one step. The
first input is sent through the limits every law shares (:func:`.limits.limit_command`),
which it meets already to the solver's tolerance, and its yaw rate onto the wheel limit
where that tolerance (1e-6) left it a hair beyond. Where the QP has no solution (a speed
sent above a limit that the acceleration bound cannot bring back within one step), the law
sends the reference's twist through those limits instead.

One OSQP workspace per law object is set up once and updated each cycle. Every solve
starts from the same ADMM step size (rho, adapted within the solve every RHO_INTERVAL
iterations, a count rather than OSQP's timed default), and OSQP does not rescale the data
(its Ruiz scaling would carry rounding from one cycle's data into the next): a solve
depends only on its data and the warm start in the memory, to the bit. A step is then a
function of its inputs, as for every law, and a run of the batch core equals its scalar
run.
"""

from dataclasses import dataclass, field
import math
from typing import Any, Dict, NamedTuple, Optional, Tuple

import numpy as np

from . import registry
from .base import LawStep, MeasuredState, Preview, TrackingLaw
from .feedforward_feedback import ControllerConfig
from .kanayama import robot_frame_error
from .limits import limit_command
from ..defaults import shipped, TUNED
from ..model import Twist2D
from ..schema import check_fields, parameter, ParameterError
from ..trajectories import ReferenceSample

SOLVED = ('solved', 'solved inaccurate', 'maximum iterations reached')
EPSILON = 1e-6      # OSQP's absolute and relative tolerance
MAX_ITER = 4000
RHO = 0.1           # OSQP's ADMM step size at the start of every solve
RHO_INTERVAL = 25   # iterations between its adaptations (fixed: OSQP's own choice is timed)
MAX_STEPS = 100     # steps of the horizon at most (the QP grows as their square)


def _tuned(name: str) -> float:
    """Return the default of a weight: its tuned value as shipped (core.defaults)."""
    return shipped(TUNED['mpc'][name])


@dataclass(frozen=True)
class MpcParameters:
    """The horizon and the weights of the cost (the parameters ``mpc.*``)."""

    horizon: float = parameter(
        1.5, 'The prediction horizon [s]; longer sees the limits and the curves sooner and '
        'costs more per cycle.', 0.05, 5.0, unit='s')
    step: float = parameter(
        0.1, 'The step of the prediction [s]; horizon / step steps (at most 100).', 0.01,
        1.0, unit='s')
    position_weight: float = parameter(
        _tuned('mpc.position_weight'), 'Weight of the position error (along and across) '
        '[1/m^2]; higher corrects faster (the default is tuned as every law is).', 0.0, 1e8,
        exclusive_minimum=True, unit='1/m^2')
    heading_weight: float = parameter(
        _tuned('mpc.heading_weight'), 'Weight of the heading error [1/rad^2].', 0.0, 1e8,
        unit='1/rad^2')
    speed_weight: float = parameter(
        1.0, "Weight of the speed away from the reference's [s^2/m^2]; higher is gentler.",
        0.0, 1e8, exclusive_minimum=True, unit='s^2/m^2')
    yaw_rate_weight: float = parameter(
        _tuned('mpc.yaw_rate_weight'), "Weight of the yaw rate away from the reference's "
        '[s^2/rad^2].', 0.0, 1e8, exclusive_minimum=True, unit='s^2/rad^2')

    def __post_init__(self):
        check_fields(self, 'mpc')
        if not 1 <= round(self.horizon / self.step) <= MAX_STEPS:
            msg = (f'mpc.horizon / mpc.step must make 1 to {MAX_STEPS} steps, got '
                   f'{self.horizon!r} s / {self.step!r} s')
            raise ParameterError(msg)


class MpcMemory(NamedTuple):
    """What the MPC keeps between periods."""

    v: float                        # [m/s] the last commanded speed
    saturated: bool = False         # a limit cut the last command, or the QP had none
    solution: Optional[np.ndarray] = None   # the last inputs U, for the warm start
    dual: Optional[np.ndarray] = None       # and the constraints' multipliers


def steps_of(config: ControllerConfig) -> int:
    """Return N, the number of steps of the horizon (at least 1)."""
    p = config.parameters
    return max(1, int(round(p.horizon / p.step)))


def prediction(v_r: np.ndarray, omega_r: np.ndarray, h: float) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return Phi (3N x 3) and Gamma (3N x 2N) of E = Phi e_0 + Gamma U.

    :param v_r: the reference's speed at each of the N steps [m/s]
    :param omega_r: its yaw rate [rad/s]
    :param h: the step [s]
    """
    n = len(v_r)
    phi = np.zeros((3 * n, 3))
    gamma = np.zeros((3 * n, 2 * n))
    g = np.array([[-h, 0.0], [0.0, 0.0], [0.0, -h]])
    last_phi, last_gamma = np.eye(3), np.zeros((3, 2 * n))
    for k in range(n):
        m = np.array([[1.0, h * omega_r[k], 0.0],
                      [-h * omega_r[k], 1.0, h * v_r[k]],
                      [0.0, 0.0, 1.0]])
        last_phi = m @ last_phi
        last_gamma = m @ last_gamma
        last_gamma[:, 2 * k:2 * k + 2] = g
        phi[3 * k:3 * k + 3] = last_phi
        gamma[3 * k:3 * k + 3] = last_gamma
    return phi, gamma


def constraint_rows(n: int, half_track: float, wheels: bool) -> np.ndarray:
    """
    Return the constraint matrix on U.

    Per step: the speed, the yaw rate (and with ``wheels`` both wheels); then the speed
    changes, v_0 (from the speed sent) and v_k - v_{k-1}.
    """
    per_step = [(1.0, 0.0), (0.0, 1.0)]
    if wheels:
        per_step += [(1.0, half_track), (1.0, -half_track)]
    rows = np.zeros((n * len(per_step) + n, 2 * n))
    for k in range(n):
        for i, (cv, cw) in enumerate(per_step):
            rows[k * len(per_step) + i, 2 * k:2 * k + 2] = (cv, cw)
    base = n * len(per_step)
    for k in range(n):
        rows[base + k, 2 * k] = 1.0
        if k:
            rows[base + k, 2 * (k - 1)] = -1.0
    return rows


def bounds(config: ControllerConfig, v_r: np.ndarray, omega_r: np.ndarray, v_sent: float,
           dt: float) -> Tuple[np.ndarray, np.ndarray]:
    """Return the lower and upper bounds of :func:`constraint_rows` for this cycle."""
    c = config
    n = len(v_r)
    wheels = math.isfinite(c.geometry.max_wheel_speed)
    half = c.geometry.track_width / 2.0
    limits = [(v_r, c.max_linear_speed), (omega_r, c.max_angular_speed)]
    if wheels:
        wheel = c.geometry.wheel_radius * c.geometry.max_wheel_speed
        limits += [(v_r + half * omega_r, wheel), (v_r - half * omega_r, wheel)]
    per_step = np.stack([np.stack((-limit - offset, limit - offset), axis=-1)
                         for offset, limit in limits], axis=1).reshape(n * len(limits), 2)
    previous = np.concatenate(([v_sent], v_r[:-1]))
    change = c.max_linear_acceleration * np.concatenate(([dt], np.full(n - 1, c.parameters.step)))
    speed_change = np.stack((-change - (v_r - previous), change - (v_r - previous)), axis=-1)
    both = np.concatenate((per_step, speed_change))
    return both[:, 0], both[:, 1]


def _triangle(n: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the rows, columns and column pointers of a dense upper triangle, by column."""
    rows = np.concatenate([np.arange(j + 1) for j in range(n)])
    cols = np.concatenate([np.full(j + 1, j) for j in range(n)])
    pointers = np.concatenate(([0], np.cumsum(np.arange(1, n + 1))))
    return rows, cols, pointers


@dataclass(frozen=True)
class Mpc(TrackingLaw):
    """The LTV-MPC as a :class:`~.base.TrackingLaw` (horizon and weights in ``config``)."""

    config: ControllerConfig
    _solver: Dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    previews = True

    def start(self, measured: MeasuredState) -> MpcMemory:
        """Start from the measured speed, without a warm start."""
        return MpcMemory(measured.v)

    def _workspace(self) -> Dict[str, Any]:
        """Return the OSQP workspace (made at the first step; the matrix shapes are fixed)."""
        if not self._solver:
            import osqp
            import scipy.sparse as sparse
            c = self.config
            n = steps_of(c)
            wheels = math.isfinite(c.geometry.max_wheel_speed)
            rows = constraint_rows(n, c.geometry.track_width / 2.0, wheels)
            r, col, pointers = _triangle(2 * n)
            hessian = sparse.csc_matrix((np.ones(len(r)), r, pointers), shape=(2 * n, 2 * n))
            solver = osqp.OSQP()
            lower, upper = np.full(len(rows), -np.inf), np.full(len(rows), np.inf)
            solver.setup(hessian, np.zeros(2 * n), sparse.csc_matrix(rows), lower, upper,
                         verbose=False, warm_starting=True, polishing=False,
                         rho=RHO, adaptive_rho=True, adaptive_rho_interval=RHO_INTERVAL,
                         scaling=0, eps_abs=EPSILON, eps_rel=EPSILON, max_iter=MAX_ITER)
            p = c.parameters
            weights = np.tile((p.position_weight, p.position_weight, p.heading_weight), n)
            inputs = np.tile((p.speed_weight, p.yaw_rate_weight), n)
            self._solver.update(solver=solver, n=n, rows=r, cols=col, weights=weights,
                                inputs=np.diag(inputs), constraints=len(rows))
        return self._solver

    def plan(self, measured: MeasuredState, reference: ReferenceSample, memory: MpcMemory,
             dt: float, preview: Preview) -> Tuple[Optional[np.ndarray], Any, np.ndarray]:
        """
        Solve this cycle's QP.

        :return: the inputs U (None when the QP has no solution), the multipliers, and the
            reference's (v_r, omega_r) over the horizon, shape (2, N)
        """
        c = self.config
        w = self._workspace()
        n, h = w['n'], c.parameters.step
        t = float(reference.t) + h * np.arange(n)
        ahead = preview.sample(t)
        v_r = np.broadcast_to(np.asarray(ahead.speed, dtype=float), t.shape).copy()
        omega_r = np.broadcast_to(np.asarray(ahead.angular_rate, dtype=float), t.shape).copy()
        # the present from the reference itself (the preview may be a fit of it)
        v_r[0], omega_r[0] = float(reference.speed), float(reference.angular_rate)
        # about a twist the base can drive: a reference beyond the limits (the yaw rate of
        # one that all but stops with some acceleration left, v x a / v^2) is taken at them
        v_r = np.clip(np.nan_to_num(v_r), -c.max_linear_speed, c.max_linear_speed)
        omega_r = np.clip(np.nan_to_num(omega_r), -c.max_angular_speed, c.max_angular_speed)
        e0 = np.array(robot_frame_error(*measured.pose, reference))
        phi, gamma = prediction(v_r, omega_r, h)
        weighted = gamma * w['weights'][:, None]
        hessian = 2.0 * (gamma.T @ weighted + w['inputs'])
        gradient = 2.0 * (weighted.T @ (phi @ e0))
        lower, upper = bounds(c, v_r, omega_r, memory.v, dt)
        solver = w['solver']
        solver.update(Px=hessian[w['rows'], w['cols']], q=gradient, l=lower, u=upper)
        solver.update_settings(rho=RHO)     # each solve adapts its step from the same start
        if memory.solution is not None:
            shifted = np.concatenate((memory.solution[2:], memory.solution[-2:]))
            solver.warm_start(x=shifted, y=memory.dual)
        else:
            solver.warm_start(x=np.zeros(2 * n), y=np.zeros(w['constraints']))
        result = solver.solve(raise_error=False)   # a QP without solution is handled below
        solved = result.info.status in SOLVED and np.all(np.isfinite(result.x))
        return (result.x if solved else None), result.y, np.stack((v_r, omega_r))

    def step(self, measured: MeasuredState, reference: ReferenceSample, memory: MpcMemory,
             dt: float, preview: Optional[Preview] = None) -> LawStep:
        """Return the first input of the horizon's optimum, within the shared limits."""
        if not (all(map(math.isfinite, measured.pose)) and math.isfinite(measured.v) and
                all(map(math.isfinite, reference)) and math.isfinite(memory.v)):
            msg = 'the MPC got a non-finite value in the state, reference or memory'
            raise ValueError(msg)
        if not dt > 0.0:
            msg = f'dt must be > 0 s, got {dt!r}'
            raise ValueError(msg)
        solution, dual, twist = self.plan(measured, reference, memory, dt,
                                          preview or Preview.of_sample(reference))
        v, omega = twist[0, 0], twist[1, 0]
        c = self.config
        if solution is not None:
            v, omega = v + solution[0], omega + solution[1]
        command, cut = limit_command(float(v), float(omega), memory.v, dt, c.max_linear_speed,
                                     c.max_angular_speed, c.max_linear_acceleration,
                                     c.saturation, c.geometry)
        # the solver meets the wheel limits to its tolerance (1e-6): onto them, exactly, by
        # the yaw rate (the speed is bound by the acceleration as well)
        half = c.geometry.track_width / 2.0
        room = (c.geometry.wheel_radius * c.geometry.max_wheel_speed - abs(command.v)) / half
        if 0.0 <= room < abs(command.omega):
            command, cut = Twist2D(command.v, math.copysign(room, command.omega)), True
        return LawStep(command, MpcMemory(command.v, cut or solution is None, solution,
                                          dual if solution is not None else None))


PLUGIN = registry.LawPlugin(
    'mpc', 'MPC', 'linear time-varying MPC about the reference (OSQP)', Mpc, MpcParameters,
    tuned=('position_weight', 'heading_weight', 'yaw_rate_weight'),
    space=registry.each_alone(
        'mpc', registry.geometric(1.0, 1e4, 9), registry.geometric(0.1, 1000.0, 7), 1.0,
        (('position_weight', 1.0, 1e4), ('heading_weight', 0.1, 1000.0),
         ('yaw_rate_weight', 0.01, 100.0))))
