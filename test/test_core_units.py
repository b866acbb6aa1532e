"""Unit tests of the core's cycle pieces: the tracker's hold and fixes, overruns, late poses."""

from dataclasses import replace
import math

from diff_drive_tracking.core.estimation import EstimatorConfig, SpeedScaleFilter
from diff_drive_tracking.core.laws import ControllerConfig
from diff_drive_tracking.core.model import Pose2D, Twist2D
from diff_drive_tracking.core.supervision import (Overruns, reference_at, references_at,
                                                  Status)
from diff_drive_tracking.core.tracker import COMMAND_HISTORY, Tracker
from diff_drive_tracking.core.trajectories import FigureEight
import numpy as np
import pytest

LOCALIZED = ControllerConfig(estimator=EstimatorConfig(pose_source='localization',
                                                       speed_source='estimate'))


def tracker(config=LOCALIZED):
    """Return a tracker at 50 Hz with an input timeout of 0.5 s."""
    return Tracker(config, period=0.02, timeout=0.5)


# --- Tracker.hold and the commands it remembers --------------------------------------------

def test_hold_sends_zero_forgets_the_law_and_remembers_the_zero():
    t = tracker()
    t.command, t.memory = Twist2D(0.3, 0.1), object()
    out = t.hold(4.0, Status.STALE_ODOMETRY)
    assert out == (Twist2D(0.0, 0.0), Status.STALE_ODOMETRY, None, None)
    assert t.command == Twist2D(0.0, 0.0) and t.memory is None
    assert list(t.commands)[-1] == (4.0, Twist2D(0.0, 0.0))


def test_a_command_exactly_two_seconds_old_is_kept():
    t = tracker()
    for now in (0.0, 1.0, 2.0):
        t.hold(now, Status.NO_REFERENCE)
    assert [record.t for record in t.commands] == [0.0, 1.0, 2.0]
    t.hold(2.5, Status.NO_REFERENCE)
    assert [record.t for record in t.commands] == [1.0, 2.0, 2.5]


def test_the_command_history_keeps_exactly_the_last_two_seconds():
    t = tracker()
    for k in range(400):
        t.hold(0.01 * k, Status.NO_REFERENCE)
    kept = [record.t for record in t.commands]
    now = 0.01 * 399
    assert kept[0] >= now - COMMAND_HISTORY and kept[-1] == now
    # nothing older is kept, nothing younger dropped: 200 periods and the one at the edge
    assert len(kept) == sum(1 for k in range(400) if 0.01 * k >= now - COMMAND_HISTORY)


# --- Tracker.observe_fix ----------------------------------------------------------------------

def test_a_localization_fix_starts_the_estimate_and_clears_the_dead_reckoned_travel():
    t = tracker()
    t.dead_reckoned = 0.7
    t.observe_fix(1.0, Pose2D(2.0, -1.0, 0.5), (1e-4, 1e-4, 1e-4))
    assert t.estimator is not None and t.estimator.started
    estimate = t.estimator.estimate
    assert (estimate.t, tuple(estimate.pose)) == (1.0, (2.0, -1.0, 0.5))
    assert t.dead_reckoned == 0.0


@pytest.mark.parametrize('stamp, pose', [(math.nan, Pose2D(0.0, 0.0, 0.0)),
                                         (1.0, Pose2D(math.inf, 0.0, 0.0)),
                                         (1.0, Pose2D(0.0, 0.0, math.nan))])
def test_a_fix_that_is_no_number_is_not_taken(stamp, pose):
    t = tracker()
    t.dead_reckoned = 0.7
    t.observe_fix(stamp, pose)
    assert t.estimator is None and t.dead_reckoned == 0.7


def test_a_fix_is_ignored_unless_the_pose_comes_from_localization():
    odometry = replace(LOCALIZED, estimator=EstimatorConfig(speed_source='estimate'))
    t = tracker(odometry)
    t.dead_reckoned = 0.7
    t.observe_fix(1.0, Pose2D(2.0, -1.0, 0.5))
    assert t.estimator is None and t.dead_reckoned == 0.7


# --- a late pose is fused at its own stamp ------------------------------------------------

