"""Path metrics (core/path_metrics.py): the distance to the path, the lag, the completion."""

import math

from diff_drive_tracking.core.path_metrics import ARRIVED, path_metrics
from diff_drive_tracking.core.trajectories import Circle
import numpy as np
import pytest

DT = 0.02


def circle(duration, late=0.0):
    """Return t, the robot (on the circle, ``late`` seconds behind) and the reference."""
    t = np.arange(0.0, duration + DT / 2, DT)
    ref = Circle().sample(t)
    robot = Circle().sample(np.maximum(t - late, 0.0))
    return t, robot.x, robot.y, ref.x, ref.y


def test_on_the_path_but_late_is_no_path_error_and_the_lag_is_the_delay():
    m = path_metrics(*circle(12.0, late=1.0))
    assert m.cross_track_max < 1e-12
    assert m.lag_end == pytest.approx(1.0, abs=1e-9)
    assert m.completion_time is None          # a second behind, 0.31 m from the end


def test_ahead_of_the_clock_is_no_path_error_and_no_lag():
    # a law that keeps its own speed: the robot 1.5 times as fast as the reference on its
    # circle (0.31 m/s), at the end of the path at 8 s, waiting there for it (the window
    # follows the robot, not the clock)
    t = np.arange(0.0, 12.0 + DT / 2, DT)
    ref = Circle().sample(t)
    robot = Circle().sample(np.minimum(1.5 * t, 12.0))
    m = path_metrics(t, robot.x, robot.y, ref.x, ref.y)
    # between the polyline's vertices now: off it by the chord's sagitta, l^2 / 8 R = 5 um
    assert m.cross_track_max < 1e-5
    assert m.lag_end == 0.0
    speed = 1.5 * 2.0 * math.pi / 20.0
    assert m.completion_time == pytest.approx(8.0 - ARRIVED / speed, abs=DT)


def test_a_second_lap_is_matched_on_the_lap_the_robot_is_on():
    # the circle's period is 20 s: at 30 s the robot half a second late is on its second
    # lap, where the first lap passed the same places 20 s before
    m = path_metrics(*circle(30.0, late=0.5))
    assert m.cross_track_max < 1e-12
    assert m.lag_end == pytest.approx(0.5, abs=1e-9)


def test_beside_a_straight_path_on_time_the_path_error_is_the_offset():
    t = np.arange(0.0, 5.0 + DT / 2, DT)
    x_ref = np.minimum(0.2 * t, 0.8)          # to rest at 0.8 m at 4 s
    y_ref = np.zeros_like(t)
    m = path_metrics(t, x_ref, y_ref + 0.03, x_ref, y_ref)
    assert (m.cross_track_rmse, m.cross_track_max) == pytest.approx((0.03, 0.03), abs=1e-12)
    assert m.lag_end == 0.0
    # within 5 cm of the end once 0.8 - x < 0.04 (the offset counts): at 3.8 s
    assert m.completion_time == pytest.approx(
        (0.8 - math.sqrt(ARRIVED ** 2 - 0.03 ** 2)) / 0.2, abs=DT)


def test_through_a_cusp_the_progress_goes_on_and_a_late_arrival_is_timed():
    # out 1 m along x and back to 0.2 m, at 0.25 m/s; the robot follows 2 s late
    t = np.arange(0.0, 12.0 + DT / 2, DT)

    def along(time):
        s = np.minimum(0.25 * np.maximum(time, 0.0), 1.8)
        return np.where(s <= 1.0, s, 2.0 - s)
    x_ref, robot = along(t), along(t - 2.0)
    zeros = np.zeros_like(t)
    m = path_metrics(t, robot, zeros, x_ref, zeros)
    assert m.cross_track_max < 1e-12
    assert m.lag_end == 0.0                   # both at rest at the end by 12 s
    # the robot reaches 0.2 m at 9.2 s, the reference had at 7.2 s: within ARRIVED of the
    # end (0.25 m/s) 0.2 s before
    assert m.completion_time == pytest.approx(9.2 - ARRIVED / 0.25, abs=DT)


@pytest.mark.parametrize('series, message', [
    ((np.arange(3.0), np.zeros(3), np.zeros(3), np.zeros(2), np.zeros(3)),
     r'one length, at least 2, got \[3, 3, 3, 2, 3\]'),
    ((np.zeros(1),) * 5, 'at least 2'),
    ((np.array([0.0, 0.02, 0.02]), *(np.zeros(3),) * 4), 'increasing sample times'),
])
def test_series_that_make_no_path_are_refused(series, message):
    with pytest.raises(ValueError, match=message):
        path_metrics(*series)


def test_just_short_of_an_end_where_the_reference_rests_is_hardly_behind():
    # the reference brakes to rest at 0.8 m at 4 s and stands there to 10 s; the robot
    # stops 2 mm short: behind by the reference's last 2 mm (0.09 s braking at 0.5 m/s^2),
    # not by the 6 s it has stood there
    t = np.arange(0.0, 10.0 + DT / 2, DT)
    braking = np.clip(4.0 - t, 0.0, 4.0)
    x_ref = 0.8 - 0.05 * braking ** 2          # from 0 at rest... to 0.8 m at rest
    robot = np.minimum(x_ref, 0.798)
    zeros = np.zeros_like(t)
    m = path_metrics(t, robot, zeros, x_ref, zeros)
    assert m.lag_end == pytest.approx(math.sqrt(0.002 / 0.05), abs=DT)


def test_a_robot_that_cuts_a_hairpin_is_found_again_on_the_way_back():
    # out 1 m along y = 0, across to y = 0.3 and back, at 0.25 m/s; the robot turns back
    # 0.4 m early and cuts across: on the way back it is lost from the way out, and found
    # again ahead, where it is, so that it ends level with the reference
    t = np.arange(0.0, 12.0 + DT / 2, DT)

    def hairpin(s):
        s = np.clip(s, 0.0, 2.3)
        x = np.where(s <= 1.0, s, np.where(s <= 1.3, 1.0, 2.3 - s))
        return x, np.where(s <= 1.0, 0.0, np.where(s <= 1.3, s - 1.0, 0.3))
    x_ref, y_ref = hairpin(0.25 * t)
    x, y = hairpin(0.25 * t)
    cut = (x > 0.6) & (0.25 * t < 1.7)           # the robot never goes beyond 0.6 m
    x = np.where(cut, 0.6, x)
    y = np.where(cut, np.clip((0.25 * t - 0.6) / 2.0, 0.0, 0.3), y)
    m = path_metrics(t, x, y, x_ref, y_ref)
    assert m.lag_end == 0.0 and m.completion_time is not None
    # the distance is to the whole path: across the hairpin it is never above 0.15 m
    assert m.cross_track_max <= 0.15 + 1e-9
