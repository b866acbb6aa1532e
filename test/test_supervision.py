"""The controller's supervision and cycle logic, without ROS."""

import math

from diff_drive_tracking.core.laws import control_step, ControllerConfig, Law, MeasuredState
from diff_drive_tracking.core.model import Pose2D, Twist2D
from diff_drive_tracking.core.supervision import (CycleTimes, input_status, may_answer,
                                                  Overruns, ramp_to_rest, reference_at,
                                                  Status)
from diff_drive_tracking.core.tracker import Odometry, Tracker
from diff_drive_tracking.core.trajectories import Circle, FigureEight
import numpy as np
import pytest

TIMEOUT = 0.5
EIGHT = FigureEight()


@pytest.mark.parametrize('now, odom, ref, end, status', [
    (1.0, None, 0.9, None, Status.NO_ODOMETRY),
    (1.0, 0.4, 0.9, None, Status.STALE_ODOMETRY),
    (1.0, 0.9, None, None, Status.NO_REFERENCE),
    (1.0, 0.9, 0.4, None, Status.STALE_REFERENCE),
    (1.0, 0.9, 0.9, None, Status.TRACKING),
    (1.0, 0.9, 0.9, 0.8, Status.FINISHED),
    (1.0, 0.9, 0.2, 0.8, Status.FINISHED),   # a finished reference may go quiet
    (1.0, 0.4, 0.9, 0.3, Status.STALE_ODOMETRY),
])
def test_input_status_table(now, odom, ref, end, status):
    assert input_status(now, odom, ref, TIMEOUT, end) is status


@pytest.mark.parametrize('odom, status', [(0.89, Status.NOT_STARTED), (0.9, Status.TRACKING),
                                          (2.1, Status.FINISHED)])
def test_odometry_before_the_start_is_not_tracked(odom, status):
    # the clock at the odometry (at least 1 s): a stamp far ahead of it is no longer fresh
    now = max(1.0, odom)
    assert input_status(now, odom, 0.95, TIMEOUT, end_time=2.0, start_time=0.9) is status


@pytest.mark.parametrize('stamp, latest, waited, start, end, answer', [
    (1.0, None, 0.0, None, None, False),   # no reference yet: wait
    (1.0, 0.98, 0.1, None, None, False),   # only an older reference: wait
    (1.0, 1.0, 0.0, None, None, True),     # a reference at the stamp
    (1.0, 1.02, 0.0, None, None, True),    # or after it
    (1.0, 0.98, 0.6, None, None, True),    # waited past the timeout: answer (with a stop)
    (1.0, None, 0.0, 1.5, None, True),     # before the start: answer (hold still)
    (2.5, 2.0, 0.0, 1.0, 2.0, True),       # after the end: answer (ramp to rest)
    (1.5, 1.48, 0.0, 1.0, 2.0, False),     # inside the span: wait for the reference
])
def test_may_answer_table(stamp, latest, waited, start, end, answer):
    assert may_answer(stamp, latest, waited, TIMEOUT, start, end) is answer


def test_only_tracking_and_finished_are_not_a_zero_command():
    assert {s for s in Status if not s.commands_zero} == {Status.TRACKING, Status.FINISHED}


def test_reference_at_returns_an_exact_stamp_unchanged():
    samples = [EIGHT.sample(t) for t in (1.0, 1.02, 1.04)]
    assert reference_at(samples, 1.02) is samples[1]


@pytest.mark.parametrize('t', [1.03, 1.049, 0.99])
def test_reference_at_shifts_the_nearest_earlier_sample_to_second_order(t):
    samples = [EIGHT.sample(s) for s in (1.0, 1.02, 1.04)]
    shifted, exact = reference_at(samples, t), EIGHT.sample(t)
    np.testing.assert_allclose([shifted.x, shifted.y], [exact.x, exact.y], atol=1e-6)
    assert shifted.t == pytest.approx(t)


def test_shift_with_jerk_is_third_order():
    base, dt = EIGHT.sample(2.0), 0.05
    error = np.hypot(base.shifted(dt).x - EIGHT.sample(2.0 + dt).x,
                     base.shifted(dt).y - EIGHT.sample(2.0 + dt).y)
    error_half = np.hypot(base.shifted(dt / 2).x - EIGHT.sample(2.0 + dt / 2).x,
                          base.shifted(dt / 2).y - EIGHT.sample(2.0 + dt / 2).y)
    assert 12.0 < error / error_half < 20.0   # about 2^4 for a fourth-order remainder


def test_reference_at_needs_samples():
    with pytest.raises(ValueError, match='at least one'):
        reference_at([], 1.0)


@pytest.mark.parametrize('v, expected', [(0.5, 0.46), (-0.5, -0.46), (0.03, 0.0), (0.0, 0.0)])
def test_ramp_to_rest_decelerates_at_the_limit_and_stops_exactly(v, expected):
    command = ramp_to_rest(v, max_linear_acceleration=2.0, dt=0.02)
    assert command.v == pytest.approx(expected) and command.omega == 0.0


