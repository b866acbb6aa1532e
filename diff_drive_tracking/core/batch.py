"""
Many runs of one scenario at once: the offline closed loop with arrays over the runs.

:func:`simulate_batch` runs N variants of one scenario together. The runs may differ in
their seed, their gains (K of eq. 13), the magnitudes of their disturbances and model
uncertainty (the events themselves, their kinds and times, are shared), their odometry noise
and their initial state; everything else (trajectory, rates, controller settings, base,
sensors) is shared. Every quantity that differs between runs is an array with one entry per
run, and each control period is a handful of numpy operations on those arrays, so the cost
per run and step falls by orders of magnitude against :func:`.simulation.simulate`.

It is the same closed loop, step for step: the plant of :func:`.plant.plant_step` on the
same physics grid (the nominal wheel mapping and limits, the actuators' lag and
acceleration limit, the scaled real geometry, the velocity offsets and pose kicks, the
exact arc of eq. 1), the odometry of :class:`.robot.SimulatedRobot` (truth or encoders,
then the noise, drawn from each run's own generators in the same order), the state of
:class:`.tracker.Tracker` (raw odometry, the speed-scale filter of
:class:`.estimation.SpeedScaleFilter`, or the commanded speed) and the law's array form
(``step_batch`` of each law's module). A run of the batch equals the scalar run of
the same scenario to rounding (held by a test on every shipped scenario that it runs
vectorized).

What it does not vectorize: message timing that differs between runs (odometry latency and
jitter, a command dead time, a base clock offset), a separate localization source with
its late poses, the actuators identified while tracking (the values in force differ
from run to run, and so does the prediction's reach), and a physics engine (each run steps
its own MuJoCo model, its servos updated between the steps); there every run would need
its own event grid. :func:`unsupported` names
the reason, and :func:`simulate_batch` then runs the scenarios one by one through
:func:`.simulation.simulate` (``BatchResult.vectorized`` says which).
"""

from dataclasses import dataclass, fields, replace
import functools
import math
from typing import Any, Callable, List, NamedTuple, Optional, Sequence, Tuple

import numpy as np

from .disturbance import (DisturbanceSchedule, ModelUncertainty, OdometryNoise, PoseKick,
                          VelocityDisturbance)
from .estimation import (EstimatorConfig, jumped, motion_terms, moved_covariance,
                         pose_update)
from .laws import ControllerConfig, Gains, Law, looped, Preview, registry
from .metrics import tracking_metrics, TrackingMetrics
from .model import SMALL_TURN, Twist2D, wrap_angle
from .robot import VARIANCE_FLOOR
from .scenario import InitialState, Scenario
from .simulation import RunLog, RunResult, simulate


class BatchLog(NamedTuple):
    """Time series of N runs: one row per run, one column per control instant."""

    t: np.ndarray           # [s] shape (n,)
    x: np.ndarray           # [m] true pose, shape (N, n)
    y: np.ndarray           # [m]
    theta: np.ndarray       # [rad]
    v_cmd: np.ndarray       # [m/s] command sent at t_k
    omega_cmd: np.ndarray   # [rad/s]


@dataclass(frozen=True)
class BatchResult:
    """N finished runs: what was run, what happened, how well each tracked."""

    scenarios: Tuple[Scenario, ...]
    log: BatchLog
    metrics: Tuple[TrackingMetrics, ...]
    vectorized: bool        # False: run one by one (see :func:`unsupported`)

    def run(self, index: int) -> RunResult:
        """Return run ``index`` as :func:`.simulation.simulate` returns it."""
        scenario, log = self.scenarios[index], self.log
        reference = scenario.trajectory.sample(log.t)
        run_log = RunLog(t=log.t, x=log.x[index], y=log.y[index], theta=log.theta[index],
                         x_ref=reference.x, y_ref=reference.y, theta_ref=reference.heading,
                         v_ref=reference.speed, omega_ref=reference.angular_rate,
                         v_cmd=log.v_cmd[index], omega_cmd=log.omega_cmd[index])
        return RunResult(scenario, scenario.controller.law, run_log, self.metrics[index])


