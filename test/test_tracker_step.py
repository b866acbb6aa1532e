"""
Unit tests of one cycle, ``Tracker.step``: which inputs it tracks on, what reaches the law.

A recording law stands in for the configured one where the test is about what the cycle
hands to the law (its dt, state and reference) or does with what the law gives back; the
paper's law runs where the test is about the arithmetic of the real path.
"""

from dataclasses import replace
import math
import warnings

from diff_drive_tracking.core import tracker as tracker_module
from diff_drive_tracking.core.estimation import EstimatorConfig, predict, SpeedScaleFilter
from diff_drive_tracking.core.laws import ControllerConfig, LawStep, MeasuredState, Preview
from diff_drive_tracking.core.metrics import error_components
from diff_drive_tracking.core.model import Pose2D, Twist2D
from diff_drive_tracking.core.supervision import reference_at, Status
from diff_drive_tracking.core.tracker import Odometry, Tracker
from diff_drive_tracking.core.trajectories import ReferenceSample
import numpy as np
import pytest

PERIOD, TIMEOUT = 0.02, 0.5
SPEED = 0.2     # [m/s] the reference line's speed along x


def line(t, number=float):
    """Return the reference on the x axis at 0.2 m/s at ``t``, its fields of type ``number``."""
    zero = number(0.0)
    return ReferenceSample(number(t), number(SPEED * t), zero, number(SPEED), zero, zero,
                           zero, zero, zero)


def samples(start, stop):
    """Return the line's samples every 0.1 s from ``start`` to ``stop`` [s]."""
    return [line(0.1 * k) for k in range(round(start / 0.1), round(stop / 0.1) + 1)]


def odometry(stamp, x=None, y=0.01, theta=0.02, v=0.19, omega=0.0, number=float):
    """Return odometry near the line at ``stamp`` (x on the line unless given)."""
    x = SPEED * stamp if x is None else x
    pose = Pose2D(number(x), number(y), number(theta))
    return Odometry(stamp, MeasuredState(pose, number(v)), omega)


class Recording:
    """A law that remembers what it was given and answers a fixed command (or raises)."""

    def __init__(self, command=Twist2D(0.1, 0.05), raises=None):
        self.command, self.raises, self.calls = command, raises, []

    def start(self, measured):
        """Return a fresh memory."""
        return ('started', measured.v)

    def step(self, measured, reference, memory, dt):
        """Record the call; answer the command, or raise."""
        self.calls.append((measured, reference, memory, dt))
        if self.raises is not None:
            raise self.raises
        return LawStep(self.command, ('stepped', len(self.calls)))


@pytest.fixture
def recording(monkeypatch):
    """Make every tracker of the test run a :class:`Recording` law."""
    law = Recording()
    monkeypatch.setattr(tracker_module, 'make_law', lambda config: law)
    return law


def tracker(config=ControllerConfig()):
    """Return a tracker at 50 Hz with an input timeout of 0.5 s."""
    return Tracker(config, period=PERIOD, timeout=TIMEOUT)


def step(t, stamp, **kwargs):
    """Run one cycle at ``stamp`` on the line's samples up to it, odometry unless given."""
    kwargs.setdefault('references', samples(0.0, stamp))
    kwargs.setdefault('end_time', 10.0)
    kwargs.setdefault('odometry', odometry(stamp))
    return t.step(stamp, kwargs.pop('odometry'), kwargs.pop('references'),
                  kwargs.pop('end_time'), **kwargs)


# --- the paper's law on floats and on numpy scalars -----------------------------------------

def test_floats_and_numpy_scalars_give_the_same_commands_without_a_warning():
    runs = []
    for number in (float, np.float64):
        t = tracker()
        with warnings.catch_warnings():
            warnings.simplefilter('error')
            outs = [t.step(s, odometry(s, number=number),
                           [line(s - 0.1, number), line(s, number)], 10.0)
                    for s in (1.0, 1.02, 1.04)]
        runs.append([out.command for out in outs])
        assert all(out.status is Status.TRACKING for out in outs)
    assert type(runs[0][0].v) is float
    np.testing.assert_allclose(np.array(runs[0]), np.array(runs[1]), rtol=0.0, atol=1e-15)
    assert runs[0][0] != runs[0][1]      # the law moved on: the memory went from step to step


