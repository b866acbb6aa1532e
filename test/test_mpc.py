"""The LTV-MPC (core/laws/mpc.py): its prediction, its constraints, its QP and its loop."""

from dataclasses import replace
import math

from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.core.laws import ControllerConfig, Law, MeasuredState, Mpc, Preview
from diff_drive_tracking.core.laws.kanayama import robot_frame_error
from diff_drive_tracking.core.laws.mpc import (bounds, constraint_rows, MpcMemory,
                                               MpcParameters, prediction, steps_of)
from diff_drive_tracking.core.laws.rpp import RppParameters
from diff_drive_tracking.core.model import DiffDriveGeometry, Pose2D, Twist2D, unicycle_step
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.core.trajectories import Circle, ReferenceSample
import numpy as np
import pytest

DT = 0.02
WHEELS = DiffDriveGeometry(0.033, 0.16, 6.0)   # 0.198 m/s per wheel at most
CONFIG = ControllerConfig(law=Law.MPC, max_linear_speed=0.5, max_angular_speed=2.0,
                          max_linear_acceleration=1.0, geometry=WHEELS)


def scalar(sample):
    """Return a sample of arrays (one entry) as plain floats."""
    return ReferenceSample(*(float(np.asarray(v).ravel()[0]) for v in sample))


def circle_at(t):
    """Return the circle's preview and its sample at t, as the tracker gives them."""
    circle = Circle(radius=1.0, period=40.0)   # 0.157 m/s
    return Preview(circle.sample, 0.0, 100.0), scalar(circle.sample(t))


def test_the_prediction_is_the_euler_recursion_of_the_error():
    rng = np.random.default_rng(3)
    v_r, omega_r = rng.uniform(-0.3, 0.3, 6), rng.uniform(-1.0, 1.0, 6)
    h = 0.1
    phi, gamma = prediction(v_r, omega_r, h)
    e0, u = rng.normal(size=3), rng.normal(size=12)
    e, predicted = e0, phi @ e0 + gamma @ u
    for k in range(6):
        a = np.array([[0.0, omega_r[k], 0.0], [-omega_r[k], 0.0, v_r[k]], [0.0, 0.0, 0.0]])
        b = np.array([[-1.0, 0.0], [0.0, 0.0], [0.0, -1.0]])
        e = e + h * (a @ e + b @ u[2 * k:2 * k + 2])
        np.testing.assert_allclose(predicted[3 * k:3 * k + 3], e, rtol=0, atol=1e-12)


def test_the_linear_error_model_is_the_unicycle_to_second_order():
    # one step of the true unicycle from near the reference, its robot-frame error after
    # it, against the linear model's; the difference shrinks with the square of the size
    reference = ReferenceSample(0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.2, 0.0, 0.0)
    v_r, omega_r = reference.speed, reference.angular_rate
    h, misses = 1e-3, []
    for size in (1e-2, 5e-3):
        e0 = np.array([0.5, -1.0, 0.7]) * size
        u = np.array([0.8, -0.6]) * size
        # the robot where the reference sees it with error e0 (reference at the origin)
        theta = -e0[2]
        c, s = math.cos(theta), math.sin(theta)
        x, y = -(c * e0[0] - s * e0[1]), -(s * e0[0] + c * e0[1])
        robot = unicycle_step(Pose2D(x, y, theta), Twist2D(v_r + u[0], omega_r + u[1]), h)
        later = reference.shifted(h)
        e1 = np.array(robot_frame_error(*robot, scalar(later)))
        phi, gamma = prediction(np.array([v_r]), np.array([omega_r]), h)
        miss = np.abs(phi @ e0 + gamma @ u - e1).max()
        assert miss < 0.02 * np.abs(e1 - e0).max()    # the change itself is predicted
        misses.append(miss)
    # what is left is of second order in the error: half the error, a quarter of the miss
    assert misses[1] < misses[0] / 3.0