def unsupported(scenario: Scenario) -> Optional[str]:
    """Return why ``scenario`` cannot run vectorized, None when it can."""
    odometry, estimator = scenario.odometry, scenario.controller.estimator
    reasons = [
        (odometry.latency > 0.0 or odometry.jitter_std > 0.0, 'odometry latency or jitter'),
        (odometry.clock_offset != 0.0, 'a base clock offset'),
        (scenario.actuators.dead_time > 0.0, 'a command dead time'),
        (scenario.localization.enabled or estimator.pose_source == 'localization',
         'a localization source'),
        (estimator.latency_compensation and estimator.actuator_dead_time > 0.0,
         'latency compensation over a dead time'),
        (estimator.latency_compensation and estimator.actuator_identification,
         'identification while tracking (actuator_identification)'),
        (scenario.physics.physical, 'a physics engine (physics.engine: mujoco)'),
    ]
    found = [reason for condition, reason in reasons if condition]
    return ', '.join(found) if found else None


def batch_form(law: Law) -> Tuple[Callable, Callable, Callable]:
    """
    Return the batch form of ``law``: its start memory, its array step, and its gains.

    The gains are those of a config that may differ between the runs of a batch; a law
    without an array form (its plugin's ``batch`` None) steps its scalar law run by run
    (:mod:`.laws.looped`), over its ``tuned`` parameters.
    """
    plugin = registry.plugin(law)
    if plugin.batch is not None:
        return plugin.batch
    names = plugin.tuned
    return (looped.start_batch, functools.partial(looped.step_batch, names=names),
            lambda c: tuple(getattr(c.parameters, name) for name in names))


def looks_ahead(law: Law) -> bool:
    """Return whether the batch steps ``law``'s scalar form, which is given a preview."""
    return registry.plugin(law).batch is None


def _without_gains(c: ControllerConfig) -> ControllerConfig:
    """Return ``c`` with the gains a batch may vary at fixed values."""
    tuned = registry.plugin(c.law).tuned
    own = c.parameters
    if own is not None:
        defaults = type(own)()
        own = replace(own, **{name: getattr(defaults, name) for name in tuned})
    return replace(c, gains=Gains(1.0, 1.0, 1.0, 1.0), parameters=own)


def _skeleton(scenario: Scenario) -> Scenario:
    """Return ``scenario`` without what the runs of a batch may vary."""
    def event(e):
        if isinstance(e, VelocityDisturbance):
            return replace(e, linear=0.0, angular=0.0)
        if isinstance(e, PoseKick):
            return replace(e, x=0.0, y=0.0, theta=0.0)
        return replace(e, wheel_radius_scale=1.0, track_width_scale=1.0)
    events = tuple(event(e) for e in scenario.disturbances.events)
    return replace(scenario, name='', description='', seed=0, initial=InitialState(),
                   noise=OdometryNoise(), disturbances=DisturbanceSchedule(events),
                   controller=_without_gains(scenario.controller))


def _same(a: Any, b: Any) -> bool:
    if a is b:
        return True
    try:
        return bool(a == b)
    except ValueError:      # fields holding arrays: equal only as the same object
        return False


def check_batch(scenarios: Sequence[Scenario]) -> None:
    """
    Raise ValueError unless the scenarios differ only in what a batch may vary.

    :raises ValueError: naming the first field that differs, or for no scenario at all
    """
    if not scenarios:
        msg = 'a batch needs at least one scenario'
        raise ValueError(msg)
    first = _skeleton(scenarios[0])
    for index, scenario in enumerate(scenarios[1:], start=1):
        other = _skeleton(scenario)
        for f in fields(Scenario):
            if not _same(getattr(first, f.name), getattr(other, f.name)):
                msg = (f'run {index} differs from run 0 in {f.name}: a batch varies only the '
                       f'seed, gains, disturbance magnitudes, noise and initial state')
                raise ValueError(msg)


def _per_run(scenarios: Sequence[Scenario], value) -> np.ndarray:
    return np.array([float(value(s)) for s in scenarios])


# --- array forms of the plant, the sensors and the filter ----------------------------------