def test_a_late_pose_gives_what_it_would_have_given_on_time():
    """The states after a late pose are rebuilt as if it had come when it was taken."""
    config = EstimatorConfig(pose_source='localization', speed_source='estimate')
    twist = Twist2D(0.3, 0.2)
    odometry = [0.02 * k for k in range(1, 21)]
    fix = Pose2D(0.1, 0.02, 0.05)
    on_time, late = SpeedScaleFilter(config), SpeedScaleFilter(config)
    for f in (on_time, late):
        f.add_pose(0.0, Pose2D(0.0, 0.0, 0.0))
    for t in odometry:
        on_time.add_odometry(t, None, twist)
        if t == pytest.approx(0.2):
            on_time.add_pose(0.2, fix)
        late.add_odometry(t, None, twist)
    late.add_pose(0.2, fix)     # arrives at 0.4 s, describes 0.2 s
    a, b = on_time.estimate, late.estimate
    assert a.t == b.t == odometry[-1]
    np.testing.assert_allclose([*a.pose, a.scale_v, a.scale_omega],
                               [*b.pose, b.scale_v, b.scale_omega], atol=1e-12)
    # and it moved the estimate: the fix was not where dead reckoning had the robot
    alone = SpeedScaleFilter(config)
    alone.add_pose(0.0, Pose2D(0.0, 0.0, 0.0))
    for t in odometry:
        alone.add_odometry(t, None, twist)
    assert abs(alone.estimate.pose.x - b.pose.x) > 1e-3


def test_a_pose_between_two_odometry_stamps_is_predicted_to_with_the_twist_that_followed():
    config = EstimatorConfig(pose_source='localization', speed_source='estimate',
                             pose_std=1e-6, heading_std=1e-6)
    f = SpeedScaleFilter(config)
    f.add_pose(0.0, Pose2D(0.0, 0.0, 0.0))
    f.add_odometry(0.1, None, Twist2D(1.0, 0.0))
    f.add_odometry(0.2, None, Twist2D(0.0, 0.0))
    # at 0.15 s: a fix where the robot is (0.1 m along at 0.1 s, standing since)
    f.add_pose(0.15, Pose2D(0.1, 0.0, 0.0), (1e-12, 1e-12, 1e-12))
    assert f.estimate.t == 0.2
    assert f.estimate.pose.x == pytest.approx(0.1, abs=1e-6)


def test_a_pose_older_than_everything_kept_is_dropped():
    f = SpeedScaleFilter(EstimatorConfig(pose_source='localization'))
    f.add_pose(1.0, Pose2D(0.0, 0.0, 0.0))
    f.add_odometry(1.1, None, Twist2D(0.2, 0.0))
    before = f.estimate
    f.add_pose(0.5, Pose2D(5.0, 5.0, 1.0))
    assert f.estimate == before


def test_the_speed_behind_a_reported_twist_is_scaled_by_the_estimate():
    f = SpeedScaleFilter(EstimatorConfig())
    f.add_odometry(0.0, Pose2D(0.0, 0.0, 0.0), Twist2D(0.0, 0.0))
    e = f._history[-1]
    e.state[3], e.state[4] = 0.9, 1.2
    assert f.speed(Twist2D(0.5, -0.25)) == Twist2D(0.9 * 0.5, 1.2 * -0.25)


# --- overruns ------------------------------------------------------------------------------

def test_a_gap_of_n_periods_counts_n_minus_one_missed():
    o = Overruns(0.02)
    for now in (1.0, 1.02, 1.04, 1.10, 1.12, 1.12, 1.11):   # a gap of 3, a repeat, a step back
        o.tick(now)
    assert (o.missed, o.total_missed) == (2, 2)
    assert (o.cycles, o.total_cycles) == (7, 7)


def test_a_report_comes_once_per_period_and_only_beyond_the_tolerated_share():
    o = Overruns(0.01, report_period=1.0, tolerated=0.1)
    o.tick(0.0)
    for k in range(1, 10):
        o.tick(0.01 * k)
    assert o.report(5.0) is None                 # the first call starts the period
    o.tick(0.2)                                  # 11 periods late: 10 missed, of 21
    assert o.report(5.5) is None                 # half a period: nothing yet
    assert o.report(6.0) == (10, 21)
    assert (o.missed, o.cycles) == (0, 0)        # counting starts again
    assert o.total_missed == 10 and o.overloaded
    for k in range(21, 121):
        o.tick(0.01 * k)
    o.tick(1.22)                                 # one missed, of 102 periods: 1 % < 10 %
    assert o.report(7.0) is None
    assert o.total_missed == 11


def test_the_tolerated_share_is_a_bound_not_reached_by_equality():
    o = Overruns(0.01, report_period=1.0, tolerated=0.5)
    o.report(0.0)
    o.tick(0.0)
    o.tick(0.02)        # 1 missed of 2 periods: exactly half
    assert o.report(1.0) is None
    o.tick(0.05)        # 2 missed of 3
    assert o.report(2.0) == (2, 3)


# --- references_at --------------------------------------------------------------------------

