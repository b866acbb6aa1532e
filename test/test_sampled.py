"""References from samples: splines through stamped poses, the time law, stops and reverse."""

from dataclasses import replace
import math

from diff_drive_tracking.boundary.scenario_file import load_scenario, read_path_file
from diff_drive_tracking.core.scenario import ScenarioError
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.core.trajectories import (Line, SampledReference, SampleError,
                                                   timed_reference, TimedPoint, Waypoints)
import numpy as np
import pytest

LIMITS = {'max_speed': 0.3, 'max_acceleration': 0.5, 'max_lateral_acceleration': 0.4,
          'max_angular_speed': 1.2}
SPIKE = 0.2      # [rad/s] largest omega change per control period that is no spike
L_SHAPE = [TimedPoint(None, 0.0, 0.0), TimedPoint(None, 1.0, 0.0),
           TimedPoint(None, 1.3, 0.1), TimedPoint(None, 1.4, 0.4), TimedPoint(None, 1.4, 1.2)]


@pytest.mark.parametrize('points, message', [
    ([TimedPoint(0.0, 0.0, 0.0)], 'at least 2 points, got 1'),
    ([TimedPoint(0.0, 0.0, 0.0), TimedPoint(0.0, 1.0, 0.0)],
     'stamps must increase: point 1 at 0 s repeats point 0'),
    ([TimedPoint(1.0, 0.0, 0.0), TimedPoint(0.5, 1.0, 0.0)],
     'stamps must increase: point 1 at 0.5 s goes back from point 0 at 1 s'),
    ([TimedPoint(0.0, 0.0, 0.0), TimedPoint(1.0, math.nan, 0.0)], 'point 1 holds a value'),
])
def test_samples_that_make_no_reference_give_a_clear_error(points, message):
    with pytest.raises(SampleError, match=message):
        SampledReference(points)


def test_spline_passes_through_its_points_with_consistent_derivatives():
    t = np.linspace(0.0, 4.0, 9)
    points = [TimedPoint(float(k), math.cos(k), math.sin(2 * k)) for k in t]
    ref = SampledReference(points)
    at_knots = ref.sample(t)
    np.testing.assert_allclose(at_knots.x, [p.x for p in points], atol=1e-12)
    np.testing.assert_allclose(at_knots.y, [p.y for p in points], atol=1e-12)
    # velocity and acceleration are the exact derivatives: central differences agree
    h, tm = 1e-5, 0.25 + 0.5 * np.arange(8)   # between the knots (the jerk jumps at them)
    plus, minus, mid = ref.sample(tm + h), ref.sample(tm - h), ref.sample(tm)
    np.testing.assert_allclose((plus.x - minus.x) / (2 * h), mid.vx, atol=1e-6)
    np.testing.assert_allclose((plus.vy - minus.vy) / (2 * h), mid.ay, atol=1e-5)


def test_one_time_gives_exactly_what_the_array_gives():
    # the scalar path (a controller following a Path, every cycle) skips the arrays: the
    # same values to the bit, at knots, on a dwell, at a cusp, before the start, past the end
    points = [TimedPoint(0.0, 0.0, 0.0), TimedPoint(1.0, 0.5, 0.0), TimedPoint(2.0, 1.0, 0.2),
              TimedPoint(3.0, 1.0, 0.2), TimedPoint(4.0, 0.6, 0.1), TimedPoint(5.0, 0.2, 0.5),
              TimedPoint(6.0, 0.3, 0.9)]
    turn = load_scenario('three_point_turn').trajectory
    for ref, (start, end) in ((SampledReference(points), (0.0, 6.0)), (turn, (0.0, 25.0))):
        times = np.concatenate([np.random.default_rng(3).uniform(start - 1, end + 1, 500),
                                np.arange(start - 1.0, end + 1.5, 0.5)])
        at_once = ref.sample(times)
        for k, t in enumerate(times):
            one = ref.sample(float(t))
            assert all(isinstance(value, float) for value in one)
            assert one == tuple(np.broadcast_to(f, times.shape)[k] for f in at_once), t


def test_a_repeated_place_is_a_dwell_at_rest():
    ref = SampledReference([TimedPoint(0.0, 0.0, 0.0), TimedPoint(2.0, 1.0, 0.0),
                            TimedPoint(5.0, 1.0, 0.0), TimedPoint(7.0, 2.0, 0.0)])
    during = ref.sample(np.linspace(2.0, 5.0, 7))
    np.testing.assert_allclose(during.x, 1.0, atol=1e-12)
    np.testing.assert_allclose(during.speed, 0.0, atol=1e-12)
    assert float(ref.sample(6.0).speed) > 0.0