def _arc(x, y, theta, v, omega, dt):
    """Return :func:`.model.unicycle_step` of every run (the exact arc of eq. 1)."""
    dtheta = omega * dt
    turned = theta + dtheta
    with np.errstate(divide='ignore', invalid='ignore'):
        radius = v / omega
        x_new = x + radius * (np.sin(turned) - np.sin(theta))
        y_new = y - radius * (np.cos(turned) - np.cos(theta))
    straight = np.abs(dtheta) < SMALL_TURN
    if straight.any():
        # the series of a (nearly) straight step, only where it applies
        mid = theta[straight] + 0.5 * dtheta[straight]
        travel = v[straight] * dt
        x_new[straight] = x[straight] + travel * np.cos(mid)
        y_new[straight] = y[straight] + travel * np.sin(mid)
    return x_new, y_new, wrap_angle(turned)


class _Events(NamedTuple):
    """The shared events of a batch, each with its magnitudes per run."""

    pushes: Tuple[Tuple[VelocityDisturbance, np.ndarray, np.ndarray], ...]
    kicks: Tuple[Tuple[PoseKick, np.ndarray, np.ndarray, np.ndarray], ...]
    models: Tuple[Tuple[ModelUncertainty, np.ndarray, np.ndarray], ...]


def _events(scenarios: Sequence[Scenario]) -> _Events:
    pushes, kicks, models = [], [], []
    for i, e in enumerate(scenarios[0].disturbances.events):
        column = [s.disturbances.events[i] for s in scenarios]
        values = {name: np.array([getattr(c, name) for c in column], dtype=float)
                  for name in ('linear', 'angular', 'x', 'y', 'theta', 'wheel_radius_scale',
                               'track_width_scale') if hasattr(e, name)}
        if isinstance(e, VelocityDisturbance):
            pushes.append((e, values['linear'], values['angular']))
        elif isinstance(e, PoseKick):
            kicks.append((e, values['x'], values['y'], values['theta']))
        else:
            models.append((e, values['wheel_radius_scale'], values['track_width_scale']))
    return _Events(tuple(pushes), tuple(kicks), tuple(models))


class _Plant:
    """The true bases of N runs, advanced as :func:`.plant.plant_step` advances one."""

    def __init__(self, scenarios: Sequence[Scenario]):
        s = scenarios[0]
        self.geometry, self.actuators = s.robot, s.actuators
        self.events = _events(scenarios)
        poses = [run.initial_pose() for run in scenarios]
        self.x, self.y, self.theta = (np.array(column, dtype=float) for column in zip(*poses))
        speed = _per_run(scenarios, Scenario.initial_speed)
        self.v, self.omega = speed, np.zeros_like(speed)
        self.wheels = self.geometry.wheel_speeds(Twist2D(speed, 0.0))
        self.angles = (np.zeros_like(speed), np.zeros_like(speed))

    def _wheel(self, rate, target, dt):
        a = self.actuators
        if a.time_constant > 0.0:
            decay = math.exp(-dt / a.time_constant)
            end = target + (rate - target) * decay
            mean = target + (rate - target) * a.time_constant / dt * (1.0 - decay)
        else:
            end = mean = target
        step = a.max_wheel_acceleration * dt
        capped = np.abs(end - rate) > step
        end = np.where(capped, rate + np.copysign(step, end - rate), end)
        return end, np.where(capped, 0.5 * (rate + end), mean)

    def step(self, v_cmd, omega_cmd, t: float, dt: float, t_end: float) -> None:
        """Advance every run from t to t + dt [s] (the next step starts at t_end)."""
        g, events = self.geometry, self.events
        for kick, kx, ky, kth in events.kicks:
            if t <= kick.time < t_end:
                self.x, self.y = self.x + kx, self.y + ky
                self.theta = wrap_angle(self.theta + kth)
        left, right = g.wheel_speeds(Twist2D(v_cmd, omega_cmd))
        peak = np.maximum(np.abs(left), np.abs(right))
        with np.errstate(divide='ignore', invalid='ignore'):
            scale = np.where(peak > g.max_wheel_speed, g.max_wheel_speed / peak, 1.0)
        targets = (left * scale, right * scale)
        if self.actuators.ideal:
            self.wheels = means = targets
        else:
            (l_end, l_mean), (r_end, r_mean) = (self._wheel(rate, target, dt) for rate, target
                                                in zip(self.wheels, targets))
            self.wheels, means = (l_end, r_end), (l_mean, r_mean)
        radius, track = 1.0, 1.0
        for model, radius_scale, track_scale in events.models:
            if model.active(t):
                radius, track = radius * radius_scale, track * track_scale
        r, width = g.wheel_radius * radius, g.track_width * track
        v_l, v_r = r * means[0], r * means[1]
        offset_v = offset_omega = 0
        for push, linear, angular in events.pushes:
            if push.active(t):
                offset_v, offset_omega = offset_v + linear, offset_omega + angular
        self.v = 0.5 * (v_r + v_l) + offset_v
        self.omega = (v_r - v_l) / width + offset_omega
        self.angles = (self.angles[0] + means[0] * dt, self.angles[1] + means[1] * dt)
        self.x, self.y, self.theta = _arc(self.x, self.y, self.theta, self.v, self.omega, dt)


