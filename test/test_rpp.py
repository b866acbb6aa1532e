"""Nav2's Regulated Pure Pursuit (core/laws/rpp.py): path, carrot, regulation, goal."""

from dataclasses import replace
import math

from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.core.laws import (ControllerConfig, Law, MeasuredState, Preview,
                                           RegulatedPurePursuit)
from diff_drive_tracking.core.laws.rpp import (carrot, circle_crossing, curvature, FINE_STEP,
                                               LOCAL_EXTENT, local_path, path_of,
                                               PATH_SPACING, prune,
                                               regulated_speed, rotate_to, RppMemory,
                                               RppParameters,
                                               RppPath, SEARCH_DISTANCE)
from diff_drive_tracking.core.model import Pose2D, wrap_angle
from diff_drive_tracking.core.path_metrics import path_metrics
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.core.trajectories import Circle, Line, ReferenceSample
import numpy as np
import pytest

DT = 0.05
CONFIG = ControllerConfig(law=Law.RPP, max_linear_speed=1.0, max_angular_speed=3.0,
                          max_linear_acceleration=50.0)


def straight(length=3.0):
    """Return a preview of a line along x from rest, 0.2 m/s, and its path."""
    line = Line(speed=0.2, length=length, profile='trapezoid')
    end = length / 0.2 + 5.0     # at rest at the end well before
    preview = Preview(line.sample, 0.0, end)
    return preview, path_of(preview)