def test_the_time_law_keeps_every_limit_and_ends_at_rest():
    ref = timed_reference(L_SHAPE, start_speed=0.0, **LIMITS)
    t = np.linspace(ref.start, ref.end, 4000)
    s = ref.sample(t)
    speed = np.abs(s.speed)
    assert speed.max() <= LIMITS['max_speed'] * 1.02
    assert np.abs(s.acceleration).max() <= LIMITS['max_acceleration'] * 1.15
    assert (speed ** 2 * np.abs(s.angular_rate) / np.maximum(speed, 1e-9)).max() <= \
        LIMITS['max_lateral_acceleration'] * 1.15
    assert np.abs(s.angular_rate).max() <= LIMITS['max_angular_speed'] * 1.15
    assert float(s.speed[0]) == pytest.approx(0.0, abs=1e-9)
    assert float(s.speed[-1]) == pytest.approx(0.0, abs=1e-9)
    assert (float(s.x[-1]), float(s.y[-1])) == pytest.approx((1.4, 1.2), abs=1e-9)
    # it drives: an average speed of at least a third of the limit on this short L
    assert ref.duration < 3.0 * 2.7 / LIMITS['max_speed']


def test_the_time_law_starts_from_the_robots_speed():
    ref = timed_reference(L_SHAPE, start_speed=0.2, **LIMITS)
    assert float(ref.sample(ref.start).speed) == pytest.approx(0.2, rel=1e-6)


def test_a_yaw_facing_away_from_travel_is_driven_in_reverse():
    # out along +x facing +x, then back along -x still facing +x
    ref = timed_reference([TimedPoint(None, 0.0, 0.0, 0.0), TimedPoint(None, 1.0, 0.0, 0.0),
                           TimedPoint(None, 0.2, 0.0, 0.0)], **LIMITS)
    t = np.linspace(ref.start, ref.end, 500)
    s = ref.sample(t)
    assert s.speed.max() > 0.25 and s.speed.min() < -0.25
    moving = np.abs(s.speed) > 0.01
    np.testing.assert_allclose(np.cos(s.heading[moving]), 1.0, atol=1e-6)


@pytest.mark.parametrize('profile', ['trapezoid', 'stop', 'reverse'])
def test_line_profiles_start_and_end_at_rest(profile):
    line = Line(speed=0.3, length=2.0, profile=profile, max_acceleration=0.5, dwell=2.0)
    ref = line._profile
    s = line.sample(np.linspace(ref.start, ref.end, 2000))
    assert abs(float(s.speed[0])) < 1e-9 and abs(float(s.speed[-1])) < 1e-9
    assert np.abs(s.speed).max() == pytest.approx(0.3, rel=0.02)
    end_x = 0.0 if profile == 'reverse' else 2.0
    assert float(s.x[-1]) == pytest.approx(end_x, abs=1e-9)
    if profile == 'stop':
        stops = np.abs(s.speed) < 1e-9
        assert np.count_nonzero(stops) * ref.duration / 2000 > 1.5


def omega_spike(result) -> float:
    return float(np.abs(np.diff(result.log.omega_cmd)).max())


@pytest.mark.parametrize('speed', [0.1, 0.3, 0.5])
def test_ff_fb_tracks_a_line_through_stop_and_reverse_without_an_omega_spike(speed):
    scenario = load_scenario('line_reverse')
    trajectory = replace(scenario.trajectory, speed=speed)
    result = simulate(replace(scenario, trajectory=trajectory))
    assert result.metrics.rmse_position < 0.005
    assert np.abs(result.log.omega_cmd).max() <= scenario.controller.max_angular_speed
    assert omega_spike(result) < SPIKE


@pytest.mark.parametrize('dead_time', [0.004, 0.02])
def test_a_prediction_across_the_reversal_keeps_the_reference_heading(dead_time):
    """
    The state predicted past the cusp meets a reference shifted past it: the same sense.

    A reference moved across its cusp along its Taylor expansion used to keep its sense of
    travel while its velocity turned back: its heading swung by pi, and the law turned at
    its yaw-rate limit for a period (2.1 rad/s measured with 4 ms of dead time).
    """
    scenario = load_scenario('line_reverse')
    scenario = replace(scenario, trajectory=replace(scenario.trajectory, speed=0.5))
    result = simulate(scenario.with_settings(actuator_identification=False,
                                             actuator_dead_time=dead_time))
    assert omega_spike(result) < SPIKE


def test_a_sample_shifted_across_its_cusp_turns_its_sense_and_keeps_its_heading():
    line = load_scenario('line_reverse').trajectory
    t = np.arange(0.0, 20.0, 0.001)
    speed = np.asarray(line.sample(t).speed)
    cusp = float(t[np.nonzero((speed[:-1] > 0.0) & (speed[1:] <= 0.0))[0][0] + 1])
    before = line.sample(cusp - 0.01)
    after = before.shifted(0.02)
    assert float(before.speed) > 0.0 > float(after.speed)
    assert float(after.heading) == pytest.approx(float(before.heading), abs=1e-6)
    assert float(after.speed) == pytest.approx(float(line.sample(cusp + 0.01).speed), abs=1e-4)


def test_stop_and_go_is_tracked_through_the_dwell():
    scenario = load_scenario('line_reverse')
    trajectory = replace(scenario.trajectory, profile='stop')
    result = simulate(replace(scenario, trajectory=trajectory))
    assert result.metrics.rmse_position < 0.005
    assert omega_spike(result) < SPIKE