class _Encoders:
    """:class:`.sensors.EncoderOdometry` of N runs."""

    def __init__(self, scenarios: Sequence[Scenario], plant: _Plant, steps: int):
        s = scenarios[0]
        self.source, self.geometry = s.odometry, s.robot
        self.x, self.y, self.theta = plant.x.copy(), plant.y.copy(), plant.theta.copy()
        self.readings = tuple(self._reading(a) for a in plant.angles)
        self.noise = None
        if self.source.encoder_noise_std > 0.0:
            self.noise = np.stack([np.random.default_rng([run.seed, 2]).standard_normal(
                (steps, 2)) for run in scenarios])
        self.count = 0

    def _reading(self, angle):
        resolution = self.source.encoder_resolution
        if resolution == 0:
            return angle
        per_tick = 2.0 * math.pi / resolution
        return np.floor(angle / per_tick) * per_tick

    def read(self, angles, period: float):
        """Return the dead-reckoned pose and the twist after one period [s]."""
        readings = [self._reading(a) for a in angles]
        if self.noise is not None:
            noise = self.noise[:, self.count] * self.source.encoder_noise_std
            readings = [reading + noise[:, i] for i, reading in enumerate(readings)]
        self.count += 1
        rates = [(now - before) / period for now, before in zip(readings, self.readings)]
        self.readings = tuple(readings)
        twist = self.geometry.body_twist(*rates)
        self.x, self.y, self.theta = _arc(self.x, self.y, self.theta, twist.v, twist.omega,
                                          period)
        return (self.x, self.y, self.theta), twist


class _Filter:
    """
    :class:`.estimation.SpeedScaleFilter` of N runs fed with odometry poses.

    The state is five arrays (x, y, theta, s_v, s_w) and the covariance 5x5 arrays, each
    of N runs, moved and corrected by the scalar filter's own expressions
    (:func:`.estimation.moved_covariance`, :func:`.estimation.pose_update`) applied
    elementwise: each run's numbers are the scalar filter's to the bit.
    """

    def __init__(self, config, pose_var, twist_var):
        self.config = config
        self.pose_var = [pose_var[:, i] for i in range(3)]      # of (N, 3)
        self.twist_var = (twist_var[:, 0], twist_var[:, 1])     # of (N, 2)
        self.t = None
        self.state = self.cov = None

    def add_odometry(self, t: float, pose, v, omega) -> None:
        """Take one odometry message of every run (see ``add_odometry``)."""
        c = self.config
        if self.state is None:
            n = len(pose[0])
            self.state = [np.array(pose[0], dtype=float), np.array(pose[1], dtype=float),
                          np.array(pose[2], dtype=float), np.ones(n), np.ones(n)]
            diagonal = [*self.pose_var, np.full(n, c.initial_scale_std ** 2),
                        np.full(n, c.initial_scale_std ** 2)]
            self.cov = [[diagonal[i] if i == j else np.zeros(n) for j in range(5)]
                        for i in range(5)]
            self.t = t
            return
        if t <= self.t:
            return
        self._predict(v, omega, t - self.t)
        self._correct(pose)
        self.t = t

    def _predict(self, v, w, dt: float) -> None:
        c = self.config
        x, y, theta, sv, sw = self.state
        px, py, _ = _arc(x, y, theta, sv * v, sw * w, dt)
        mid = theta + 0.5 * sw * w * dt
        jacobian, noise = motion_terms(sv, sw, v, w, dt, np.cos(mid), np.sin(mid))
        self.cov = moved_covariance(self.cov, jacobian, noise, self.twist_var,
                                    c.slip_std ** 2 * dt, c.scale_drift ** 2 * dt)
        self.state = [px, py, theta + sw * w * dt, sv, sw]

    def _correct(self, pose) -> None:
        state, cov, var = self.state, self.cov, self.pose_var
        innovation = (pose[0] - state[0], pose[1] - state[1], wrap_angle(pose[2] - state[2]))
        new, new_cov, distance = pose_update(state, cov, innovation, var)
        jump = distance > self.config.gate ** 2
        if jump.any():
            # a jump: take the pose, keep the scales (as estimation.corrected)
            taken, fresh = jumped(pose, state, cov, var)
            new = [np.where(jump, taken[i], new[i]) for i in range(5)]
            new_cov = [[np.where(jump, fresh[i][j], new_cov[i][j]) for j in range(5)]
                       for i in range(5)]
        self.state, self.cov = new, new_cov