def test_the_constraints_hold_exactly_when_the_commands_are_within_every_limit():
    n = steps_of(CONFIG.with_parameters(horizon=0.5))
    rng = np.random.default_rng(5)
    v_r, omega_r = rng.uniform(-0.2, 0.2, n), rng.uniform(-1.0, 1.0, n)
    rows = constraint_rows(n, WHEELS.track_width / 2.0, True)
    lower, upper = bounds(CONFIG, v_r, omega_r, 0.05, DT)
    wheel = WHEELS.wheel_radius * WHEELS.max_wheel_speed
    inside = outside = 0
    for _ in range(600):
        # commands near every bound: speeds a random walk from the speed sent, each step a
        # little within or beyond its acceleration bound; yaw rates about the wheel limit
        steps = rng.uniform(-1.1, 1.1, n) * np.concatenate(([0.02], np.full(n - 1, 0.1)))
        v = np.clip(0.05 + np.cumsum(steps), -0.25, 0.25)
        omega = rng.uniform(-1.0, 1.0, n) * (wheel - np.abs(v)) / 0.08 * rng.uniform(0.9, 1.1)
        u = np.empty(2 * n)
        u[0::2], u[1::2] = v - v_r, omega - omega_r
        change = np.diff(np.concatenate(([0.05], v)))
        direct = (np.all(np.abs(v) <= CONFIG.max_linear_speed) and
                  np.all(np.abs(omega) <= CONFIG.max_angular_speed) and
                  np.all(np.abs(v + 0.08 * omega) <= wheel) and
                  np.all(np.abs(v - 0.08 * omega) <= wheel) and
                  abs(change[0]) <= CONFIG.max_linear_acceleration * DT and
                  np.all(np.abs(change[1:]) <= CONFIG.max_linear_acceleration * 0.1))
        value = rows @ u
        assert bool(np.all((lower <= value) & (value <= upper))) == direct
        inside, outside = inside + direct, outside + (not direct)
    # the commands fall on both sides, often
    assert inside > 50 and outside > 50, (inside, outside)


def test_without_a_wheel_limit_there_are_no_wheel_rows():
    free = replace(CONFIG, geometry=DiffDriveGeometry())
    n = steps_of(free)
    lower, _ = bounds(free, np.zeros(n), np.zeros(n), 0.0, DT)
    assert constraint_rows(n, 0.08, False).shape == (3 * n, 2 * n) == (len(lower), 2 * n)
    assert constraint_rows(n, 0.08, True).shape == (5 * n, 2 * n)


def test_on_the_reference_it_drives_the_reference_twist():
    preview, reference = circle_at(4.0)
    law = Mpc(CONFIG)
    here = MeasuredState(Pose2D(reference.x, reference.y, reference.heading),
                         reference.speed)
    out = law.step(here, reference, MpcMemory(reference.speed), DT, preview)
    assert out.command.v == pytest.approx(reference.speed, abs=1e-4)
    assert out.command.omega == pytest.approx(reference.angular_rate, abs=1e-4)
    assert not out.memory.saturated and out.memory.solution.shape == (2 * 15,)


def test_far_off_the_command_is_within_every_limit_and_turns_towards_the_reference():
    preview, reference = circle_at(4.0)
    law = Mpc(CONFIG)
    # 0.4 m to the reference's left, same heading: the robot must turn right
    c, s = math.cos(reference.heading), math.sin(reference.heading)
    pose = Pose2D(reference.x - 0.4 * s, reference.y + 0.4 * c, reference.heading)
    memory = MpcMemory(0.1)
    for _ in range(3):
        out = law.step(MeasuredState(pose, memory.v), reference, memory, DT, preview)
        v, omega = out.command
        left, right = WHEELS.wheel_speeds(out.command)
        assert abs(v - memory.v) <= CONFIG.max_linear_acceleration * DT + 1e-12
        assert max(abs(left), abs(right)) <= WHEELS.max_wheel_speed + 1e-9
        assert abs(omega) <= CONFIG.max_angular_speed
        memory = out.memory
    assert omega < reference.angular_rate - 0.1