@pytest.mark.parametrize('reference_number, pose_number', [
    (np.float64, np.float64), (np.float64, float), (float, np.float64)])
def test_an_overflow_is_a_law_failure_that_stops_the_robot_quietly(reference_number,
                                                                   pose_number):
    t = tracker()
    t.command = Twist2D(0.3, 0.1)
    far = odometry(1.0, x=-1e308, y=-1e308, number=pose_number)
    reference = line(1.0, reference_number)._replace(x=reference_number(1e308),
                                                     y=reference_number(1e308))
    with warnings.catch_warnings():
        warnings.simplefilter('error')      # numpy scalars warn unless the cycle says not to
        out = t.step(1.0, far, [reference], 10.0)
    assert out == (Twist2D(0.0, 0.0), Status.LAW_FAILED, None, None)
    assert t.command == Twist2D(0.0, 0.0) and t.memory is None
    assert list(t.commands) == [(1.0, Twist2D(0.0, 0.0))]


@pytest.mark.parametrize('command', [Twist2D(0.1, math.nan), Twist2D(math.inf, 0.1)])
def test_a_command_with_one_component_no_number_is_a_law_failure(recording, command):
    recording.command = command
    out = step(tracker(), 1.0)
    assert out.status is Status.LAW_FAILED and out.command == Twist2D(0.0, 0.0)


@pytest.mark.parametrize('error', [ValueError('nan'), ZeroDivisionError(), OverflowError()])
def test_a_law_that_raises_on_its_input_is_a_law_failure(recording, error):
    recording.raises = error
    t = tracker()
    t.memory = 'kept'
    out = step(t, 1.0)
    assert out == (Twist2D(0.0, 0.0), Status.LAW_FAILED, None, None) and t.memory is None


# --- which inputs are tracked on -------------------------------------------------------------

@pytest.mark.parametrize('config', [
    ControllerConfig(), ControllerConfig(estimator=EstimatorConfig(speed_source='estimate'))])
def test_without_odometry_the_robot_waits(recording, config):
    out = step(tracker(config), 1.0, odometry=None)
    assert out == (Twist2D(0.0, 0.0), Status.NO_ODOMETRY, None, None)
    assert recording.calls == []


def test_without_samples_and_without_a_plan_there_is_no_reference(recording):
    out = step(tracker(), 1.0, references=[])
    assert out.status is Status.NO_REFERENCE and recording.calls == []


def test_a_followed_plan_is_tracked_on_its_function_without_samples(recording):
    out = step(tracker(), 1.0, references=[], reference_fn=line)
    assert out.status is Status.TRACKING
    (measured, reference, memory, dt), = recording.calls
    assert reference == line(1.0) and out.reference == line(1.0)
    assert memory == ('started', 0.19) and dt == PERIOD
    assert out.error == error_components(0.2, 0.01, 0.02, 0.2, 0.0, 0.0)


class LookingAhead(Recording):
    """A recording law that looks ahead: it is given the preview too."""

    previews = True

    def step(self, measured, reference, memory, dt, preview=None):
        """Record the preview as well."""
        self.calls.append((measured, reference, memory, dt, preview))
        return LawStep(self.command, ('stepped', len(self.calls)))


def test_a_law_that_looks_ahead_is_given_the_preview_and_only_it_asks_for_one(
        monkeypatch, recording):
    asked = []
    given = Preview(lambda times: line(times), 0.0, 50.0)

    def provider():
        asked.append(True)
        return given
    step(tracker(), 1.0, preview=provider)
    assert asked == [] and len(recording.calls[0]) == 4     # the paper's law: not asked
    ahead = LookingAhead()
    monkeypatch.setattr(tracker_module, 'make_law', lambda config: ahead)
    step(tracker(), 1.0, preview=provider)
    assert asked == [True] and ahead.calls[0][4] is given


@pytest.mark.parametrize('provider', [None, lambda: None])
def test_without_a_preview_a_law_that_looks_ahead_extrapolates_the_present(
        monkeypatch, provider):
    ahead = LookingAhead()
    monkeypatch.setattr(tracker_module, 'make_law', lambda config: ahead)
    step(tracker(), 1.0, preview=provider)
    (_, reference, _, _, preview), = ahead.calls
    assert preview.start == reference.t == 1.0
    later = preview.sample(np.array([1.0, 2.5]))
    np.testing.assert_allclose(later.x, [0.2, 0.5])     # the line's own motion


