"""
Unit tests of the references from samples (core/trajectories/sampled.py).

The time law is held to the definition of a time-optimal profile: the speeds that its
stamps imply are, at every sample, the least of the sample's own limit and what its two
neighbours allow within the tangential acceleration. The splines are held to the boundary
conditions they are built with, the sense of each stretch to the votes of its yaws, and
every refusal to its message.
"""

import math
import warnings

from diff_drive_tracking.core.trajectories import (SampledReference, SampleError,
                                                   timed_reference, TimedPoint, Waypoints)
from diff_drive_tracking.core.trajectories.sampled import _resample, time_law
import numpy as np
import pytest
from scipy.interpolate import CubicSpline

LIMITS = {'max_speed': 0.3, 'max_acceleration': 0.5, 'max_lateral_acceleration': 0.4,
          'max_angular_speed': 1.2}
SPACING = 0.02      # [m] the time law's default


def untimed(*xy_yaw):
    """Return untimed points from (x, y) or (x, y, yaw) tuples."""
    return [TimedPoint(None, *p) for p in xy_yaw]


def arc(radius, start, end, count, yaw_at_ends=False):
    """Return untimed points on a counter-clockwise arc about the origin [rad]."""
    angles = np.linspace(start, end, count)
    points = []
    for k, a in enumerate(angles):
        yaw = a + math.pi / 2 if yaw_at_ends and k in (0, count - 1) else None
        points.append(TimedPoint(None, radius * math.cos(a), radius * math.sin(a), yaw))
    return points


# --- the points ------------------------------------------------------------------------


@pytest.mark.parametrize('point, message', [
    (TimedPoint(math.nan, 1.0, 0.0), r'point 1 holds a value that is not finite: \(nan, 1.0'),
    (TimedPoint(1.0, 1.0, 0.0, math.inf), r'point 1 holds a value that is not finite: '
                                          r'\(1.0, 1.0, 0.0, inf\)'),
    (TimedPoint(1.0, 0.0, -2e6), r'point 1 lies beyond 1e\+06 m: \(0, -2e\+06\)'),
])
def test_a_bad_point_is_named_with_what_is_wrong(point, message):
    with pytest.raises(SampleError, match=message):
        SampledReference([TimedPoint(0.0, 0.0, 0.0), point])


def test_the_duration_runs_from_the_first_stamp_to_the_last():
    ref = SampledReference([TimedPoint(2.0, 0.0, 0.0), TimedPoint(5.5, 1.0, 0.0)])
    assert (ref.start, ref.end, ref.duration) == (2.0, 5.5, 3.5)


# --- pieces: dwells, cusps and the splines' ends ---------------------------------------


def test_a_dwell_away_from_the_origin_stands_still_and_only_the_first_piece_leaves_moving():
    points = [TimedPoint(0.0, 0.0, 1.0), TimedPoint(1.0, 0.5, 1.0), TimedPoint(2.0, 1.0, 1.0),
              TimedPoint(3.0, 1.0, 1.0), TimedPoint(4.0, 1.5, 1.0), TimedPoint(5.0, 2.0, 1.0)]
    ref = SampledReference(points, start_velocity=(0.4, 0.0))
    assert float(ref.sample(0.0).vx) == pytest.approx(0.4, abs=1e-12)
    during = ref.sample(np.linspace(2.0, 3.0, 11))
    np.testing.assert_array_equal(during.x, 1.0)
    np.testing.assert_array_equal(during.vx, 0.0)
    after = ref.sample(3.0)        # the piece after the dwell leaves from rest
    assert (float(after.vx), float(after.vy)) == (0.0, 0.0)


def test_a_right_angle_is_a_corner_not_a_cusp():
    ref = SampledReference([TimedPoint(0.0, 0.0, 0.0), TimedPoint(1.0, 1.0, 0.0),
                            TimedPoint(2.0, 1.0, 1.0)])
    assert float(ref.sample(1.0).speed) > 0.5


def test_a_point_on_the_coordinate_limit_is_accepted():
    SampledReference([TimedPoint(0.0, 0.0, 0.0), TimedPoint(1.0, 1e6, -1e6)])


def test_a_cusp_at_the_last_but_one_point_stops_there():
    ref = SampledReference([TimedPoint(0.0, 0.0, 0.0), TimedPoint(1.0, 1.0, 0.0),
                            TimedPoint(2.0, 0.5, 0.0)])
    at_cusp = ref.sample(1.0)
    assert abs(float(at_cusp.vx)) < 1e-12 and float(at_cusp.x) == pytest.approx(1.0)
    assert float(ref.sample(0.5).vx) > 0.5 and float(ref.sample(1.5).vx) < -0.3