def tracking_input(t, offset=0.0, speed=None):
    ref = EIGHT.sample(t)
    pose = Pose2D(ref.x + offset, ref.y, ref.heading)
    return Odometry(t, MeasuredState(pose, ref.speed if speed is None else speed)), [ref]


def test_tracker_tracks_and_accumulates_the_running_rmse():
    tracker = Tracker(ControllerConfig(law=Law.FF_FB), period=0.02, timeout=TIMEOUT)
    for k, offset in enumerate((0.03, 0.04)):
        odometry, refs = tracking_input(1.0 + 0.02 * k, offset)
        out = tracker.step(odometry.stamp, odometry, refs, None)
        assert out.status is Status.TRACKING
        assert float(out.error.x) == pytest.approx(offset)
    assert tracker.rmse.rmse_x == pytest.approx(np.sqrt((0.03 ** 2 + 0.04 ** 2) / 2))
    assert tracker.rmse.samples == 2


def test_tracker_stops_on_stale_input_and_restarts_the_integrator():
    tracker = Tracker(ControllerConfig(), period=0.02, timeout=TIMEOUT)
    odometry, refs = tracking_input(1.0)
    assert tracker.step(1.0, odometry, refs, None).command.v > 0.1
    out = tracker.step(2.0, odometry, refs, None)
    assert out.status is Status.STALE_ODOMETRY and out.command == Twist2D(0.0, 0.0)
    assert tracker.memory is None
    fresh, refs = tracking_input(2.0, speed=0.0)
    out = tracker.step(2.0, fresh, refs, None)
    # restarted from the measured speed 0, not from the speed before the stop
    assert out.status is Status.TRACKING and abs(out.command.v) < 0.1


def test_tracker_ramps_to_rest_after_the_end():
    tracker = Tracker(ControllerConfig(max_linear_acceleration=1.0), period=0.02,
                      timeout=TIMEOUT)
    odometry, refs = tracking_input(1.0)
    v0 = tracker.step(1.0, odometry, refs, end_time=5.0).command.v
    speeds = []
    for k in range(1, 60):
        late = Odometry(5.0 + 0.02 * k, odometry.state)
        out = tracker.step(late.stamp, late, refs, end_time=5.0)
        assert out.status is Status.FINISHED and out.command.omega == 0.0
        speeds.append(out.command.v)
    assert np.all(np.diff(speeds) <= 0.0)
    assert speeds[0] == pytest.approx(v0 - 0.02)
    assert speeds[-1] == 0.0


def test_tracker_integrates_over_the_odometry_interval():
    config = ControllerConfig(law=Law.FF)
    tracker = Tracker(config, period=0.02, timeout=TIMEOUT)
    circle = Circle()
    inputs = []
    for t in (1.0, 1.1):
        ref = circle.sample(t)
        inputs.append((Odometry(t, MeasuredState(Pose2D(ref.x, ref.y, ref.heading + 0.3),
                                                 ref.speed)), ref))
        tracker.step(t, inputs[-1][0], [ref], None)
    # first cycle: the nominal period; second: the 0.1 s between the odometry stamps
    first = control_step(config, inputs[0][0].state, inputs[0][1], inputs[0][0].state.v, 0.02)
    second = control_step(config, inputs[1][0].state, inputs[1][1], first.v_integrated, 0.1)
    assert second.vdot != 0.0
    assert tracker.memory.v_integrated == pytest.approx(second.v_integrated, abs=1e-15)
    assert tracker.memory.v_integrated == pytest.approx(first.v_integrated + 0.1 * second.vdot)


def test_overruns_are_an_overload_beyond_the_tolerated_share_of_all_periods():
    overruns = Overruns(period=0.1)
    for k in range(100):
        overruns.tick(0.1 * k)
    assert not overruns.overloaded            # none missed
    overruns.tick(0.1 * 99 + 0.3)             # 2 missed of 103 periods
    assert overruns.total_missed == 2 and not overruns.overloaded
    overruns.tick(0.1 * 99 + 0.3 + 0.4)       # 3 more: 5 of 107, beyond 2 %
    assert overruns.total_missed == 5 and overruns.overloaded


def test_cycle_times_keep_the_last_window_and_give_nearest_rank_quantiles():
    times = CycleTimes(window=4)
    assert math.isnan(times.quantile(0.5))
    for seconds in (0.5, 0.1, 0.4, 0.2, 0.3):     # the first falls out of the window
        times.add(seconds)
    assert times.quantile(0.5) == 0.2
    assert times.quantile(0.99) == times.quantile(1.0) == 0.4
    assert times.quantile(0.0) == 0.1


def test_the_closing_line_of_missed_periods_reads_back():
    overruns = Overruns(0.02)
    for now in (1.0, 1.02, 1.08, 1.10):   # the gap of 60 ms misses two periods
        overruns.tick(now)
    line = overruns.total_line()
    assert line == 'missed 2 of 6 control periods in all'
    log = f'[INFO] [1.0] [controller]: missed 0 of 1 control periods in all\n[INFO] {line}\n'
    assert Overruns.read_total(log) == (2, 6)
    assert Overruns.read_total('no closing line') is None