def test_a_warm_start_gives_the_solution_without_it():
    preview, reference = circle_at(4.0)
    law = Mpc(CONFIG)
    pose = Pose2D(reference.x + 0.05, reference.y - 0.03, reference.heading + 0.1)
    first = law.step(MeasuredState(pose, 0.12), reference, MpcMemory(0.12), DT, preview)
    warm = law.step(MeasuredState(pose, 0.12), reference, first.memory._replace(v=0.12), DT,
                    preview)
    cold = law.step(MeasuredState(pose, 0.12), reference, MpcMemory(0.12), DT, preview)
    assert tuple(warm.command) == pytest.approx(tuple(cold.command), abs=1e-4)
    assert cold.command == first.command    # the same data and start: the same bits


def test_a_step_depends_only_on_its_inputs_not_on_what_the_workspace_solved_before():
    preview, reference = circle_at(4.0)
    pose = Pose2D(reference.x + 0.05, reference.y - 0.03, reference.heading + 0.1)
    fresh, used = Mpc(CONFIG), Mpc(CONFIG)
    used.step(MeasuredState(Pose2D(0.0, 0.0, 2.0), 0.0), reference, MpcMemory(0.0), DT,
              preview)
    args = (MeasuredState(pose, 0.1), reference, MpcMemory(0.1), DT, preview)
    assert fresh.step(*args).command == used.step(*args).command


def test_a_qp_without_solution_sends_the_reference_twist_within_the_limits():
    # the speed sent is far above the limit: no step of a_max dt brings it back within
    preview, reference = circle_at(4.0)
    law = Mpc(CONFIG)
    here = MeasuredState(Pose2D(reference.x, reference.y, reference.heading), 0.9)
    out = law.step(here, reference, MpcMemory(0.9), DT, preview)
    assert out.memory.saturated and out.memory.solution is None
    # the reference's twist through the shared limits: the speed limit before the rate
    assert out.command.v == CONFIG.max_linear_speed
    assert out.command.omega == pytest.approx(reference.angular_rate)


def test_without_a_preview_it_looks_ahead_along_the_present_sample():
    preview, reference = circle_at(4.0)
    law = Mpc(CONFIG)
    pose = Pose2D(reference.x + 0.02, reference.y, reference.heading)
    given = law.step(MeasuredState(pose, 0.15), reference, MpcMemory(0.15), DT, preview)
    alone = law.step(MeasuredState(pose, 0.15), reference, MpcMemory(0.15), DT)
    assert tuple(alone.command) == pytest.approx(tuple(given.command), abs=2e-3)
    assert alone.command != given.command


@pytest.mark.parametrize('bad', [
    lambda r, m: (MeasuredState(Pose2D(math.nan, 0.0, 0.0), 0.0), r, m, DT),
    lambda r, m: (MeasuredState(Pose2D(0.0, 0.0, 0.0), math.inf), r, m, DT),
    lambda r, m: (MeasuredState(Pose2D(0.0, 0.0, 0.0), 0.0), r._replace(vx=math.nan), m, DT),
    lambda r, m: (MeasuredState(Pose2D(0.0, 0.0, 0.0), 0.0), r, m, 0.0),
])
def test_non_finite_inputs_and_no_time_step_are_refused(bad):
    preview, reference = circle_at(1.0)
    with pytest.raises(ValueError):
        Mpc(CONFIG).step(*bad(reference, MpcMemory(0.0)), preview)


@pytest.mark.parametrize('change, said', [
    ({'horizon': 2.0, 'step': 0.01}, '1 to 100 steps'),
    ({'horizon': 0.1, 'step': 0.5}, '1 to 100 steps'),
    ({'yaw_rate_weight': 0.0}, "'mpc.yaw_rate_weight' must be > 0"),
    ({'heading_weight': -1.0}, "'mpc.heading_weight' must be >= 0"),
    ({'horizon': 10.0}, "'mpc.horizon' must be <= 5"),     # the node's range, the same
])
def test_a_configuration_that_makes_no_qp_is_refused(change, said):
    with pytest.raises(ValueError, match=said):
        MpcParameters(**change)