@pytest.mark.parametrize('count', [3, 4, 5])
def test_without_a_start_velocity_a_short_run_starts_at_rest_and_a_long_one_as_it_bends(count):
    # at most 3 points: at rest at the first; more: the spline's own (not-a-knot) start
    t = np.arange(count, dtype=float)
    xy = np.column_stack([t, 0.3 * t ** 2])
    ref = SampledReference([TimedPoint(float(a), float(x), float(y)) for a, (x, y)
                            in zip(t, xy)])
    start = 'not-a-knot' if count > 3 else (1, np.zeros(2))
    expected = CubicSpline(t, xy, bc_type=(start, (1, np.zeros(2))))(0.0, 1)
    first = ref.sample(0.0)
    assert (float(first.vx), float(first.vy)) == (expected[0], expected[1])
    assert (float(first.vx) == 0.0) == (count == 3)


def test_the_array_form_finds_times_that_lie_only_in_later_pieces_and_clips_at_the_ends():
    points = [TimedPoint(0.0, 0.3, 0.1), TimedPoint(1.0, 0.5, 0.2), TimedPoint(2.0, 1.0, 0.2),
              TimedPoint(3.0, 1.0, 0.2), TimedPoint(4.0, 1.2, 0.7), TimedPoint(5.0, 1.1, 1.2)]
    ref = SampledReference(points)
    times = np.array([4.5])
    assert float(ref.sample(times).x[0]) == float(ref.sample(4.5).x)
    outside = ref.sample(np.array([-1.0, 9.0]))
    np.testing.assert_array_equal(outside.x, [0.3, 1.1])
    np.testing.assert_array_equal(outside.y, [0.1, 1.2])
    np.testing.assert_array_equal(outside.vx, [0.0, 0.0])


# --- which way the robot faces -----------------------------------------------------------


def direction_on_a_line(yaws, sense=1.0):
    """Return the direction of a timed line along sense * x with a yaw (or None) per point."""
    points = [TimedPoint(float(k), sense * k, 0.0, yaw) for k, yaw in enumerate(yaws)]
    ref = SampledReference(points)
    return float(ref.sample(0.5 * (len(yaws) - 1)).direction)


P, Q = math.pi, math.pi / 2      # facing away from +x, and across it (no say)


@pytest.mark.parametrize('yaws, direction', [
    ((P, P), -1.0),                  # one interval facing away: reverse
    ((P, None, 0.0), 1.0),           # one vote each way: a tie drives forward
    ((P, P, None, 0.0), -1.0),       # two against one
    ((P, None, Q), -1.0),            # reverse, and one with no say
    ((0.0, 0.0, None, P), 1.0),      # forward two to one
    ((None, None, None), 1.0),       # no yaw: forward
])
def test_each_knot_interval_votes_with_its_yaws_and_the_majority_decides(yaws, direction):
    assert direction_on_a_line(yaws) == direction


def test_a_path_without_yaws_is_driven_forward_whichever_way_it_goes():
    assert direction_on_a_line((None, None, None), sense=-1.0) == 1.0
    ref = timed_reference(untimed((0.0, 0.0), (-1.0, 0.0), (-2.0, 0.1)), **LIMITS)
    s = ref.sample(np.linspace(ref.start, ref.end, 200))
    assert s.speed.min() > -1e-12 and float(s.direction[100]) == 1.0


@pytest.mark.parametrize('yaw_on', [0, 2])
def test_a_yaw_votes_against_the_travel_at_the_middle_of_its_own_interval(yaw_on):
    # a bending run of three points, one yaw 125 degrees from the travel at the middle of
    # its interval: reverse; the travel elsewhere is more than 5 degrees round, where the
    # same yaw would have no say
    xy = [(0.0, 0.0), (1.0, 0.0), (1.5, 0.8)]
    bare = SampledReference([TimedPoint(float(k), x, y) for k, (x, y) in enumerate(xy)])
    middle = 0.5 if yaw_on == 0 else 1.5
    other = 1.5 if yaw_on == 0 else 0.5
    travel = {t: math.atan2(float(bare.sample(t).vy), float(bare.sample(t).vx))
              for t in (middle, other)}
    turn = math.radians(125.0) * (1.0 if yaw_on == 0 else -1.0)
    yaw = travel[middle] + turn
    assert math.cos(yaw - travel[other]) > -0.5        # no say at the other interval
    yaws = [None, None, None]
    yaws[yaw_on] = yaw
    ref = SampledReference([TimedPoint(float(k), x, y, a) for k, ((x, y), a)
                            in enumerate(zip(xy, yaws))])
    assert float(ref.sample(1.0).direction) == -1.0