def at_rest():
    return ReferenceSample(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def test_the_path_is_the_reference_resampled_every_5_cm_to_its_end():
    preview, path = straight(3.0)
    steps = np.hypot(np.diff(path.x), np.diff(path.y))
    assert steps[:-1] == pytest.approx(PATH_SPACING, abs=1e-9)
    assert 0.0 < steps[-1] <= PATH_SPACING + 1e-9
    assert (path.x[0], path.x[-1]) == pytest.approx((0.0, 3.0), abs=1e-9)
    assert np.abs(path.y).max() < 1e-12
    assert path.length[-1] == pytest.approx(3.0, abs=1e-9)
    assert path.goal_yaw == pytest.approx(0.0)


def test_a_reference_at_rest_makes_a_path_of_one_pose():
    preview = Preview(lambda t: ReferenceSample(t, 1.0 + 0.0 * t, 2.0 + 0.0 * t, *(
        0.0 * t,) * 6, rest_heading=0.5), 0.0, 10.0)
    path = path_of(preview)
    assert (len(path.x), float(path.x[0]), float(path.y[0]), path.goal_yaw) == \
        (1, 1.0, 2.0, 0.5)


class Recorded:
    """A reference along x at 0.1 m/s from ``x0`` that remembers the times it was asked for."""

    def __init__(self, x0=0.0, speed=0.1):
        self.x0, self.speed, self.times = x0, speed, None

    def sample(self, times):
        self.times = np.asarray(times, dtype=float)
        zero = 0.0 * self.times
        return ReferenceSample(self.times, self.x0 + self.speed * self.times, zero,
                               self.speed + zero, zero, zero, zero, zero, zero)


@pytest.mark.parametrize('start, end', [(0.0, 10.0), (5.0, 15.0), (2.0, 2.004), (3.0, 3.0)])
def test_the_reference_is_sampled_over_its_span_every_fine_step_with_the_fewest_samples(
        start, end):
    reference = Recorded()
    path_of(Preview(reference.sample, start, end))
    times = reference.times
    assert (times[0], times[-1]) == (start, end)
    assert len(times) >= 2 and np.all(np.diff(times) <= FINE_STEP * (1 + 1e-12))
    # one sample fewer would leave a step longer than FINE_STEP
    assert len(times) == 2 or (end - start) / (len(times) - 2) > FINE_STEP


def test_a_preview_of_two_samples_is_resampled_along_the_chord_between_them():
    # 1 m within one fine step (a coarse preview): 21 poses, not its end alone; and a
    # length of exactly 1 m is no rest
    reference = Recorded(speed=1.0 / 0.004)
    path = path_of(Preview(reference.sample, 0.0, 0.004))
    assert len(reference.times) == 2 and path.length[-1] == 1.0
    assert path.length == pytest.approx(np.arange(21) * PATH_SPACING, abs=1e-12)
    assert path.x == pytest.approx(np.arange(21) * PATH_SPACING, abs=1e-12)


def test_the_nearest_pose_is_searched_ahead_only_and_not_beyond_the_search_distance():
    # two laps of a circle of 1 m radius (6.28 m a lap): the robot at the start of the
    # second lap is matched on the lap its last match was on
    circle = Circle(radius=1.0, period=20.0)
    path = path_of(Preview(circle.sample, 0.0, 40.0))
    first = prune(path, 0, 1.0, 0.0)
    assert first == 0
    ahead = prune(path, 10, 1.0, 0.0)          # past the start: not back to it
    assert ahead == 10
    # 1 m along the first lap the start of the second (6.28 m) is beyond the search
    assert path.length[20] + SEARCH_DISTANCE < 2 * math.pi
    assert prune(path, 20, 1.0, 0.0) == 20
    # 5 m along, it is within it: the robot there is found on the second lap
    assert prune(path, 100, 1.0, 0.0) == int(round(2 * math.pi / PATH_SPACING))


def test_a_pose_at_the_search_distance_exactly_is_searched():
    # poses every 5 cm: the one 1.5 m ahead is within Nav2's max_robot_pose_search_dist
    _, path = straight(3.0)
    ahead = int(round(SEARCH_DISTANCE / PATH_SPACING))
    assert path.length[ahead] == SEARCH_DISTANCE
    assert prune(path, 0, 1.8, 0.0) == ahead
    assert prune(path, 0, SEARCH_DISTANCE - 0.01, 0.0) == ahead


def test_the_local_path_is_in_the_robot_frame_and_cut_where_it_leaves_the_extent():
    _, path = straight(3.0)
    local_x, local_y, length = local_path(path, 0, 0.0, 0.1, math.pi / 2)
    # the robot faces +y, 0.1 m to the left of the start: the path lies to its right
    assert local_y[5] == pytest.approx(-5 * PATH_SPACING)
    assert local_x[0] == pytest.approx(-0.1)
    assert np.hypot(local_x, local_y).max() <= LOCAL_EXTENT
    assert np.hypot(local_x[-1] + 0.1, local_y[-1]) > LOCAL_EXTENT - 2 * PATH_SPACING
    assert len(length) == len(local_x)


def test_the_carrot_is_where_the_path_leaves_the_lookahead_circle():
    local_x = np.array([0.0, 0.2, 0.4, 0.6])
    local_y = np.array([0.1, 0.1, 0.1, 0.1])
    x, y = carrot(local_x, local_y, 0.5)
    assert math.hypot(x, y) == pytest.approx(0.5)
    assert y == pytest.approx(0.1) and 0.4 < x < 0.6
    assert carrot(local_x, local_y, 2.0) == (0.6, 0.1)        # none as far: the last pose
    assert carrot(local_x + 1.0, local_y, 0.5) == (1.0, 0.1)   # the first outside already
    assert circle_crossing(0.0, 0.0, 2.0, 0.0, 1.0) == pytest.approx((1.0, 0.0))


def test_the_curvature_is_that_of_the_arc_through_the_carrot():
    assert curvature(1.0, 1.0) == pytest.approx(1.0)          # the quarter circle of R 1
    assert curvature(0.0, -0.5) == pytest.approx(-4.0)
    assert curvature(0.01, 0.01) == 0.0                        # on the robot: none


@pytest.mark.parametrize('speed, expected', [(0.0, 0.3), (0.4, 0.6), (-0.4, 0.6),
                                             (1.0, 0.9)])
def test_the_lookahead_scales_with_the_speed_within_its_bounds(speed, expected):
    assert RegulatedPurePursuit(CONFIG).lookahead(speed) == pytest.approx(expected)
    fixed = RegulatedPurePursuit(ControllerConfig(
        law=Law.RPP).with_parameters(use_velocity_scaled_lookahead_dist=False))
    assert fixed.lookahead(speed) == 0.6


def test_tight_curves_and_the_approach_slow_it_down_to_their_floors():
    c = CONFIG
    assert regulated_speed(c, 0.5, math.inf, 5.0) == 0.5          # R 2 m: not regulated
    assert regulated_speed(c, 1.0 / 0.6, math.inf, 5.0) == pytest.approx(0.5 * 0.6 / 0.9)
    assert regulated_speed(c, 10.0, math.inf, 5.0) == 0.25         # the floor
    assert regulated_speed(c, 0.0, 0.3, 0.3) == pytest.approx(0.25)
    assert regulated_speed(c, 0.0, 0.5, 0.12) == pytest.approx(0.5 * 0.12 / 0.6)
    assert regulated_speed(c, 0.0, 0.5, 0.01) == 0.05               # the approach floor
    off = ControllerConfig(law=Law.RPP).with_parameters(
        use_regulated_linear_velocity_scaling=False)
    assert regulated_speed(off, 10.0, math.inf, 5.0) == 0.5


def test_a_turn_on_the_spot_is_bounded_by_the_angular_acceleration_and_stops_at_the_angle():
    c = CONFIG
    assert rotate_to(1.0, 0.0, c, DT) == pytest.approx(3.2 * DT)     # from rest: accelerating
    assert rotate_to(-1.0, -1.8, c, DT) == pytest.approx(-1.8)       # at speed
    assert rotate_to(0.1, 1.8, c, DT) == pytest.approx(math.sqrt(2 * 3.2 * 0.1))


def step(law, pose, memory, preview, speed=0.0):
    return law.step(MeasuredState(pose, speed), at_rest(), memory, DT, preview)


def test_facing_away_from_the_path_it_turns_on_the_spot_first():
    preview, _ = straight()
    law = RegulatedPurePursuit(CONFIG)
    out = step(law, Pose2D(0.0, 0.0, math.pi), RppMemory(0.0), preview)
    assert out.command.v == 0.0 and abs(out.command.omega) == pytest.approx(3.2 * DT)
    ahead = step(law, Pose2D(0.0, 0.0, 0.1), RppMemory(0.0), preview)
    assert ahead.command.v > 0.0 and ahead.command.omega < 0.0     # back to the line


def test_at_the_goal_it_turns_to_the_goal_yaw_and_then_stops_for_good():
    preview, path = straight(1.0)
    law = RegulatedPurePursuit(CONFIG)
    memory = RppMemory(0.0, source=preview, path=path, index=len(path.x) - 3)
    turning = step(law, Pose2D(0.98, 0.0, 1.0), memory, preview)
    assert turning.command.v == 0.0 and turning.command.omega < 0.0
    assert turning.memory.at_goal and not turning.memory.done
    done = step(law, Pose2D(0.98, 0.0, 0.1), turning.memory._replace(omega=0.0), preview)
    assert done.command == (0.0, 0.0) and done.memory.done
    # kicked off afterwards: the goal was reached, it stays at rest
    after = step(law, Pose2D(0.5, 0.3, 2.0), done.memory, preview)
    assert after.command == (0.0, 0.0)


def test_a_new_preview_is_a_new_path_from_its_start():
    preview, path = straight(1.0)
    law = RegulatedPurePursuit(CONFIG)
    old = RppMemory(0.0, source=preview, path=path, index=len(path.x) - 1, at_goal=True,
                    done=True)
    other, _ = straight(2.0)
    out = step(law, Pose2D(0.0, 0.0, 0.0), old, other)
    assert out.memory.source is other and out.memory.path.length[-1] == pytest.approx(2.0)
    assert not out.memory.done and out.command.v > 0.0


@pytest.mark.parametrize('change, said', [
    ({'allow_reversing': True}, 'cannot both be true'),
    ({'min_lookahead_dist': 1.0}, 'must not exceed rpp.max_lookahead_dist'),
    ({'desired_linear_vel': 0.0}, "'rpp.desired_linear_vel' must be > 0"),
])
def test_settings_nav2_refuses_are_refused(change, said):
    with pytest.raises(ValueError, match=said):
        RppParameters(**change)


def test_reversing_drives_backwards_to_a_carrot_behind():
    preview, _ = straight()
    law = RegulatedPurePursuit(ControllerConfig(
        law=Law.RPP, max_linear_acceleration=50.0).with_parameters(
        allow_reversing=True, use_rotate_to_heading=False))
    out = step(law, Pose2D(0.0, 0.0, math.pi), RppMemory(0.0), preview)
    assert out.command.v < 0.0


def test_non_finite_state_and_no_time_step_are_refused():
    preview, _ = straight()
    law = RegulatedPurePursuit(CONFIG)
    with pytest.raises(ValueError):
        step(law, Pose2D(math.nan, 0.0, 0.0), RppMemory(0.0), preview)
    with pytest.raises(ValueError):
        law.step(MeasuredState(Pose2D(0.0, 0.0, 0.0), 0.0), at_rest(), RppMemory(0.0), 0.0,
                 preview)


def test_it_follows_the_circle_within_millimetres_but_not_on_time():
    # Nav2's 0.5 m/s on a reference that drives the circle at 0.31 m/s: ahead of the clock,
    # at the goal (where the reference is at 30 s) by 21 s, and waiting there
    result = simulate(load_scenario('circle_undisturbed').with_law(Law.RPP))
    log = result.log
    path = path_metrics(log.t, log.x, log.y, log.x_ref, log.y_ref)
    assert path.cross_track_rmse < 5e-3
    timed = np.hypot(log.x - log.x_ref, log.y - log.y_ref)
    assert timed.max() > 1.0
    assert path.completion_time < 22.0 and timed[-1] < 0.05


def test_on_a_path_it_reaches_the_goal_within_the_goal_tolerance_and_its_yaw():
    result = simulate(load_scenario('start_offset').with_law(Law.RPP))
    log, c = result.log, result.scenario.controller
    # at rest at the end, within the goal checker's 5 cm and 0.25 rad (measured: 48 mm,
    # 0.14 rad)
    assert math.hypot(log.x[-1] - log.x_ref[-1], log.y[-1] - log.y_ref[-1]) < \
        c.parameters.goal_tolerance
    assert abs(wrap_angle(log.theta[-1] - log.theta_ref[-1])) <= c.parameters.yaw_goal_tolerance
    assert log.v_cmd[-1] == log.omega_cmd[-1] == 0.0
    assert np.abs(log.v_cmd).max() <= c.max_linear_speed


def test_a_path_of_one_pose_is_a_goal_to_turn_to():
    law = RegulatedPurePursuit(CONFIG)
    preview = Preview(lambda t: ReferenceSample(t, 0.0 * t, 0.0 * t, *(0.0 * t,) * 6,
                                                rest_heading=1.0), 0.0, 5.0)
    path = path_of(preview)
    assert isinstance(path, RppPath)
    out = step(law, Pose2D(0.0, 0.0, 0.0), RppMemory(0.0), preview)
    assert out.command.v == 0.0 and out.command.omega > 0.0


# --- the pursuit's branches, to the value (the mutation tests' selection) -----------------

def polyline(points, goal_yaw=0.0):
    """Return the path through ``points`` resampled every PATH_SPACING, by hand."""
    xs, ys = np.array(points, dtype=float).T
    length = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(xs), np.diff(ys)))))
    at = np.append(np.arange(0.0, length[-1] - 1e-9, PATH_SPACING), length[-1])
    return RppPath(np.interp(at, length, xs), np.interp(at, length, ys), at, goal_yaw)