@pytest.mark.parametrize('dx, dy, dtheta', [(0.0, 0.0, 0.0), (0.05, 0.0, 0.0),
                                            (0.0, 0.05, 0.0), (-0.05, 0.03, 0.0),
                                            (0.0, 0.0, 0.3), (0.0, 0.0, -0.3),
                                            (0.03, -0.03, 0.2)])
def test_from_rest_with_an_offset_the_robot_converges_onto_the_line(dx, dy, dtheta):
    scenario = load_scenario('line_reverse')
    pose = scenario.initial_pose()
    initial = replace(scenario.initial, x=pose.x + dx, y=pose.y + dy, theta=pose.theta + dtheta,
                      speed=0.0)
    result = simulate(replace(scenario, initial=initial))
    log = result.log
    late = log.t > 5.0
    error = np.hypot(log.x - log.x_ref, log.y - log.y_ref)
    assert error[late].max() < 0.01
    assert np.abs(log.omega_cmd).max() <= scenario.controller.max_angular_speed


def test_a_three_point_turn_is_tracked_through_both_cusps():
    result = simulate(load_scenario('three_point_turn'))
    assert result.metrics.rmse_x < 0.01 and result.metrics.rmse_y < 0.01
    assert result.metrics.rmse_heading < 0.1     # it reverses, it does not turn round
    assert omega_spike(result) < 0.5


def test_waypoints_with_stamps_are_followed_by_their_stamps():
    w = Waypoints((TimedPoint(0.0, 0.0, 0.0), TimedPoint(4.0, 1.0, 0.0),
                   TimedPoint(8.0, 1.0, 1.0)))
    assert w.duration == 8.0
    assert (float(w.sample(4.0).x), float(w.sample(4.0).y)) == pytest.approx((1.0, 0.0))


def test_a_path_file_without_t_is_untimed_and_one_with_t_is_followed(tmp_path):
    untimed = tmp_path / 'l.csv'
    untimed.write_text('x,y\n0,0\n1,0\n1.3,0.1\n1.4,0.4\n1.4,1.2\n')
    timed = tmp_path / 't.csv'
    timed.write_text('# a comment\nt,x,y,yaw\n0,0,0,0\n5,1,0,0\n10,1,1,1.57\n')
    assert read_path_file(untimed)[1] == {'x': 1.0, 'y': 0.0}
    assert read_path_file(timed)[2] == {'t': 10.0, 'x': 1.0, 'y': 1.0, 'yaw': 1.57}
    scenario = tmp_path / 's.yaml'
    scenario.write_text('name: s\ntrajectory: {type: path_file, file: l.csv}\n'
                        'duration: 20.0\ncontrol_rate: 50.0\n')
    reference = load_scenario(scenario).trajectory
    assert isinstance(reference, Waypoints) and reference.duration > 5.0


@pytest.mark.parametrize('text, message', [
    ('x,y\n0,0\n1,a\n', 'line 3: not a number in 1,a'),
    ('x,z\n0,0\n', 'line 1: the header must name x, y'),
    ('x,y\n0,0,1\n', 'line 2: 3 values for 2 columns'),
    ('', 'is empty'),
])
def test_a_bad_path_file_names_the_line(tmp_path, text, message):
    (tmp_path / 'p.csv').write_text(text)
    scenario = tmp_path / 's.yaml'
    scenario.write_text('name: s\ntrajectory: {type: path_file, file: p.csv}\n'
                        'duration: 20.0\ncontrol_rate: 50.0\n')
    with pytest.raises(ScenarioError, match=f"scenario 's.yaml': trajectory.file 'p.csv': "
                                            f'.*{message}'):
        load_scenario(scenario)


def test_waypoints_timed_on_some_points_only_are_refused(tmp_path):
    scenario = tmp_path / 'w.yaml'
    scenario.write_text('name: w\ntrajectory:\n  type: waypoints\n  points:\n'
                        '    - {x: 0, y: 0, t: 0}\n    - {x: 1, y: 0}\n'
                        'duration: 20.0\ncontrol_rate: 50.0\n')
    with pytest.raises(ScenarioError, match=r'trajectory.points\[1\].t must be given on every '
                                            'point or on none'):
        load_scenario(scenario)


def test_a_plan_with_every_orientation_left_at_identity_is_driven_forward_without_a_hook():
    # a planner that fills no orientation (yaw 0 everywhere) on an L turning left
    points = [TimedPoint(None, p.x, p.y, 0.0) for p in L_SHAPE]
    ref = timed_reference(points, **LIMITS)
    s = ref.sample(np.linspace(ref.start, ref.end, 2000))
    assert s.speed.min() > -1e-9           # never in reverse
    # the last stretch runs straight up to the end, as the points do
    near_end = s.y > 0.6
    np.testing.assert_allclose(s.x[near_end], 1.4, atol=0.02)