def test_it_recovers_from_a_kick_within_the_limits():
    # kicked 0.2 m sideways at 8 s of a 5 m line (the transients suite)
    result = simulate(load_scenario('kicked_line').with_law(Law.MPC))
    log = result.log
    error = np.hypot(log.x - log.x_ref, log.y - log.y_ref)
    assert error[log.t < 7.9].max() < 5e-3
    assert error[log.t > 8.0].max() == pytest.approx(0.2, abs=2e-3)
    # measured: within 5 mm 1.44 s after the kick, 0.9 mm (the noise) from 2 s on
    assert error[log.t > 10.0].max() < 3e-3
    c = result.scenario.controller
    assert np.abs(log.v_cmd).max() <= c.max_linear_speed
    assert np.abs(log.omega_cmd).max() <= c.max_angular_speed


# --- the QP's parts, to the value (the mutation tests' selection) -------------------------

def cost_gradient(config, v_r, omega_r, e0, inputs):
    """Return dJ/dU of the cost the module documents, at the inputs U (deviations)."""
    n = len(v_r)
    p = config.parameters
    phi, gamma = prediction(v_r, omega_r, p.step)
    w = np.tile((p.position_weight, p.position_weight, p.heading_weight), n)
    r = np.tile((p.speed_weight, p.yaw_rate_weight), n)
    errors = phi @ e0 + gamma @ inputs
    return 2.0 * gamma.T @ (w * errors) + 2.0 * r * inputs


def test_within_the_limits_the_plan_is_the_minimum_of_the_weighted_cost():
    preview, reference = circle_at(4.0)
    config = replace(CONFIG, max_linear_acceleration=20.0)    # no constraint acts
    pose = Pose2D(reference.x + 0.002, reference.y - 0.001, reference.heading + 0.004)
    here = MeasuredState(pose, reference.speed)
    solution, _, twist = Mpc(config).plan(here, reference, MpcMemory(reference.speed), DT,
                                          preview)
    e0 = np.array(robot_frame_error(*pose, reference))
    at_zero = cost_gradient(config, twist[0], twist[1], e0, np.zeros_like(solution))
    at_plan = cost_gradient(config, twist[0], twist[1], e0, solution)
    assert np.linalg.norm(at_plan) < 1e-3 * np.linalg.norm(at_zero)


def test_the_plan_is_made_about_the_reference_ahead_and_the_present_sample_first():
    # a line that accelerates and a figure-eight whose yaw rate changes, each along its
    # own preview; the present from the sample handed in, which here is another one
    from diff_drive_tracking.core.trajectories import FigureEight, Line
    for trajectory in (Line(speed=0.4, length=5.0, profile='trapezoid', max_acceleration=0.2),
                       FigureEight()):
        preview = Preview(trajectory.sample, 0.0, 100.0)
        present = scalar(trajectory.sample(1.05))
        reference = present._replace(t=1.0)
        here = MeasuredState(Pose2D(present.x, present.y, present.heading), present.speed)
        _, _, twist = Mpc(CONFIG).plan(here, reference, MpcMemory(present.speed), DT, preview)
        ahead = trajectory.sample(1.0 + CONFIG.parameters.step * np.arange(1, 15))
        assert twist.shape == (2, 15)
        assert twist[:, 0] == pytest.approx((present.speed, present.angular_rate), abs=1e-12)
        assert twist[0, 1:] == pytest.approx(np.asarray(ahead.speed), abs=1e-12)
        assert twist[1, 1:] == pytest.approx(np.asarray(ahead.angular_rate), abs=1e-12)
    assert len(set(np.round(twist[1], 6))) > 5        # the yaw rate changes over it