def test_odometry_before_the_start_waits_and_a_stream_without_its_path_is_held(recording):
    assert step(tracker(), 1.0, start_time=1.5).status is Status.NOT_STARTED
    assert step(tracker(), 1.0, trajectory_known=False).status is Status.NO_TRAJECTORY
    assert step(tracker(), 1.0, start_time=1.0).status is Status.TRACKING
    assert len(recording.calls) == 1


def test_a_filtered_state_waits_for_its_first_pose(recording):
    localized = ControllerConfig(estimator=EstimatorConfig(pose_source='localization'))
    t = tracker(localized)
    t.command = Twist2D(0.3, 0.0)
    assert step(t, 1.0) == (Twist2D(0.0, 0.0), Status.NO_POSE, None, None)
    t.observe_fix(1.0, Pose2D(0.2, 0.0, 0.0))
    assert step(t, 1.02).status is Status.TRACKING and len(recording.calls) == 1


def test_dead_reckoning_up_to_the_bound_is_tracked_and_beyond_it_stops(recording):
    bound = 0.25
    localized = ControllerConfig(estimator=EstimatorConfig(pose_source='localization',
                                                           max_dead_reckoning=bound))
    t = tracker(localized)
    t.observe_fix(1.0, Pose2D(0.2, 0.0, 0.0))
    t.dead_reckoned = bound
    assert step(t, 1.0).status is Status.TRACKING
    t.dead_reckoned = math.nextafter(bound, 1.0)
    assert step(t, 1.02) == (Twist2D(0.0, 0.0), Status.STALE_POSE, None, None)
    assert len(recording.calls) == 1


@pytest.mark.parametrize('status, kwargs', [
    (Status.NO_ODOMETRY, {'odometry': None}),
    (Status.STALE_ODOMETRY, {'odometry': odometry(0.4)}),
    (Status.NOT_STARTED, {'start_time': 2.0}),
    (Status.FINISHED, {'end_time': 0.9}),
])
def test_a_cycle_that_does_not_track_reports_no_error_and_no_reference(status, kwargs):
    out = step(tracker(), 1.0, **kwargs)
    assert out.status is status and out.error is None and out.reference is None


def test_at_the_end_the_speed_ramps_down_and_the_law_starts_afresh_after(recording):
    t = tracker()
    step(t, 1.0)
    assert t.memory == ('stepped', 1)
    out = step(t, 1.02, end_time=1.0)
    assert out.status is Status.FINISHED and t.memory is None
    assert 0.0 <= out.command.v < 0.1 and out.command.omega == 0.0
    step(t, 1.04, end_time=2.0)
    assert recording.calls[-1][2] == ('started', 0.19)


# --- what reaches the law ------------------------------------------------------------------

def test_dt_is_the_odometry_interval_within_the_timeout_else_the_period(recording):
    t = tracker()
    for stamp in (1.0, 1.0, 1.04, 1.04 + TIMEOUT, 1.04 + TIMEOUT + 0.6):
        step(t, stamp)
    dts = [call[3] for call in recording.calls]
    # the first: no interval; the same stamp again: none; 0.04 s; the timeout itself; beyond
    assert dts == [PERIOD, PERIOD, pytest.approx(0.04), pytest.approx(TIMEOUT), PERIOD]
    assert step(t, 3.0, dt=0.07).status is Status.TRACKING
    assert recording.calls[-1][3] == 0.07


@pytest.mark.parametrize('followed', [False, True])
def test_with_latency_compensation_the_error_is_still_taken_at_the_odometry_stamp(recording,
                                                                                  followed):
    dead_time = 0.1
    config = ControllerConfig(estimator=EstimatorConfig(latency_compensation=True,
                                                        actuator_dead_time=dead_time))
    references = samples(0.0, 2.0)
    plan = {'reference_fn': line} if followed else {}
    out = step(tracker(config), 1.0, references=references, **plan)
    (measured, reference, _, _), = recording.calls
    assert reference.t == pytest.approx(1.0 + dead_time)     # the law: when it acts
    at_stamp = reference_at(references, 1.0)
    assert out.reference.t == pytest.approx(1.0) and out.reference.x == pytest.approx(
        at_stamp.x, abs=1e-12)
    assert out.error == error_components(0.2, 0.01, 0.02, at_stamp.x, at_stamp.y,
                                         at_stamp.heading)