# --- the closed loop ------------------------------------------------------------------------


def _odometry_noise(scenarios: Sequence[Scenario], steps: int):
    """Return each run's odometry noise of every period (its own seed) and its stds."""
    noise = np.stack([np.random.default_rng(run.seed).standard_normal((steps + 1, 5))
                      for run in scenarios])
    stds = np.array([[run.noise.position_std, run.noise.position_std, run.noise.heading_std,
                      run.noise.linear_speed_std, run.noise.angular_speed_std]
                     for run in scenarios])
    return noise * stds[:, None, :], stds


def _odometry(s: Scenario, plant, encoders, k: int, dt: float, drawn: np.ndarray):
    """Return the odometry of t_k (pose, v, omega), as SimulatedRobot._sample_odometry."""
    pose, v, omega = (plant.x, plant.y, plant.theta), plant.v, plant.omega
    if encoders is not None:
        if k == 0:
            encoder_pose = (encoders.x, encoders.y, encoders.theta)
            encoder_twist = s.robot.body_twist(*plant.wheels)
        else:
            encoder_pose, encoder_twist = encoders.read(plant.angles, dt)
        if s.odometry.pose == 'encoders':
            pose = encoder_pose
        if s.odometry.twist == 'encoders':
            v, omega = encoder_twist
    pose = (pose[0] + drawn[:, 0], pose[1] + drawn[:, 1],
            wrap_angle(pose[2] + drawn[:, 2]))
    return pose, v + drawn[:, 3], omega + drawn[:, 4]


def _hold(plant, v_cmd: np.ndarray, omega_cmd: np.ndarray, k: int, dt: float,
          substeps: int) -> None:
    """Integrate the plant over period k - 1 at the grid times of SimulatedRobot."""
    h, base = dt / substeps, (k - 1) * dt
    for j in range(substeps):
        end = base + (j + 1) * h if j + 1 < substeps else k * dt
        plant.step(v_cmd, omega_cmd, base + j * h, h, end)


def _law_of(scenarios: Tuple[Scenario, ...], end: float):
    """Return the law's batch start and step, each run's gains, and what it sees ahead."""
    law = scenarios[0].controller.law
    start_batch, step_batch, gains_of = batch_form(law)
    # what a law that looks ahead sees, as in simulate: the trajectory over the run
    ahead = {'preview': Preview(scenarios[0].trajectory.sample, 0.0, end)} \
        if looks_ahead(law) else {}
    gains = tuple(np.array(column, dtype=float)
                  for column in zip(*(gains_of(run.controller) for run in scenarios)))
    return start_batch, step_batch, gains, ahead


def _law_state(est: EstimatorConfig, estimator: Optional['_Filter'], t: float, pose, v,
               omega, v_cmd):
    """Return the pose and speed the law acts on (as the tracker does, without prediction)."""
    law_pose, speed = pose, v
    if estimator is not None:
        estimator.add_odometry(t, pose, v, omega)
        law_pose = tuple(estimator.state[i] for i in range(3))
        if est.speed_source == 'estimate':
            speed = estimator.state[3] * v
    if est.speed_source == 'commanded':
        speed = v_cmd
    return law_pose, speed


def _restarted(memory, fresh: np.ndarray, start):
    """Return the memories with the runs marked ``fresh`` started afresh."""
    if memory is None:
        return start
    return type(start)(*(np.where(fresh, begun, kept) for begun, kept in zip(start, memory)))


