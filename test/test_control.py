"""The tracking law of eqs. (9)-(16): structure, transform, guards and limits."""

from dataclasses import replace
import math
import re

from diff_drive_tracking.core.laws import (control_input, control_step, ControllerConfig,
                                           Gains, Law, measured_state_vector, MeasuredState,
                                           PAPER_LAWS)
from diff_drive_tracking.core.model import Pose2D
from diff_drive_tracking.core.trajectories import Circle, FigureEight, ReferenceSample
import numpy as np
import pytest

EXACT = 1e-12
DT = 0.02


def on_reference(ref, speed=None):
    speed = ref.speed if speed is None else speed
    return MeasuredState(Pose2D(ref.x, ref.y, ref.heading), speed)


def test_gains_from_poles_give_the_characteristic_polynomial():
    # values at which wn ** 2 and 2 wn, or zeta and 1 / zeta, differ
    gains = Gains.from_poles(2.5, 0.7, 3.0, 0.8)
    # s^2 + k2 s + k1 must have roots with |s| = wn and -Re(s)/|s| = zeta
    for k_pos, k_vel, wn, zeta in ((gains.k1, gains.k2, 2.5, 0.7),
                                   (gains.k3, gains.k4, 3.0, 0.8)):
        roots = np.roots([1.0, k_vel, k_pos])
        np.testing.assert_allclose(np.abs(roots), wn, rtol=1e-6)
        np.testing.assert_allclose(-roots.real / np.abs(roots), zeta, rtol=1e-6)


@pytest.mark.parametrize('weights', [(1.0, 0.0, 1.0, 4.0, 2.0, 0.5),
                                     (100.0, 3.0, 0.2, 0.01, 0.0, 10.0)])
def test_lqr_gains_are_the_riccati_solution_of_each_double_integrator(weights):
    from scipy.linalg import solve_continuous_are
    gains = Gains.from_lqr(*weights)
    a, b = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    for (q_position, q_velocity, r), k in ((weights[:3], (gains.k1, gains.k2)),
                                           (weights[3:], (gains.k3, gains.k4))):
        p = solve_continuous_are(a, b, np.diag([q_position, q_velocity]), np.array([[r]]))
        assert np.allclose(k, (b.T @ p / r)[0], rtol=1e-9)
    # with no velocity weight the classic result: damping 1 / sqrt(2)
    plain = Gains.from_lqr(9.0, 0.0, 1.0, 9.0, 0.0, 1.0)
    assert plain.k2 / (2.0 * plain.k1 ** 0.5) == pytest.approx(2.0 ** -0.5)


@pytest.mark.parametrize('bad', [(0.0, 0.0, 1.0), (1.0, -1.0, 1.0), (1.0, 0.0, 0.0),
                                 (float('nan'), 0.0, 1.0)])
def test_lqr_refuses_weights_without_a_stabilizing_solution(bad):
    with pytest.raises(ValueError, match='LQR weights of y'):
        Gains.from_lqr(1.0, 0.0, 1.0, *bad)
    with pytest.raises(ValueError, match='LQR weights of x must'):
        Gains.from_lqr(*bad, 1.0, 0.0, 1.0)


def test_the_extra_acceleration_is_added_to_u_with_feedback_only():
    ref = FigureEight().sample(3.0)
    measured = MeasuredState(Pose2D(ref.x + 0.1, ref.y - 0.05, ref.heading + 0.2), 0.2)
    for law in (Law.FB, Law.FF_FB):
        plain = control_input(ControllerConfig(law=law), measured, ref)
        pushed = control_input(ControllerConfig(law=law), measured, ref, extra=(0.3, -0.2))
        np.testing.assert_allclose(pushed - plain, [0.3, -0.2], atol=EXACT)
    ff = ControllerConfig(law=Law.FF)
    np.testing.assert_array_equal(control_input(ff, measured, ref, extra=(0.3, -0.2)),
                                  control_input(ff, measured, ref))


def test_gain_matrix_has_the_structure_of_eq_13():
    k = Gains(1.0, 2.0, 3.0, 4.0).matrix
    np.testing.assert_array_equal(k, [[1.0, 2.0, 0.0, 0.0], [0.0, 0.0, 3.0, 4.0]])


