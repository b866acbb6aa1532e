"""
The offline closed loop: one scenario run without ROS, sample by sample.

The base (:class:`.robot.SimulatedRobot`) samples its odometry at every control instant
t_k = k / control_rate. When that odometry arrives (at t_k on an ideal base, later on one
with latency), the controller takes it, with every localization fix that has arrived,
and computes a command (:class:`.tracker.Tracker`, the same cycle the controller node
runs); the base acts on it from then on (after its dead time), while it advances the true
robot on its physics grid to the next delivery. The metrics compare the true pose at every
t_k with the reference, as eq. (17) compares p_i with p_ref. The simulator and controller
nodes in lockstep follow the same sequence.
"""

from dataclasses import dataclass
from typing import Callable, NamedTuple, Optional

import numpy as np

from .laws import Law, MeasuredState, Preview
from .metrics import tracking_metrics, TrackingMetrics
from .robot import OdometryReading, SimulatedRobot
from .scenario import Scenario
from .tracker import Odometry, Tracker
from .trajectories import ReferenceSample

INPUT_TIMEOUT = 0.5   # [s] the controller node's default; offline inputs are always fresh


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


def simulate(scenario: Scenario, *,
             on_cycle: Optional[Callable[[float, Tracker], None]] = None) -> RunResult:
    """
    Run ``scenario`` offline and return the log and metrics.

    Deterministic: the only randomness is the sensors' noise and timing, drawn from
    generators seeded with ``scenario.seed``.

    :param scenario: the experiment, with the law variant to run in its controller config
    :param on_cycle: called after every control cycle with its instant [s] and the
        controller's state (a study watching what it identifies, say); it must not
        change the tracker
    :return: the run's log and metrics
    """
    dt = scenario.control_period
    steps = int(round(scenario.duration * scenario.control_rate))
    t = np.arange(steps + 1) * dt
    reference = scenario.trajectory.sample(t)
    # the reference of each control instant as plain floats, the way a message gives it
    samples = [ReferenceSample(*row) for row in
               zip(*(np.broadcast_to(field, t.shape).tolist() for field in reference))]
    robot = SimulatedRobot(scenario.robot_spec())
    rows = np.empty((steps + 1, 5))
    tracker = Tracker(scenario.controller, dt, timeout=INPUT_TIMEOUT)
    # what a law that looks ahead sees: the trajectory itself, over the run
    preview = Preview(scenario.trajectory.sample, 0.0, float(t[-1]))
    for k in range(steps + 1):
        robot.advance_to(t[k])
        # the odometry of t_k arrives after its delivery delay: the controller answers then
        odometry = robot.last_sample
        robot.advance_to(odometry.delivery)
        for reading in robot.deliveries(odometry.delivery):
            if not isinstance(reading, OdometryReading):
                tracker.observe_fix(reading.stamp, reading.pose, reading.variance)
        measured = Odometry(odometry.stamp, MeasuredState(odometry.pose, odometry.twist.v),
                            odometry.twist.omega, odometry.pose_variance,
                            odometry.twist_variance)
        # the trajectory starts at 0: odometry stamped before it (a base clock that is
        # behind) is answered with zero, as the controller node does
        out = tracker.step(odometry.delivery, measured, samples[k:k + 1], None, dt=dt,
                           start_time=0.0, preview=lambda: preview)
        robot.command(odometry.delivery, out.command)
        rows[k] = (*odometry.truth.pose, *out.command)
        if on_cycle is not None:
            on_cycle(float(t[k]), tracker)
    log = RunLog(t=t, x=rows[:, 0], y=rows[:, 1], theta=rows[:, 2],
                 x_ref=reference.x, y_ref=reference.y, theta_ref=reference.heading,
                 v_ref=reference.speed, omega_ref=reference.angular_rate,
                 v_cmd=rows[:, 3], omega_cmd=rows[:, 4])
    metrics = tracking_metrics(log.t, log.x, log.y, log.theta,
                               log.x_ref, log.y_ref, log.theta_ref)
    return RunResult(scenario, scenario.controller.law, log, metrics)