def twist(config, pose, path, memory=None, speed=0.0):
    """Return the law's twist, the robot's progress on the path at its nearest pose."""
    law = RegulatedPurePursuit(config)
    nearest = int(np.argmin(np.hypot(path.x - pose.x, path.y - pose.y)))
    memory = memory or RppMemory(speed, index=nearest)
    return law.twist(MeasuredState(pose, speed), path, memory, DT)


def replace_config(**change):
    return replace(CONFIG, **change)


REVERSING = ControllerConfig(law=Law.RPP).with_parameters(allow_reversing=True,
                                                          use_rotate_to_heading=False)


def test_reversing_takes_the_sense_of_the_carrot_and_the_desired_speed():
    _, path = straight(3.0)
    # facing -x, 2 cm beside the line: the carrot 0.3 m behind, backed to at 0.5 m/s
    v, omega, _, _, done = twist(REVERSING, Pose2D(1.0, 0.02, math.pi), path)
    assert v == -0.5 and not done
    kappa = curvature(-math.sqrt(0.3 ** 2 - 0.02 ** 2), 0.02)
    assert omega == pytest.approx(-0.5 * kappa, rel=1e-6)
    # facing +x the carrot is ahead, 0.3 m in front: forwards
    v, omega, _, _, _ = twist(REVERSING, Pose2D(1.0, 0.02, 0.0), path)
    assert v == 0.5 and omega == pytest.approx(0.5 * curvature(
        math.sqrt(0.3 ** 2 - 0.02 ** 2), -0.02), rel=1e-6)