@pytest.mark.parametrize('bad', [0.0, -1.0, float('nan'), float('inf')])
def test_unstable_or_invalid_gains_are_refused(bad):
    with pytest.raises(ValueError, match='k3 must be > 0'):
        Gains(1.0, 1.0, bad, 1.0)


def test_state_vector_follows_eq_9():
    x = measured_state_vector(MeasuredState(Pose2D(1.0, 2.0, math.pi / 6), 0.4))
    np.testing.assert_allclose(x, [1.0, 0.4 * math.cos(math.pi / 6), 2.0,
                                   0.4 * math.sin(math.pi / 6)], atol=EXACT)


def test_three_variants_share_one_sum():
    ref = FigureEight().sample(3.0)
    measured = MeasuredState(Pose2D(ref.x + 0.1, ref.y - 0.05, ref.heading + 0.2), 0.2)
    u = {law: control_input(ControllerConfig(law=law), measured, ref) for law in PAPER_LAWS}
    np.testing.assert_allclose(u[Law.FF], ref.u_inv, atol=EXACT)
    np.testing.assert_allclose(u[Law.FF_FB], u[Law.FF] + u[Law.FB], atol=EXACT)
    error = ref.state - measured_state_vector(measured)
    np.testing.assert_allclose(u[Law.FB], ControllerConfig().gains.matrix @ error, atol=EXACT)


@pytest.mark.parametrize('law', [Law.FF, Law.FF_FB])
def test_on_the_reference_the_command_is_the_reference_twist(law):
    ref = FigureEight().sample(4.0)
    config = ControllerConfig(law=law)
    out = control_step(config, on_reference(ref), ref, ref.speed, DT)
    assert out.command.omega == pytest.approx(ref.angular_rate, abs=EXACT)
    assert out.vdot == pytest.approx(ref.acceleration, abs=EXACT)
    assert out.command.v == pytest.approx(ref.speed + ref.acceleration * DT, abs=EXACT)


def test_feedback_alone_does_not_turn_on_the_reference():
    ref = FigureEight().sample(4.0)
    out = control_step(ControllerConfig(law=Law.FB), on_reference(ref), ref, ref.speed, DT)
    assert out.command.omega == pytest.approx(0.0, abs=EXACT)
    assert out.command.v == pytest.approx(ref.speed, abs=EXACT)


def test_transform_inverts_eqs_14_and_15():
    ref = Circle().sample(0.0)
    measured = MeasuredState(Pose2D(0.3, 0.1, 0.8), 0.5)
    config = ControllerConfig(law=Law.FB)
    out = control_step(config, measured, ref, 0.5, DT)
    theta, v = 0.8, 0.5
    # xdd = vdot cos - v omega sin, ydd = vdot sin + v omega cos must give back U
    xdd = out.vdot * math.cos(theta) - v * out.command.omega * math.sin(theta)
    ydd = out.vdot * math.sin(theta) + v * out.command.omega * math.cos(theta)
    np.testing.assert_allclose([xdd, ydd], out.u, atol=1e-12)


@pytest.mark.parametrize('v', [0.0, -0.0, 1e-12, -1e-9])
def test_zero_speed_guard_keeps_the_command_finite(v):
    ref = Circle().sample(1.0)
    config = ControllerConfig(min_speed=0.05, max_angular_speed=50.0)
    out = control_step(config, MeasuredState(Pose2D(0.0, 0.0, 0.0), v), ref, v, DT)
    assert all(math.isfinite(c) for c in out.command)
    assert abs(out.command.omega) <= np.linalg.norm(out.u) / 0.05 + EXACT


def test_limits_clamp_speed_rate_and_integrator():
    ref = Circle(radius=1.0, period=2.0).sample(0.0)
    config = ControllerConfig(max_linear_speed=0.3, max_angular_speed=0.5,
                              max_linear_acceleration=1.0)
    far = MeasuredState(Pose2D(ref.x - 5.0, ref.y - 5.0, 0.0), 0.0)
    out = control_step(config, far, ref, 0.29, 0.1)
    assert abs(out.vdot) <= 1.0
    assert abs(out.command.v) <= 0.3 and out.v_integrated == out.command.v
    assert abs(out.command.omega) <= 0.5