def simulate_batch(scenarios: Sequence[Scenario],
                   progress: Optional[Callable[[float], None]] = None) -> BatchResult:
    """
    Run N variants of one scenario at once (see the module doc) and return every run.

    :param scenarios: the runs; they may differ only in seed, gains, disturbance
        magnitudes, noise and initial state (:func:`check_batch`)
    :param progress: called now and then with the share of the work done, in [0, 1]
    :return: the runs' logs and metrics, in the order given
    :raises ValueError: when the scenarios differ in anything else
    """
    scenarios = tuple(scenarios)
    check_batch(scenarios)
    report = progress or (lambda done: None)
    if unsupported(scenarios[0]) is not None:
        return _one_by_one(scenarios, report)
    s = scenarios[0]
    c, est = s.controller, s.controller.estimator
    dt = s.control_period
    steps = int(round(s.duration * s.control_rate))
    t = np.arange(steps + 1) * dt
    reference = s.trajectory.sample(t)
    n = len(scenarios)
    start_batch, step_batch, gains, ahead = _law_of(scenarios, float(t[-1]))
    noise, stds = _odometry_noise(scenarios, steps)
    plant = _Plant(scenarios)
    encoders = _Encoders(scenarios, plant, steps) if s.odometry.uses_encoders else None
    estimator = _Filter(est, np.maximum(stds[:, :3] ** 2, VARIANCE_FLOOR),
                        np.maximum(stds[:, 3:] ** 2, VARIANCE_FLOOR)) if est.filtered else None
    rows = np.empty((5, n, steps + 1))
    memory = None
    fresh = np.ones(n, dtype=bool)
    v_cmd = omega_cmd = np.zeros(n)
    every = max(1, steps // 100)
    for k in range(steps + 1):
        if k % every == 0:
            report(k / (steps + 1))
        if k > 0:
            _hold(plant, v_cmd, omega_cmd, k, dt, s.substeps)
        pose, v, omega = _odometry(s, plant, encoders, k, dt, noise[:, k])
        law_pose, speed = _law_state(est, estimator, t[k], pose, v, omega, v_cmd)
        # the law starts from the measured state, and again after it failed (memory None)
        if fresh.any():
            memory = _restarted(memory, fresh, start_batch(law_pose[0], law_pose[2], speed))
        with np.errstate(all='ignore'):
            v_new, omega_new, stepped = step_batch(
                c, gains=gains, x=law_pose[0], y=law_pose[1], theta=law_pose[2], v=speed,
                reference=reference_sample(reference, k), memory=memory, dt=dt, **ahead)
        # a run whose law fails stops and starts afresh next period (Status.LAW_FAILED)
        failed = ~(np.isfinite(v_new) & np.isfinite(omega_new))
        failed |= ~np.isfinite(np.stack([*law_pose, speed, memory[0]])).all(axis=0)
        v_cmd, omega_cmd = np.where(failed, 0.0, v_new), np.where(failed, 0.0, omega_new)
        memory, fresh = stepped, failed
        rows[:, :, k] = (plant.x, plant.y, plant.theta, v_cmd, omega_cmd)
    report(1.0)
    return _result(scenarios, BatchLog(t, *rows), reference)


def _result(scenarios: Tuple[Scenario, ...], log: 'BatchLog', reference) -> 'BatchResult':
    """Return the runs of a batch with each run's metrics."""
    metrics = tuple(tracking_metrics(log.t, log.x[i], log.y[i], log.theta[i], reference.x,
                                     reference.y, reference.heading)
                    for i in range(len(scenarios)))
    return BatchResult(scenarios, log, metrics, vectorized=True)


def reference_sample(reference, k: int):
    """Return sample ``k`` of a sampled reference as one scalar sample."""
    return type(reference)(*(float(value[k]) if np.ndim(value) else float(value)
                             for value in reference))


def _one_by_one(scenarios: Sequence[Scenario],
                report: Callable[[float], None]) -> BatchResult:
    runs: List[RunResult] = []
    for index, scenario in enumerate(scenarios):
        report(index / len(scenarios))
        runs.append(simulate(scenario))
    report(1.0)
    t = runs[0].log.t
    stacked = [np.stack([getattr(r.log, name) for r in runs])
               for name in ('x', 'y', 'theta', 'v_cmd', 'omega_cmd')]
    return BatchResult(tuple(scenarios), BatchLog(t, *stacked),
                       tuple(r.metrics for r in runs), vectorized=False)