def test_once_at_the_goal_it_keeps_turning_to_its_yaw_wherever_the_carrot_is():
    _, path = straight(3.0)
    memory = RppMemory(0.0, at_goal=True, index=40)
    v, omega, _, at_goal, done = twist(CONFIG, Pose2D(2.0, 0.0, 0.5), path, memory)
    assert (v, at_goal, done) == (0.0, True, False) and omega == pytest.approx(-3.2 * DT)


# 2.7 m along x, then 0.32 m up and on; the robot at 2.4 m, 0.62 m of path and 0.56 m
# (straight) from its end, with the carrot 0.3 m ahead on the line (no curvature)
ELL = polyline([(0.0, 0.0), (2.7, 0.0), (2.9, 0.25)])
CORNER = Pose2D(2.4, 0.0, 0.0)
LEFT = 0.3 + math.hypot(0.2, 0.25)


@pytest.mark.parametrize('approach, expected', [
    (LEFT - 0.02, 0.5),                               # 0.62 m of path left: not yet
    (LEFT + 0.02, 0.5 * math.hypot(0.5, 0.25) / (LEFT + 0.02)),   # by the distance left
])
def test_the_approach_is_gated_by_the_path_left_and_scaled_by_the_distance_to_its_end(
        approach, expected):
    config = ControllerConfig(law=Law.RPP).with_parameters(
        approach_velocity_scaling_dist=approach)
    v, omega, _, _, _ = twist(config, CORNER, ELL)
    assert v == pytest.approx(expected, rel=1e-12) and omega == 0.0