@pytest.mark.parametrize('field', ['x', 'theta', 'v', 'reference'])
def test_non_finite_input_is_an_error_not_a_nan_command(field):
    ref = Circle().sample(1.0)
    pose = Pose2D(float('nan') if field == 'x' else 0.0, 0.0,
                  float('inf') if field == 'theta' else 0.0)
    v = float('nan') if field == 'v' else 0.1
    if field == 'reference':
        ref = ref._replace(ax=float('nan'))
    with pytest.raises(ValueError, match='^control_step got a non-finite value in the state, '
                                         'reference or time step$'):
        control_step(ControllerConfig(), MeasuredState(pose, v), ref, 0.1, DT)


def test_unknown_law_is_refused():
    with pytest.raises(ValueError, match="'pid' is not a known law \\(known: ff, fb, ff_fb"):
        ControllerConfig(law='pid')


def test_the_turn_gain_bounds_the_heading_loop_at_rest_to_turn_gain_sin_of_the_angle():
    ref = Circle().sample(1.0)    # moving forward, sigma = 1
    robot = MeasuredState(Pose2D(ref.x - 0.5, ref.y + 0.3, 0.4), 0.0)
    plain = control_step(ControllerConfig(max_angular_speed=50.0), robot, ref, 0.0, DT)
    bounded = control_step(ControllerConfig(max_angular_speed=50.0, turn_gain=5.0),
                           robot, ref, 0.0, DT)
    u1, u2 = plain.u
    angle = math.atan2(u2, u1) - 0.4     # from the heading to U
    # without the gain: eq. (16) over min_speed, |U| / 0.05 per unit of sin(angle)
    assert plain.command.omega == pytest.approx(math.hypot(u1, u2) * math.sin(angle) / 0.05)
    assert bounded.command.omega == pytest.approx(5.0 * math.sin(angle), rel=1e-12)
    assert bounded.u == plain.u and bounded.command.v == plain.command.v


def test_above_its_floor_the_turn_gain_leaves_eq_16_as_it_is():
    ref = Circle().sample(1.0)
    robot = MeasuredState(Pose2D(ref.x - 0.01, ref.y + 0.02, ref.heading + 0.05), ref.speed)
    plain = control_step(ControllerConfig(), robot, ref, ref.speed, DT)
    assert math.hypot(*plain.u) / 5.0 < ref.speed     # the floor is below the speed
    assert control_step(ControllerConfig(turn_gain=5.0), robot, ref, ref.speed, DT) == plain


def heading_loop_gain(config, out):
    """Return the zero-speed guard's heading-loop gain |U| / floor of a step [1/s]."""
    demand = math.hypot(*out.u)
    return demand / max(config.min_speed, demand / config.turn_gain)


@pytest.mark.parametrize('turned', [math.pi - 0.4, -(math.pi - 0.4)])
def test_driving_the_reference_backwards_backs_on_and_turns_towards_its_heading(turned):
    ref = Circle().sample(1.0)
    # on the reference, turned by 2.74 rad either way, driving its way backwards (the other
    # solution of eqs. 9-16): the paper's law holds it there
    theta = ref.heading + turned
    backwards = MeasuredState(Pose2D(ref.x, ref.y, theta), -ref.speed)
    free = control_step(ControllerConfig(), backwards, ref, -ref.speed, DT)
    assert free.command.v < -0.9 * ref.speed
    # the reference direction keeps eq. (16)'s speed, and its yaw rate is the guard's
    # heading loop towards the reference's heading, the shorter way round
    config = ControllerConfig(direction='reference', turn_gain=5.0, max_angular_speed=50.0)
    out = control_step(config, backwards, ref, -ref.speed, DT)
    assert out.command.v == free.command.v and out.vdot == free.vdot
    loop = heading_loop_gain(config, out)
    assert loop == pytest.approx(5.0)
    assert out.command.omega == pytest.approx(-loop * turned, rel=1e-12)
    assert not out.saturated
    # with the curvature saturation it is no arc: omega is clamped alone, v is kept
    tight = replace(config, saturation='curvature', max_angular_speed=2.0)
    out = control_step(tight, backwards, ref, -ref.speed, DT)
    assert out.command.v == free.command.v
    assert out.command.omega == math.copysign(2.0, -turned) and out.saturated