def test_references_at_is_reference_at_for_every_time():
    eight = FigureEight()
    samples = [eight.sample(t) for t in np.arange(1.0, 2.0, 0.1)]
    times = [0.5, 1.0, 1.05, 1.1, 1.234, 1.9, 2.5]
    found = references_at(samples, times)
    assert len(found) == len(times)
    for t, sample in zip(times, found):
        assert sample == reference_at(samples, t)
    assert found[1] is samples[0]                # an exact stamp is the sample itself
    assert found[0].t == pytest.approx(0.5)       # before the first: shifted back from it


def test_references_at_needs_samples():
    with pytest.raises(ValueError, match='at least one reference sample'):
        references_at([], [1.0])


# --- Tracker.observe_odometry, the estimate's upkeep ---------------------------------------

def odometry(stamp, v=0.5, pose=Pose2D(0.0, 0.0, 0.0), omega=0.1, **variances):
    """Return an odometry sample of the core at ``stamp``."""
    from diff_drive_tracking.core.laws import MeasuredState
    from diff_drive_tracking.core.tracker import Odometry
    return Odometry(stamp, MeasuredState(pose, v), omega, **variances)


def test_with_localization_the_odometry_travel_is_counted_between_fixes():
    t = tracker()
    t.observe_fix(0.9, Pose2D(0.0, 0.0, 0.0))
    t.observe_odometry(odometry(1.0, v=-0.5))
    assert t.dead_reckoned == 0.0                  # the first one: no interval yet
    t.observe_odometry(odometry(1.1, v=-0.5))
    assert t.dead_reckoned == pytest.approx(0.05)  # |v| dt, backwards too
    t.observe_odometry(odometry(1.1, v=-0.5))      # the same stamp again: once only
    assert t.dead_reckoned == pytest.approx(0.05)
    t.observe_odometry(odometry(1.6, v=0.5))       # 0.5 s: the timeout, still counted
    assert t.dead_reckoned == pytest.approx(0.3)
    t.observe_odometry(odometry(2.2, v=0.5))       # a gap beyond the timeout: not travel
    assert t.dead_reckoned == pytest.approx(0.3)
    # the odometry's pose is not fused (it comes from localization): the fix's is
    assert t.estimator.estimate.t == 2.2 and t.estimator.estimate.pose.x != 0.0


@pytest.mark.parametrize('bad', [{'stamp': math.nan}, {'v': math.inf}, {'omega': math.nan},
                                 {'pose': Pose2D(math.nan, 0.0, 0.0)}])
def test_an_odometry_that_is_no_number_is_not_fused(bad):
    t = tracker()
    t.observe_fix(0.9, Pose2D(0.0, 0.0, 0.0))
    t.observe_odometry(odometry(1.0))
    before = (t.estimator.estimate, t.dead_reckoned, t._observed)
    values = {'stamp': 1.1, **bad}
    t.observe_odometry(odometry(values.pop('stamp'), **values))
    assert (t.estimator.estimate, t.dead_reckoned, t._observed) == before


def test_the_paper_law_keeps_no_estimate():
    t = tracker(ControllerConfig())
    t.observe_odometry(odometry(1.0))
    assert t.estimator is None and t._observed is None


def test_odometry_poses_are_fused_with_their_own_variances():
    config = replace(LOCALIZED, estimator=EstimatorConfig(speed_source='estimate'))
    # neither the configured pose_std nor twist_std (0.01: variances of 1e-4)
    variances = {'pose_variance': (1e-6, 1e-6, 1e-6), 'twist_variance': (4e-2, 4e-2)}
    t = tracker(config)
    direct = SpeedScaleFilter(config.estimator)
    for k, x in enumerate((0.0, 0.06, 0.1)):
        sample = odometry(1.0 + 0.1 * k, pose=Pose2D(x, 0.0, 0.0), **variances)
        t.observe_odometry(sample)
        direct.add_odometry(sample.stamp, sample.state.pose, Twist2D(0.5, 0.1),
                            *variances.values())
    assert t.estimator.estimate == direct.estimate
    plain = SpeedScaleFilter(config.estimator)
    for k, x in enumerate((0.0, 0.06, 0.1)):
        plain.add_odometry(1.0 + 0.1 * k, Pose2D(x, 0.0, 0.0), Twist2D(0.5, 0.1))
    assert plain.estimate != direct.estimate       # the variances made a difference
    pose_only = SpeedScaleFilter(config.estimator)
    for k, x in enumerate((0.0, 0.06, 0.1)):
        pose_only.add_odometry(1.0 + 0.1 * k, Pose2D(x, 0.0, 0.0), Twist2D(0.5, 0.1),
                               variances['pose_variance'])
    assert pose_only.estimate != direct.estimate   # and the twist's did too