def test_on_a_path_cut_by_the_extent_there_is_no_approach_however_long_its_distance():
    _, path = straight(3.0)
    config = ControllerConfig(law=Law.RPP).with_parameters(approach_velocity_scaling_dist=2.0)
    assert twist(config, Pose2D(0.0, 0.0, 0.0), path)[0] == 0.5


@pytest.mark.parametrize('pose, done', [
    (Pose2D(3.0, 0.0, 0.0), True),        # on the last pose (a local path of one pose)
    (Pose2D(2.99, 0.0, 0.0), True),
    (Pose2D(3.0, 0.06, 0.0), False),      # 6 cm beside it
    (Pose2D(2.94, 0.0, 0.0), False),      # 6 cm before it
    (Pose2D(2.71, 0.0, 0.0), False),
])
def test_without_rotating_to_the_heading_the_goal_is_reached_within_the_tolerance(pose, done):
    _, path = straight(3.0)
    config = ControllerConfig(law=Law.RPP).with_parameters(use_rotate_to_heading=False)
    assert twist(config, pose, path)[4] is done


def test_refusals_say_what_they_refuse():
    preview, _ = straight()
    law = RegulatedPurePursuit(CONFIG)
    with pytest.raises(ValueError, match='^Regulated Pure Pursuit got a non-finite value in '
                                         'the state or memory$'):
        step(law, Pose2D(0.0, 0.0, 0.0), RppMemory(math.inf), preview)
    with pytest.raises(ValueError, match=r'^dt must be > 0 s, got -0\.1$'):
        law.step(MeasuredState(Pose2D(0.0, 0.0, 0.0), 0.0), at_rest(), RppMemory(0.0), -0.1,
                 preview)


def test_without_a_preview_the_reference_sample_is_the_path():
    law = RegulatedPurePursuit(CONFIG)
    ahead = ReferenceSample(0.0, 1.0, 0.0, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0)
    out = law.step(MeasuredState(Pose2D(0.0, 0.0, 0.0), 0.0), ahead, RppMemory(0.0), DT)
    assert out.command.v > 0.0 and out.memory.path.x[0] == pytest.approx(1.0)


def test_a_new_path_keeps_the_speed_and_yaw_rate_that_were_sent():
    preview, _ = straight()
    law = RegulatedPurePursuit(replace_config(max_linear_acceleration=1.0))
    # the last command 0.3 m/s: the speed may change by 1 m/s^2 x 0.05 s
    out = step(law, Pose2D(0.0, 0.0, 0.0), RppMemory(0.3, 0.0), preview, 0.3)
    assert out.command.v == pytest.approx(0.35)
    # turning on the spot at 1 rad/s: the yaw rate changes by 3.2 rad/s^2 x 0.05 s
    turning = step(law, Pose2D(0.0, 0.0, 2.0), RppMemory(0.0, 1.0), preview)
    assert turning.command.omega == pytest.approx(1.0 - 3.2 * DT)