def test_a_reference_beyond_the_limits_is_planned_about_them():
    # reversing at 0.8 m/s and turning at -3 rad/s, then forwards at 0.8 m/s and 3 rad/s:
    # beyond the limits (0.5 m/s, 2 rad/s) either way
    backwards = ReferenceSample(0.0, 0.0, 0.0, 0.8, 0.0, 0.0, -2.4, 0.0, 0.0,
                                direction=-1.0)
    forwards = backwards._replace(ay=2.4, direction=1.0)
    for reference, sense in ((backwards, -1.0), (forwards, 1.0)):
        assert (reference.speed, reference.angular_rate) == pytest.approx((0.8 * sense,
                                                                           3.0 * sense))
        preview = Preview.of_sample(reference)
        here = MeasuredState(Pose2D(0.0, 0.0, 0.0), 0.5 * sense)
        _, _, twist = Mpc(CONFIG).plan(here, reference, MpcMemory(0.5 * sense), DT, preview)
        ahead = preview.sample(0.1 * np.arange(15))
        assert twist[0] == pytest.approx(np.clip(ahead.speed, -0.5, 0.5), abs=1e-12)
        assert twist[1] == pytest.approx(np.clip(ahead.angular_rate, -2.0, 2.0), abs=1e-12)
        assert twist[0, 0] == 0.5 * sense and twist[1, 0] == 2.0 * sense


def test_the_plan_meets_the_wheel_limit_and_goes_to_it_when_it_must():
    # 0.4 m beside the reference, turned from it: the plan asks for all the wheels give
    preview, reference = circle_at(4.0)
    c, s = math.cos(reference.heading), math.sin(reference.heading)
    pose = Pose2D(reference.x - 0.4 * s, reference.y + 0.4 * c, reference.heading + 0.5)
    solution, _, twist = Mpc(CONFIG).plan(MeasuredState(pose, 0.15), reference,
                                          MpcMemory(0.15), DT, preview)
    v = twist[0] + solution[0::2]
    omega = twist[1] + solution[1::2]
    wheel = np.abs(v) + WHEELS.track_width / 2.0 * np.abs(omega)
    limit = WHEELS.wheel_radius * WHEELS.max_wheel_speed
    assert wheel.max() <= limit + 1e-5
    assert wheel.max() >= limit - 1e-4


def test_the_command_is_the_first_planned_input_about_the_reference():
    preview, reference = circle_at(4.0)
    law = Mpc(replace(CONFIG, max_linear_acceleration=20.0))
    pose = Pose2D(reference.x + 0.002, reference.y - 0.001, reference.heading + 0.004)
    here = MeasuredState(pose, reference.speed)
    memory = MpcMemory(reference.speed)
    solution, dual, twist = law.plan(here, reference, memory, DT, preview)
    out = law.step(here, reference, memory, DT, preview)
    assert out.command.v == twist[0, 0] + solution[0]
    assert out.command.omega == twist[1, 0] + solution[1]
    assert solution[1] != solution[3]
    # the memory keeps the solution and its multipliers for the next warm start
    assert np.array_equal(out.memory.solution, solution)
    assert np.array_equal(out.memory.dual, dual) and len(dual) == 4 * 15 + 15
    assert out.memory.saturated is False


def test_a_cut_command_is_said_and_no_solution_keeps_no_multipliers():
    preview, reference = circle_at(4.0)
    law = Mpc(CONFIG)
    # 0.2 m to the left, turned 1 rad right, slow: the plan's first yaw rate is 2e-5 rad/s
    # beyond what the wheels allow at its speed (the solver meets the bound to 1e-6); it
    # is put onto the wheels' limit, and that is a cut, though the QP had a solution
    c, s = math.cos(reference.heading), math.sin(reference.heading)
    pose = Pose2D(reference.x - 0.2 * s, reference.y + 0.2 * c, reference.heading - 1.0)
    out = law.step(MeasuredState(pose, 0.05), reference, MpcMemory(0.05), DT, preview)
    left, right = WHEELS.wheel_speeds(out.command)
    assert max(abs(left), abs(right)) <= WHEELS.max_wheel_speed * (1 + 1e-12)
    assert max(abs(left), abs(right)) == pytest.approx(WHEELS.max_wheel_speed, rel=1e-12)
    assert out.memory.solution is not None and out.memory.saturated is True
    # the same at 0.16 m/s, where the wheels leave less than 1 rad/s of yaw rate (0.725)
    pose = Pose2D(reference.x - 0.1 * s, reference.y + 0.1 * c, reference.heading - 1.0)
    fast = law.step(MeasuredState(pose, 0.16), reference, MpcMemory(0.16), DT, preview)
    left, right = WHEELS.wheel_speeds(fast.command)
    assert max(abs(left), abs(right)) == pytest.approx(WHEELS.max_wheel_speed, rel=1e-12)
    assert abs(fast.command.omega) < 1.0 and fast.memory.saturated is True
    here = MeasuredState(Pose2D(reference.x, reference.y, reference.heading), 0.9)
    none = law.step(here, reference, MpcMemory(0.9), DT, preview)
    assert none.memory.solution is None and none.memory.dual is None
    assert none.memory.saturated is True


