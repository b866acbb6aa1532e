"""
A run-time parameter change leaves the tracker ready for its next cycle (no ROS).

Every way the controller's configuration can change between two cycles is applied to a
tracker that is tracking, and the cycle that follows at once must run: no exception, a
finite command within the limits now in force, and tracking again within a few cycles.
The first case is the crash a user met: ``max_linear_speed`` set while the speed came from
the estimate, and the next cycle (the same odometry, timer trigger) found a fresh filter
with no state (IndexError in ``SpeedScaleFilter.estimate``).
"""

import dataclasses
import math

from diff_drive_tracking.core.defaults import REAL_BASE
from diff_drive_tracking.core.estimation import EstimatorConfig
from diff_drive_tracking.core.laws import ControllerConfig, Gains, Law, MeasuredState
from diff_drive_tracking.core.model import Pose2D
from diff_drive_tracking.core.supervision import Status
from diff_drive_tracking.core.tracker import Odometry, Tracker
from diff_drive_tracking.core.trajectories import Circle
import pytest

CIRCLE = Circle(radius=1.0, period=20.0)
PERIOD = 0.02        # [s]
TIMEOUT = 0.5        # [s]
BEHIND = 0.5         # [s] the robot starts this far behind the reference, on the circle


def real_base(**changes) -> ControllerConfig:
    """Return the controller's defaults (the real-base settings), with ``changes``."""
    estimator = EstimatorConfig(speed_source=REAL_BASE['speed_source'],
                                latency_compensation=REAL_BASE['latency_compensation'])
    base = ControllerConfig(law=Law.FF_FB, integral_time=REAL_BASE['integral_time'],
                            saturation=REAL_BASE['saturation'],
                            turn_gain=REAL_BASE['turn_gain'],
                            direction=REAL_BASE['direction'], estimator=estimator)
    return dataclasses.replace(base, **changes)


def odometry_at(t: float) -> Odometry:
    """Return on-track odometry BEHIND seconds behind the reference at t."""
    ref = CIRCLE.sample(t - BEHIND)
    return Odometry(t, MeasuredState(Pose2D(ref.x, ref.y, float(ref.heading)), ref.speed),
                    ref.angular_rate)


def cycle(tracker: Tracker, t: float, odometry: Odometry):
    """Run one timer-triggered cycle at t against the circle."""
    return tracker.step(t, odometry, [CIRCLE.sample(t)], None, dt=PERIOD)


def estimator(**changes) -> EstimatorConfig:
    return dataclasses.replace(real_base().estimator, **changes)


# (name, the new configuration from the defaults): every field a parameter sets
RECONFIGURATIONS = [
    ('max_linear_speed', lambda c: dataclasses.replace(c, max_linear_speed=0.1)),
    ('max_angular_speed', lambda c: dataclasses.replace(c, max_angular_speed=0.3)),
    ('max_linear_acceleration',
     lambda c: dataclasses.replace(c, max_linear_acceleration=0.2)),
    ('gains', lambda c: dataclasses.replace(c, gains=Gains.from_poles(4.0, 0.8, 3.0, 1.2))),
    ('min_speed', lambda c: dataclasses.replace(c, min_speed=0.2)),
    ('integral_time off', lambda c: dataclasses.replace(c, integral_time=0.0)),
    ('integral_limit', lambda c: dataclasses.replace(c, integral_limit=0.01)),
    ('saturation', lambda c: dataclasses.replace(c, saturation='independent')),
    ('turn_gain', lambda c: dataclasses.replace(c, turn_gain=0.0)),
    ('direction', lambda c: dataclasses.replace(c, direction='free')),
    ('law fb', lambda c: dataclasses.replace(c, law=Law.FB)),
    ('law ff', lambda c: dataclasses.replace(c, law=Law.FF)),
    ('law kanayama', lambda c: dataclasses.replace(c, law=Law.KANAYAMA)),
    ('law pure_pursuit', lambda c: dataclasses.replace(c, law=Law.PURE_PURSUIT)),
    ('law mpc', lambda c: dataclasses.replace(c, law=Law.MPC)),
    ('law rpp', lambda c: dataclasses.replace(c, law=Law.RPP)),
    ('mpc horizon', lambda c: dataclasses.replace(c, law=Law.MPC).with_parameters(horizon=1.0)),
    ('speed_source odometry',
     lambda c: dataclasses.replace(c, estimator=estimator(speed_source='odometry'))),
    ('speed_source commanded',
     lambda c: dataclasses.replace(c, estimator=estimator(speed_source='commanded'))),
    ('latency_compensation off',
     lambda c: dataclasses.replace(c, estimator=estimator(latency_compensation=False))),
    ('actuator_dead_time',
     lambda c: dataclasses.replace(c, estimator=estimator(actuator_dead_time=0.05))),
    ('estimator noise',
     lambda c: dataclasses.replace(
         c, estimator=estimator(scale_drift=0.1, pose_std=0.05, gate=3.0))),
    ('the same values, new objects', lambda c: dataclasses.replace(
        c, estimator=dataclasses.replace(c.estimator))),
]