@pytest.mark.parametrize('speed_source, expected', [
    ('odometry', 0.19), ('commanded', 0.3)])
def test_the_law_is_given_the_speed_its_source_names(recording, speed_source, expected):
    # latency compensation with no dead time: the state is formed, the pose is unchanged
    config = ControllerConfig(estimator=EstimatorConfig(speed_source=speed_source,
                                                        latency_compensation=True))
    t = tracker(config)
    t.command = Twist2D(0.3, 0.0)
    step(t, 1.0)
    measured = recording.calls[0][0]
    assert measured.v == expected and measured.pose == Pose2D(0.2, 0.01, 0.02)


def slipped_estimate(config):
    """Return a tracker whose estimate sees the base go 1.25x the speed it reports."""
    t = tracker(config)
    for k in range(60):
        stamp = 0.5 + PERIOD * k
        t.observe_odometry(odometry(stamp, x=0.25 * stamp, y=0.0, theta=0.0, v=0.2))
    return t


def test_the_estimated_speed_is_the_reported_one_times_the_scale(recording):
    config = ControllerConfig(estimator=EstimatorConfig(speed_source='estimate'))
    t = slipped_estimate(config)
    step(t, 1.7, odometry=odometry(1.7, x=0.425, y=0.0, theta=0.0, v=0.2))
    scale = t.estimator.estimate.scale_v     # with the cycle's odometry fused
    assert scale > 1.1
    assert recording.calls[0][0].v == pytest.approx(scale * 0.2, rel=1e-12)


def test_the_prediction_moves_the_estimate_with_its_speed_scales(recording):
    estimator = EstimatorConfig(speed_source='estimate', latency_compensation=True,
                                actuator_dead_time=0.1)
    t = slipped_estimate(ControllerConfig(estimator=estimator))
    now = 1.7
    sample = odometry(now, x=0.425, y=0.0, theta=0.0, v=0.2)
    mirror = SpeedScaleFilter(estimator)        # the same inputs as the tracker's
    for k in range(60):
        stamp = 0.5 + PERIOD * k
        mirror.add_odometry(stamp, Pose2D(0.25 * stamp, 0.0, 0.0), Twist2D(0.2, 0.0))
    mirror.add_odometry(now, sample.state.pose, Twist2D(0.2, 0.0))
    estimate = mirror.estimate
    scale = (estimate.scale_v, estimate.scale_omega)
    step(t, now, odometry=sample)
    measured = recording.calls[0][0]
    pose, _ = predict(estimate.pose, Twist2D(0.2, 0.0), now, now + 0.1, t.commands, estimator,
                      scale)
    unscaled, _ = predict(estimate.pose, Twist2D(0.2, 0.0), now, now + 0.1, t.commands,
                          estimator)
    assert measured.pose.x == pytest.approx(pose.x, abs=1e-12)
    assert abs(pose.x - unscaled.x) > 1e-3


def test_a_retuned_config_keeps_the_law_and_the_memory(recording):
    t = tracker()
    step(t, 1.0)
    t.reconfigure(replace(t.config, max_linear_speed=0.5))
    step(t, 1.02)
    assert recording.calls[-1][2] == ('stepped', 1)


def test_a_reset_forgets_the_law_the_last_stamp_and_the_commands_but_not_the_rmse(recording):
    t = tracker()
    step(t, 1.0)
    step(t, 1.02)
    samples_before = t.rmse.samples
    assert t.memory is not None and t.last_stamp == 1.02 and len(t.commands) == 2
    t.reset()
    assert (t.memory, t.last_stamp, list(t.commands)) == (None, None, [])
    assert t.rmse.samples == samples_before == 2
    step(t, 0.5)      # the clock went back: the law starts afresh, dt is the period
    assert recording.calls[-1][2] == ('started', 0.19) and recording.calls[-1][3] == PERIOD