def test_without_a_solution_the_reference_twist_goes_through_the_saturation_asked_for():
    # the reference turns at 2.5 rad/s, beyond the 2.0 allowed; the speed sent is far off
    reference = ReferenceSample(0.0, 0.0, 0.0, 0.2, 0.0, 0.0, 0.5, 0.0, 0.0)
    here = MeasuredState(Pose2D(0.0, 0.0, 0.0), 0.9)
    free = replace(CONFIG, geometry=DiffDriveGeometry())
    alone = Mpc(free).step(here, reference, MpcMemory(0.9), DT).command
    curvature = Mpc(replace(free, saturation='curvature'))
    kept = curvature.step(here, reference, MpcMemory(0.9), DT).command
    assert tuple(alone) == (0.5, 2.0)
    assert kept.v == 0.5 and kept.omega < 2.0


def test_refusals_say_what_they_refuse():
    preview, reference = circle_at(1.0)
    with pytest.raises(ValueError, match='^the MPC got a non-finite value in the state, '
                                         'reference or memory$'):
        Mpc(CONFIG).step(MeasuredState(Pose2D(0.0, 0.0, 0.0), 0.0), reference,
                         MpcMemory(math.nan), DT, preview)
    with pytest.raises(ValueError, match=r'^dt must be > 0 s, got -0\.02$'):
        Mpc(CONFIG).step(MeasuredState(Pose2D(0.0, 0.0, 0.0), 0.0), reference,
                         MpcMemory(0.0), -DT, preview)


def test_a_horizon_of_one_step_is_one_step():
    one = CONFIG.with_parameters(horizon=0.1, step=0.1)
    assert steps_of(one) == 1
    preview, reference = circle_at(4.0)
    here = MeasuredState(Pose2D(reference.x, reference.y, reference.heading), reference.speed)
    solution, _, twist = Mpc(one).plan(here, reference, MpcMemory(reference.speed), DT,
                                       preview)
    assert solution.shape == (2,) and twist.shape == (2, 1)


@pytest.mark.parametrize('law, change', [
    (Law.MPC, {'heading_weight': 0.0}),                  # a weight may be 0
    (Law.RPP, {'min_approach_linear_velocity': 0.0}),
    (Law.MPC, {'horizon': 5.0, 'step': 0.05}),           # 100 steps, the most
    (Law.RPP, {'min_lookahead_dist': 0.6, 'max_lookahead_dist': 0.6}),
])
def test_the_peer_laws_settings_at_their_bounds_are_accepted(law, change):
    config = ControllerConfig(law=law).with_parameters(**change)
    assert all(getattr(config.parameters, key) == value for key, value in change.items())


def test_an_infinite_weight_and_reversing_with_rotating_are_refused_in_full():
    with pytest.raises(ValueError, match="^parameter 'mpc.heading_weight' must be <= 1e"):
        MpcParameters(heading_weight=math.inf)
    with pytest.raises(ValueError) as refused:
        RppParameters(allow_reversing=True)
    assert str(refused.value) == (
        'rpp.allow_reversing and rpp.use_rotate_to_heading cannot both be true (as in '
        'Nav2): a carrot behind the robot is either driven to backwards or turned to')