def tracking_tracker(config: ControllerConfig):
    """Return a tracker that has tracked for one second, and the time of its next cycle."""
    tracker = Tracker(config, PERIOD, TIMEOUT)
    t = 1.0
    for _ in range(50):
        assert cycle(tracker, t, odometry_at(t)).status is Status.TRACKING
        t = round(t + PERIOD, 6)
    return tracker, t


def assert_within(command, config: ControllerConfig):
    v, omega = command
    assert math.isfinite(v) and math.isfinite(omega)
    assert abs(v) <= config.max_linear_speed + 1e-12
    assert abs(omega) <= config.max_angular_speed + 1e-12


@pytest.mark.parametrize('name, change', RECONFIGURATIONS, ids=[r[0] for r in RECONFIGURATIONS])
@pytest.mark.parametrize('how', ['reconfigure', 'assigned'])
def test_a_change_between_two_cycles_leaves_a_tracker_the_next_cycle_can_use(
        name, change, how):
    tracker, t = tracking_tracker(real_base())
    new = change(tracker.config)
    if how == 'reconfigure':
        tracker.reconfigure(new)
    else:
        tracker.config = new     # as the node did before reconfigure existed
    # the cycle right after the change, on the odometry already seen (timer trigger)
    out = cycle(tracker, t, odometry_at(t - PERIOD))
    assert out.status is Status.TRACKING
    assert_within(out.command, new)
    for _ in range(10):
        t = round(t + PERIOD, 6)
        out = cycle(tracker, t, odometry_at(t))
        assert out.status is Status.TRACKING
        assert_within(out.command, new)


def test_the_reported_crash_max_linear_speed_with_the_speed_estimate():
    """The user's sequence: defaults, tracking 0.5 m behind, max_linear_speed 0.1."""
    tracker, t = tracking_tracker(real_base())
    seen = odometry_at(t - PERIOD)
    # the node builds its whole configuration anew from the parameters: new objects
    new = dataclasses.replace(tracker.config, max_linear_speed=0.1,
                              estimator=dataclasses.replace(tracker.config.estimator))
    tracker.reconfigure(new)
    out = cycle(tracker, t, seen)
    assert out.status is Status.TRACKING
    assert abs(out.command.v) <= 0.1


def test_a_retuned_filter_keeps_its_state_and_takes_the_new_noise():
    tracker, t = tracking_tracker(real_base())
    before = tracker.estimator
    estimate = before.estimate
    new = dataclasses.replace(tracker.config, estimator=estimator(scale_drift=0.5))
    tracker.reconfigure(new)
    cycle(tracker, t, odometry_at(t - PERIOD))
    assert tracker.estimator is before
    assert tracker.estimator.estimate == estimate     # the same odometry: nothing new fused
    assert tracker.estimator.config is new.estimator


def test_switching_the_estimate_off_and_on_again_starts_it_from_the_odometry_of_then():
    tracker, t = tracking_tracker(real_base())
    tracker.reconfigure(dataclasses.replace(tracker.config,
                                            estimator=estimator(speed_source='odometry')))
    assert tracker.estimator is None
    for _ in range(25):
        t = round(t + PERIOD, 6)
        cycle(tracker, t, odometry_at(t))
    tracker.reconfigure(real_base())
    seen = odometry_at(t)
    out = cycle(tracker, t, seen)
    assert out.status is Status.TRACKING
    assert tracker.estimator.estimate.t == seen.stamp
    assert tracker.estimator.estimate.pose == seen.state.pose


def test_another_law_starts_afresh_and_the_same_law_keeps_its_memory():
    tracker, t = tracking_tracker(real_base())
    memory = tracker.memory
    tracker.reconfigure(dataclasses.replace(tracker.config, max_linear_speed=0.9))
    assert tracker.memory is memory
    tracker.reconfigure(dataclasses.replace(tracker.config, law=Law.KANAYAMA))
    assert tracker.memory is None
    out = cycle(tracker, t, odometry_at(t))
    assert out.status is Status.TRACKING
    assert type(tracker.memory).__name__ == 'PeerMemory'


def test_the_input_timeout_takes_effect_at_the_next_cycle():
    tracker, t = tracking_tracker(real_base())
    tracker.reconfigure(tracker.config, timeout=0.05)
    assert tracker.timeout == 0.05
    stale = odometry_at(t - 0.1)      # 0.1 s old: fresh under 0.5 s, stale under 0.05 s
    assert cycle(tracker, t, stale).status is Status.STALE_ODOMETRY