def test_a_fix_is_fused_with_its_own_variance():
    t, direct = tracker(), SpeedScaleFilter(LOCALIZED.estimator)
    t.observe_fix(0.9, Pose2D(0.0, 0.0, 0.0), (1e-6, 1e-6, 1e-6))
    direct.add_pose(0.9, Pose2D(0.0, 0.0, 0.0), (1e-6, 1e-6, 1e-6))
    for stamp in (1.0, 1.1):
        t.observe_odometry(odometry(stamp))
        direct.add_odometry(stamp, None, Twist2D(0.5, 0.1))
    t.observe_fix(1.05, Pose2D(0.03, 0.01, 0.0), (1e-2, 1e-2, 1e-2))
    direct.add_pose(1.05, Pose2D(0.03, 0.01, 0.0), (1e-2, 1e-2, 1e-2))
    assert t.estimator.estimate == direct.estimate


@pytest.mark.filterwarnings('error')     # and quietly: the overflow is expected
def test_an_update_that_overflows_drops_the_estimate():
    t = tracker()
    t.observe_fix(0.9, Pose2D(1e308, 1e308, 0.0))
    t.observe_odometry(odometry(1.0, v=1e308))     # the covariance overflows to inf
    assert t.estimator is None and t._observed is None
    t.observe_odometry(odometry(1.1))              # a fresh estimate waits for a fix
    assert t.estimator is not None and not t.estimator.started


def test_an_update_that_raises_drops_the_estimate():
    t = tracker()
    t.observe_fix(0.0, Pose2D(0.0, 0.0, 1.75e308))
    # the heading the yaw rate turns it to overflows: its cosine is a math domain error
    t.observe_odometry(odometry(0.4, omega=1e308))
    assert t.estimator is None and t._observed is None


def test_a_new_pose_source_drops_the_estimate_and_its_dead_reckoning():
    t = tracker()
    t.observe_fix(0.9, Pose2D(0.0, 0.0, 0.0))
    t.observe_odometry(odometry(1.0))
    t.observe_odometry(odometry(1.1))
    assert t.dead_reckoned > 0.0
    same = replace(LOCALIZED, max_linear_speed=0.5)     # retuned, same source
    t.reconfigure(same)
    assert t.estimator is not None and t.dead_reckoned > 0.0
    t.reconfigure(replace(LOCALIZED, estimator=EstimatorConfig(speed_source='estimate')))
    assert t.estimator is None and t._observed is None and t.dead_reckoned == 0.0


@pytest.mark.parametrize('estimator, as_measured', [
    (EstimatorConfig(), True),
    (EstimatorConfig(speed_source='commanded'), False),
    (EstimatorConfig(latency_compensation=True), False),
    (EstimatorConfig(speed_source='estimate'), False),
])
def test_the_law_state_is_the_odometry_as_it_is_only_for_the_paper(estimator, as_measured):
    from diff_drive_tracking.core.tracker import Ready
    assert Ready.of(ControllerConfig(estimator=estimator)).as_measured is as_measured


def test_missed_periods_add_up_over_several_gaps():
    o = Overruns(0.02)
    for now in (1.0, 1.06, 1.12):                 # two gaps of three periods
        o.tick(now)
    assert (o.missed, o.total_missed, o.cycles) == (4, 4, 3)


# --- limits --------------------------------------------------------------------------------

def test_a_command_within_every_limit_passes_to_the_bit():
    from diff_drive_tracking.core.laws.limits import limit_command
    from diff_drive_tracking.core.model import DiffDriveGeometry
    # 0.3 + ((v - 0.3) / 0.02) * 0.02 is not v in floats: the command must not be rebuilt
    v = 0.123456789
    for saturation in ('independent', 'curvature'):
        command, cut = limit_command(v, 0.21, 0.3, 0.02, 1.0, 2.0, 100.0, saturation,
                                     DiffDriveGeometry())
        assert command == (v, 0.21) and not cut


def test_the_array_scale_is_a_float_per_run_when_nothing_binds():
    from diff_drive_tracking.core.laws.limits import limit_scale_batch
    from diff_drive_tracking.core.model import DiffDriveGeometry
    scale = limit_scale_batch(np.array([0.1, -0.2]), np.array([0.1, 0.3]), 1.0, 2.0,
                              DiffDriveGeometry())
    assert scale.dtype == np.float64 and scale.tolist() == [1.0, 1.0]
