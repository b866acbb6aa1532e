"""
The offline closed loop: one scenario run without ROS, sample by sample.

At each control instant t_k = k / control_rate the controller sees the (noisy) odometry
and the reference at t_k and computes a command (:class:`.tracker.Tracker`, the same cycle
the controller node runs); the command
is held while the plant (:func:`plant.plant_step`) advances the true robot through
``substeps`` steps to t_{k+1}. The metrics compare the true pose at every t_k with the
reference, as eq. (17) compares p_i with p_ref. The node-level run of the simulator and
controller nodes follows the same sequence.
"""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .laws import Law, MeasuredState
from .metrics import tracking_metrics, TrackingMetrics
from .model import Twist2D
from .plant import plant_advance
from .scenario import Scenario
from .tracker import Odometry, Tracker


class RunLog(NamedTuple):
    """Time series of one run, one entry per control instant."""

    t: np.ndarray           # [s]
    x: np.ndarray           # [m] true pose
    y: np.ndarray           # [m]
    theta: np.ndarray       # [rad]
    x_ref: np.ndarray       # [m] reference
    y_ref: np.ndarray       # [m]
    theta_ref: np.ndarray   # [rad]
    v_ref: np.ndarray       # [m/s]
    omega_ref: np.ndarray   # [rad/s]
    v_cmd: np.ndarray       # [m/s] command sent at t_k
    omega_cmd: np.ndarray   # [rad/s]


@dataclass(frozen=True)
class RunResult:
    """A finished run: what was run, what happened, how well it tracked."""

    scenario: Scenario
    law: Law
    log: RunLog
    metrics: TrackingMetrics


def simulate(scenario: Scenario) -> RunResult:
    """
    Run ``scenario`` offline and return the log and metrics.

    Deterministic: the only randomness is the odometry noise, drawn from a generator
    seeded with ``scenario.seed``.

    :param scenario: the experiment, with the law variant to run in its controller config
    :return: the run's log and metrics
    """
    rng = np.random.default_rng(scenario.seed)
    dt = scenario.control_period
    steps = int(round(scenario.duration * scenario.control_rate))
    t = np.arange(steps + 1) * dt
    reference = scenario.trajectory.sample(t)
    pose = scenario.initial_pose()
    twist = Twist2D(scenario.initial_speed(), 0.0)
    rows = np.empty((steps + 1, 5))
    tracker = Tracker(scenario.controller, dt, timeout=dt)
    for k in range(steps + 1):
        measured_pose, measured_twist = scenario.noise.corrupt(pose, twist, rng)
        odometry = Odometry(t[k], MeasuredState(measured_pose, measured_twist.v))
        out = tracker.step(t[k], odometry, [scenario.trajectory.sample(t[k])], None, dt=dt)
        rows[k] = (*pose, *out.command)
        if k == steps:
            break
        pose, twist = plant_advance(pose, out.command, t[k], dt, scenario.substeps,
                                    scenario.robot, scenario.disturbances)
    log = RunLog(t=t, x=rows[:, 0], y=rows[:, 1], theta=rows[:, 2],
                 x_ref=reference.x, y_ref=reference.y, theta_ref=reference.heading,
                 v_ref=reference.speed, omega_ref=reference.angular_rate,
                 v_cmd=rows[:, 3], omega_cmd=rows[:, 4])
    metrics = tracking_metrics(log.t, log.x, log.y, log.theta,
                               log.x_ref, log.y_ref, log.theta_ref)
    return RunResult(scenario, scenario.controller.law, log, metrics)