@pytest.mark.parametrize('short, u_way', [(0.05, True), (0.4, False)])
def test_facing_nearly_away_the_reference_direction_turns_the_way_u_points(short, u_way):
    ref = Circle().sample(1.0)
    # turned by pi - short, so the shorter way round to the reference's heading is negative;
    # 0.3 m to the right of the reference as the robot faces, so U points to its left
    theta = ref.heading + math.pi - short
    left = (-math.sin(theta), math.cos(theta))
    robot = MeasuredState(Pose2D(ref.x - 0.3 * left[0], ref.y - 0.3 * left[1], theta),
                          -ref.speed)
    config = ControllerConfig(direction='reference', turn_gain=5.0, max_angular_speed=50.0)
    out = control_step(config, robot, ref, -ref.speed, DT)
    u1, u2 = out.u
    assert -math.sin(theta) * u1 + math.cos(theta) * u2 > 0.0      # U points left
    loop = heading_loop_gain(config, out)
    if u_way:
        # within 18 degrees of away, the two ways about as long: the way U points, the
        # longer one by 2 short
        assert out.command.omega == pytest.approx(loop * (math.pi + short), rel=1e-12)
    else:
        # beyond it the shorter way, although U points the other
        assert out.command.omega == pytest.approx(-loop * (math.pi - short), rel=1e-12)


def test_u_straight_along_the_heading_keeps_the_shorter_way_round():
    # facing +x and backing, the reference ahead on the robot's own line and leaving along
    # -x (no y offset or motion): U has no part across the heading (lateral is 0)
    ref = ReferenceSample(1.0, 0.5, 0.0, -0.2, 0.0, 0.0, 0.0, 0.0, 0.0)
    robot = MeasuredState(Pose2D(0.0, 0.0, 0.0), -0.1)
    config = ControllerConfig(direction='reference', turn_gain=5.0, max_angular_speed=50.0)
    out = control_step(config, robot, ref, -0.1, DT)
    assert out.u[1] == 0.0 and out.command.v < 0.0
    loop = heading_loop_gain(config, out)
    # turned by exactly pi: no side of U to prefer, and the wrap's [-pi, pi) gives -pi
    assert out.command.omega == pytest.approx(-loop * math.pi, rel=1e-12)


def test_a_speed_cut_at_its_limit_reports_the_rate_the_integrator_moved_by():
    ref = Circle().sample(1.0)
    # well behind the reference at the speed limit, asked to speed up further: the
    # integrator holds the limit, and vdot says how it moved (back-calculation)
    along = (ref.vx / ref.speed, ref.vy / ref.speed)
    behind = MeasuredState(Pose2D(ref.x - 0.5 * along[0], ref.y - 0.5 * along[1],
                                  ref.heading), 0.29)
    config = ControllerConfig(max_linear_speed=0.3)
    out = control_step(config, behind, ref, 0.29, DT)
    assert out.command.v == 0.3 and out.saturated
    assert out.vdot == (0.3 - 0.29) / DT
    assert math.cos(ref.heading) * out.u[0] + math.sin(ref.heading) * out.u[1] > out.vdot


def test_a_robot_facing_the_reference_way_may_still_back_off_a_little():
    ref = Circle().sample(1.0)
    # ahead of the reference and facing along it: slowing through zero into a short
    # reverse is the fastest way back, and the reference direction leaves it alone
    along = (ref.vx / ref.speed, ref.vy / ref.speed)
    ahead = MeasuredState(Pose2D(ref.x + 0.6 * along[0], ref.y + 0.6 * along[1],
                                 ref.heading), 0.0)
    free = control_step(ControllerConfig(), ahead, ref, 0.0, DT)
    assert free.command.v < 0.0
    assert control_step(ControllerConfig(direction='reference'), ahead, ref, 0.0, DT) == free