# --- the heading to stand at -------------------------------------------------------------


def test_standing_still_faces_along_each_intervals_chord_and_after_a_dwell_the_next():
    points = [TimedPoint(0.0, 0.0, 0.0), TimedPoint(1.0, 1.0, 0.0), TimedPoint(2.0, 1.0, 0.0),
              TimedPoint(3.0, 1.0, 1.0), TimedPoint(4.0, 0.0, 2.0), TimedPoint(5.0, 0.0, 2.5)]
    ref = SampledReference(points)
    chords = {0.5: 0.0, 1.5: 0.0, 2.5: math.pi / 2, 3.5: math.atan2(1.0, -1.0),
              4.5: math.pi / 2, 6.0: math.pi / 2}
    for t, heading in chords.items():
        assert float(ref.sample(t).rest_heading) == pytest.approx(heading, abs=1e-12), t
    reverse = SampledReference([TimedPoint(0.0, 0.0, 0.0, P), TimedPoint(1.0, 1.0, 0.0, P)])
    assert abs(float(reverse.sample(0.5).rest_heading)) == pytest.approx(math.pi, abs=1e-12)


@pytest.mark.parametrize('yaws, heading', [((0.7, 0.9), 0.7), ((None, 0.9), 0.9),
                                           ((None, None), 0.0)])
def test_a_reference_that_never_moves_faces_its_first_yaw(yaws, heading):
    ref = SampledReference([TimedPoint(0.0, 1.0, 1.0, yaws[0]),
                            TimedPoint(1.0, 1.0, 1.0, yaws[1])])
    assert float(ref.sample(0.5).rest_heading) == heading
    assert float(ref.sample(np.array([0.5, 2.0])).rest_heading[1]) == heading


# --- the time law ----------------------------------------------------------------------


def implied_speeds(timed):
    """
    Return the speeds at the samples that the stamps imply, and the steps between them.

    Each interval's mean speed is its step over its time, (v[i] + v[i + 1]) / 2 for a
    constant acceleration; back from rest at the last sample, that gives every v[i].
    """
    xs = np.array([p.x for p in timed])
    ys = np.array([p.y for p in timed])
    ds = np.hypot(np.diff(xs), np.diff(ys))
    mean = ds / np.diff([p.t for p in timed])
    v = np.zeros(xs.size)
    for i in reversed(range(mean.size)):
        v[i] = 2.0 * mean[i] - v[i + 1]
    return v, ds


def speed_limits(points, max_speed, max_lateral_acceleration, max_angular_speed):
    """Return the samples of one forward stretch and each sample's speed limit."""
    xs, ys, kappa = _resample(points, SPACING, False)
    bend = np.abs(kappa)
    with np.errstate(divide='ignore'):
        limit = np.minimum(max_speed, np.minimum(np.sqrt(max_lateral_acceleration / bend),
                                                 max_angular_speed / bend))
    return xs, ys, np.where(bend > 1e-12, limit, max_speed)


L_SHAPE = untimed((0.0, 0.0), (1.0, 0.0), (1.3, 0.1), (1.4, 0.4), (1.4, 1.2))


GENTLE = dict(LIMITS, max_speed=1.0, max_lateral_acceleration=0.1)