def test_the_goal_reached_stays_reached_and_its_flags_with_it():
    preview, path = straight(1.0)
    law = RegulatedPurePursuit(CONFIG)
    memory = RppMemory(0.0, source=preview, path=path, index=len(path.x) - 1, at_goal=True,
                       done=True)
    out = step(law, Pose2D(0.2, 0.3, 2.0), memory, preview)
    assert out.command == (0.0, 0.0) and out.memory.done and out.memory.at_goal


def test_the_shared_limits_use_the_saturation_and_say_when_they_cut():
    preview, _ = straight()
    # a yaw rate beyond the limit: scaled with the speed (curvature) or clamped alone
    tight = {'max_angular_speed': 0.2}
    pose = Pose2D(0.0, 0.2, 0.0)
    kept = step(RegulatedPurePursuit(replace_config(saturation='curvature', **tight)), pose,
                RppMemory(0.5), preview, 0.5)
    alone = step(RegulatedPurePursuit(replace_config(**tight)), pose, RppMemory(0.5), preview,
                 0.5)
    assert abs(kept.command.omega) == abs(alone.command.omega) == pytest.approx(0.2)
    assert kept.command.v < alone.command.v == 0.5
    assert kept.memory.saturated is True and alone.memory.saturated is True
    free = step(RegulatedPurePursuit(CONFIG), Pose2D(0.0, 0.0, 0.0), RppMemory(0.5), preview,
                0.5)
    assert free.memory.saturated is False


def test_a_local_path_that_stays_within_the_extent_is_cut_by_its_length():
    # laps of a circle of 0.3 m about the robot: never 1.5 m away, so the cut is the
    # path length of the extent, the robot's distance and two spacings
    circle = Circle(radius=0.3, period=10.0)
    path = path_of(Preview(circle.sample, 0.0, 40.0))
    local_x, _, length = local_path(path, 0, 0.0, 0.0, 0.0)
    assert length[-1] == pytest.approx(LOCAL_EXTENT + 0.3 + 2 * PATH_SPACING,
                                       abs=PATH_SPACING)
    # the robot off the circle's centre, from a pose it is 0.58 m from: the cut moves on
    # by that distance (the nearest pose's, in x and y)
    index = 5
    nearest = math.hypot(path.x[index] + 0.2, path.y[index] + 0.2)
    assert nearest == pytest.approx(0.58, abs=0.01)
    _, _, off = local_path(path, index, -0.2, -0.2, 0.0)
    assert off[-1] - path.length[index] == pytest.approx(
        LOCAL_EXTENT + nearest + 2 * PATH_SPACING, abs=PATH_SPACING)
    # 2 m from the path, its nearest pose alone is the local path
    far_x, far_y, far_length = local_path(path, 0, 2.3, 0.0, 0.0)
    assert (len(far_x), len(far_length)) == (1, 1)


def test_the_crossing_of_a_slanted_segment_and_the_first_pose_beyond_already():
    x, y = circle_crossing(0.1, 0.2, 1.1, 1.2, 1.0)
    assert math.hypot(x, y) == pytest.approx(1.0) and y - x == pytest.approx(0.1)
    assert carrot(np.array([1.0, 1.2]), np.array([0.3, 0.4]), 0.5) == (1.0, 0.3)


@pytest.mark.parametrize('length', [3.0, 3.004, 2.52, 3.00001])
def test_every_length_is_resampled_every_5_cm_to_its_end(length):
    _, path = straight(length)
    steps = np.hypot(np.diff(path.x), np.diff(path.y))
    assert steps[:-1] == pytest.approx(PATH_SPACING, abs=1e-9)
    assert 1e-6 * PATH_SPACING < steps[-1] <= PATH_SPACING + 1e-9    # no pose twice
    assert path.x[-1] == pytest.approx(length, abs=1e-9)


def test_the_goal_yaw_is_the_heading_at_the_end_of_the_preview():
    circle = Circle(radius=1.0, period=20.0)
    path = path_of(Preview(circle.sample, 0.0, 7.0))
    assert path.goal_yaw == float(np.asarray(circle.sample(np.array([7.0])).heading)[0])
    assert path.goal_yaw != float(np.asarray(circle.sample(np.array([6.99])).heading)[0])