@pytest.mark.parametrize('key, value, message', [
    ('turn_gain', -1.0, "parameter 'turn_gain' must be >= 0, got -1.0"),
    ('turn_gain', math.inf, "parameter 'turn_gain' must be <= 1000, got inf"),
    ('turn_gain', math.nan, "parameter 'turn_gain' must be a number, got nan"),
    ('direction', 'sideways', "parameter 'direction' must be one of free, reference"),
])
def test_a_bad_turn_gain_or_direction_is_refused(key, value, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        ControllerConfig(**{key: value})


def test_a_law_given_by_name_becomes_the_law():
    assert ControllerConfig(law='fb').law is Law.FB


@pytest.mark.parametrize('settings, message', [
    ({'saturation': 'soft'}, "parameter 'saturation' must be one of independent, "
                             "curvature, got 'soft'"),
    # 1 / k2 = 0.25 s with wn 2, zeta 1: the bound itself is unstable, 1e4 s the longest
    ({'integral_time': 0.25}, 'integral_time must be 0 (off) or in (0.25, 1e4] s'),
    ({'integral_time': 10000.5}, "parameter 'integral_time' must be <= 10000"),
])
def test_a_bad_saturation_or_integral_time_is_refused_and_named(settings, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        ControllerConfig(**settings)
    assert ControllerConfig(integral_time=1e4).integral_time == 1e4
    assert ControllerConfig(integral_time=0.2501).integral_time == 0.2501


@pytest.mark.parametrize('dt', [0.0, -0.02])
def test_a_period_that_is_not_positive_is_refused(dt):
    ref = Circle().sample(1.0)
    with pytest.raises(ValueError, match=re.escape(f'dt must be > 0 s, got {dt!r}')):
        control_step(ControllerConfig(), on_reference(ref), ref, ref.speed, dt)


# a reference standing at (1, 0) facing +x, in plain floats (a Path's sample, as a node has)
AT_REST = ReferenceSample(0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def test_at_rest_on_a_reference_at_rest_the_reference_direction_commands_nothing():
    ref = AT_REST
    here = MeasuredState(Pose2D(ref.x, ref.y, ref.rest_heading), 0.0)
    for direction in ('free', 'reference'):
        out = control_step(ControllerConfig(direction=direction), here, ref, 0.0, DT)
        assert out.command == (0.0, 0.0) and not out.saturated


def test_backing_off_a_reference_at_rest_is_no_driving_it_backwards():
    # moving backwards, the reference standing still: no sense of the reference to oppose
    ref = AT_REST
    here = MeasuredState(Pose2D(ref.x, ref.y, ref.rest_heading), -0.1)
    free = control_step(ControllerConfig(), here, ref, -0.1, DT)
    assert control_step(ControllerConfig(direction='reference'), here, ref, -0.1, DT) == free


def test_a_turn_on_the_spot_cut_by_the_curvature_saturation_is_saturated():
    # at rest on a reference that leaves sideways (along +y, the robot facing +x): no
    # speed to integrate, a yaw rate beyond the limit, scaled to it
    ref = ReferenceSample(1.0, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0)
    here = MeasuredState(Pose2D(0.0, 0.0, 0.0), 0.0)
    config = ControllerConfig(saturation='curvature', max_angular_speed=0.1)
    out = control_step(config, here, ref, 0.0, DT)
    assert out.command.v == 0.0 and out.command.omega == pytest.approx(0.1, rel=1e-12)
    assert out.saturated


def test_within_every_limit_the_rate_is_the_one_integrated_to_the_bit():
    ref = Circle().sample(1.0)
    here = MeasuredState(Pose2D(ref.x + 0.013, ref.y - 0.007, ref.heading + 0.01),
                         ref.speed - 0.003)
    out = control_step(ControllerConfig(), here, ref, ref.speed - 0.003, DT)
    assert not out.saturated
    assert out.command.v == (ref.speed - 0.003) + out.vdot * DT
    assert out.vdot == out.u[0] * math.cos(ref.heading + 0.01) + \
        out.u[1] * math.sin(ref.heading + 0.01)


def test_backing_while_the_reference_moves_square_to_the_heading_is_no_opposing_it():
    # the reference leaves along +y, the robot faces +x backing at 0.1 m/s: the reference's
    # sense along the heading is zero, so nothing is driven against it
    ref = ReferenceSample(1.0, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0)
    here = MeasuredState(Pose2D(0.0, 0.0, 0.0), -0.1)
    free = control_step(ControllerConfig(), here, ref, -0.1, DT)
    assert control_step(ControllerConfig(direction='reference'), here, ref, -0.1, DT) == free