@pytest.mark.parametrize('points, start_speed, limits', [
    (L_SHAPE, 0.3, LIMITS),
    (L_SHAPE, 0.0, LIMITS),
    (untimed((0.0, 0.0), (0.3, 0.0), (0.45, 0.15, math.pi / 2)), 0.3, LIMITS),  # a tight end
    (untimed((0.0, 0.0), (0.05, 0.0)), 0.3, LIMITS),   # too short to keep its start speed
    (arc(0.2, -math.pi / 2, math.pi / 2, 7), 0.3, LIMITS),  # from straight into a bend
    (untimed((0.0, 0.0), (0.05, 0.0), (0.05, 0.05)), 0.3, LIMITS),  # a corner at once
    (arc(2.0, 0.0, math.pi / 2, 9), 0.0, GENTLE),           # a gentle bend, softly limited
])
def test_the_time_law_is_the_fastest_profile_within_its_limits(points, start_speed, limits):
    timed = time_law(points, start_speed=start_speed, **limits)
    xs, ys, limit = speed_limits(points, limits['max_speed'],
                                 limits['max_lateral_acceleration'],
                                 limits['max_angular_speed'])
    np.testing.assert_array_equal([p.x for p in timed], xs)
    np.testing.assert_array_equal([p.y for p in timed], ys)
    a = limits['max_acceleration']
    v, ds = implied_speeds(timed)
    bound = limit.copy()
    bound[0] = min(bound[0], start_speed)
    bound[1:] = np.minimum(bound[1:], np.sqrt(v[:-1] ** 2 + 2.0 * a * ds))   # accelerating
    bound[:-1] = np.minimum(bound[:-1], np.sqrt(v[1:] ** 2 + 2.0 * a * ds))  # braking
    bound[-1] = 0.0
    np.testing.assert_allclose(v, bound, rtol=0.0, atol=1e-9)
    if limits is GENTLE:      # mid-bend the speed is sqrt(a_lat R), not max_speed
        assert v[v.size // 2] == pytest.approx(math.sqrt(0.1 * 2.0), rel=0.01)


def test_a_stretch_after_a_cusp_leaves_from_rest_whatever_the_robots_speed():
    timed = time_law(untimed((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.2, 0.0, 0.0)),
                     start_speed=0.3, **LIMITS)
    cusp = int(np.argmax([p.x for p in timed]))
    ds = timed[cusp].x - timed[cusp + 1].x
    dt = timed[cusp + 1].t - timed[cusp].t
    assert dt == pytest.approx(math.sqrt(2.0 * ds / LIMITS['max_acceleration']), rel=1e-9)
    assert [p.yaw for p in timed] == [0.0] * len(timed)    # facing +x both ways


def test_a_path_shorter_than_the_spacing_is_its_two_ends_rest_to_rest():
    timed = time_law(untimed((0.0, 0.0), (0.01, 0.0)), **LIMITS)
    assert len(timed) == 2 and (timed[0].t, timed[0].x) == (0.0, 0.0)
    assert timed[1].x == pytest.approx(0.01, abs=1e-15)
    assert timed[1].t == pytest.approx(2.0 * math.sqrt(0.01 / LIMITS['max_acceleration']),
                                       rel=1e-12)


def test_the_time_law_starts_at_zero_at_rest_and_drops_repeated_places():
    timed = time_law(untimed((0.0, 0.0), (1.0, 2.0), (1.0, 2.0), (2.0, 3.0)), **LIMITS)
    assert timed[0].t == 0.0
    steps = np.hypot(np.diff([p.x for p in timed]), np.diff([p.y for p in timed]))
    assert steps.min() > 0.5 * SPACING
    ref = timed_reference(L_SHAPE, **LIMITS)
    assert ref.start == 0.0 and float(ref.sample(0.0).speed) == 0.0


def menger_curvature(xs, ys):
    """Return the curvature of the circle through each three consecutive samples."""
    a = np.hypot(xs[1:-1] - xs[:-2], ys[1:-1] - ys[:-2])
    b = np.hypot(xs[2:] - xs[1:-1], ys[2:] - ys[1:-1])
    c = np.hypot(xs[2:] - xs[:-2], ys[2:] - ys[:-2])
    cross = (xs[1:-1] - xs[:-2]) * (ys[2:] - ys[:-2]) - (ys[1:-1] - ys[:-2]) * (xs[2:] - xs[:-2])
    return 2.0 * cross / (a * b * c)


@pytest.mark.parametrize('points, tolerance', [
    # measured: 0.032 1/m off where the curvature reaches 4.2 1/m; 0.0006 on the half circle
    (untimed((0.0, 0.0), (1.0, 0.0), (1.0, 1.0)), 0.064),
    (untimed((2.0, 0.0), (0.0, 2.0), (-2.0, 0.0)), 0.0012),
])
def test_the_curvature_is_that_of_the_resampled_curve_itself(points, tolerance):
    # the spline is parametrized by chord, not arc length: its speed is 0.7 to 1.3 here,
    # and the curvature must divide it out
    xs, ys, kappa = _resample(points, SPACING, False)
    np.testing.assert_allclose(kappa[1:-1], menger_curvature(xs, ys), rtol=0.0,
                               atol=tolerance)


def test_the_time_law_raises_no_numpy_warning_on_straight_stretches():
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        time_law(untimed((0.0, 0.0), (1.0, 0.0), (2.0, 0.0)), **LIMITS)


def test_each_timed_point_faces_along_the_path():
    # an arc of radius 1 whose ends follow its tangent: the interior yaws are the tangent,
    # the two ends within half a spacing's turn
    points = arc(1.0, math.radians(20.0), math.radians(160.0), 15, yaw_at_ends=True)
    timed = time_law(points, **LIMITS)
    tangent = np.array([math.atan2(p.y, p.x) + math.pi / 2 for p in timed])
    error = np.abs(np.remainder(np.array([p.yaw for p in timed]) - tangent + math.pi,
                                2 * math.pi) - math.pi)
    assert error[1:-1].max() < 1e-4
    assert error[[0, -1]].max() < 0.6 * SPACING


def test_a_yaw_at_an_end_bends_the_path_to_leave_or_arrive_along_it():
    arrive = time_law(untimed((0.0, 1.0), (1.0, 1.0), (2.0, 1.5, 0.0)), **LIMITS)
    leave = time_law(untimed((0.0, 1.0, 0.5), (1.0, 1.0), (2.0, 1.5)), **LIMITS)
    assert abs(arrive[-1].yaw) < 0.05 and abs(leave[0].yaw - 0.5) < 0.05
    free = time_law(untimed((0.0, 1.0), (1.0, 1.0), (2.0, 1.5)), **LIMITS)
    assert free[-1].yaw > 0.3 and abs(free[0].yaw) < 0.2


def test_poses_going_west_without_yaws_face_west():
    timed = time_law(untimed((0.0, 0.0), (-1.0, 0.0)), **LIMITS)
    assert all(abs(p.yaw) == pytest.approx(math.pi) for p in timed)


@pytest.mark.parametrize('name', ['max_speed', 'max_acceleration', 'max_lateral_acceleration',
                                  'max_angular_speed', 'spacing'])
@pytest.mark.parametrize('value', [0.0, -1.0, math.inf, math.nan])
def test_a_bad_limit_of_the_time_law_is_named(name, value):
    limits = dict(LIMITS, **{name: value})
    with pytest.raises(SampleError, match=f'^{name} must be a finite number > 0, got '
                                          f'{value!r}$'):
        time_law(L_SHAPE, **limits)


@pytest.mark.parametrize('points, message', [
    (untimed((1.0, 1.0), (1.0, 1.0)),
     '^the poses do not go anywhere: every point is at the same place$'),
    (untimed((-5030.0, 0.0), (5030.0, 0.0)), r'^the path is 10.1 km long; a time law samples '
                                             r'it every 0.02 m, so at most 10 km$'),
    (untimed((0.0, -5100.0), (0.0, 5100.0)), '^the path is 10.2 km long'),
    (untimed((0.0, 0.0), (6000.0, 0.0), (0.0, 0.0)), '^the path is 12 km long'),
    (untimed((0.0, 0.0), (1.0, math.nan)), r'^point 1 holds a value that is not finite'),
    (untimed((0.0, 0.0), (1.0, 0.0, math.nan)), r'^point 1 holds a value that is not finite'),
])
def test_poses_that_make_no_time_law_are_refused_with_the_reason(points, message):
    with pytest.raises(SampleError, match=message):
        time_law(points, **LIMITS)


# --- waypoints -------------------------------------------------------------------------


@pytest.mark.parametrize('name, value, message', [
    ('max_speed', 0.0, 'max_speed must be > 0 m/s, got 0.0'),
    ('max_acceleration', -1.0, r'max_acceleration must be > 0 m/s\^2, got -1.0'),
    ('max_lateral_acceleration', math.inf, r'max_lateral_acceleration must be > 0 m/s\^2, '
                                           r'got inf'),
    ('max_angular_speed', math.nan, 'max_angular_speed must be > 0 rad/s, got nan'),
    ('start_speed', -0.1, 'start_speed must be >= 0 m/s, got -0.1'),
])
def test_a_bad_limit_of_waypoints_is_named_with_its_unit(name, value, message):
    with pytest.raises(ValueError, match=f'^{message}$'):
        Waypoints(tuple(L_SHAPE), **{name: value})


def test_waypoints_hold_their_points_and_leave_at_the_start_speed():
    w = Waypoints(((None, 0.0, 0.0), (None, 1.0, 0.0)), start_speed=0.2)
    assert w.points == (TimedPoint(None, 0.0, 0.0), TimedPoint(None, 1.0, 0.0))
    assert float(w.sample(0.0).speed) == pytest.approx(0.2, rel=1e-12)
    assert float(Waypoints(tuple(L_SHAPE)).sample(0.0).speed) == 0.0


def test_waypoints_that_make_no_reference_say_so():
    with pytest.raises(ValueError, match='^points a reference needs at least 2 points, got 1$'):
        Waypoints((TimedPoint(None, 0.0, 0.0),))
