"""
Unit tests of the state estimate (core/estimation.py): the EKF, the prediction, the bounds.

The EKF's covariance is held to a finite-difference linearization of its own motion step,
and the prediction to the closed form of a first-order lag, so that a wrong entry of the
Jacobian or a wrong constant shows as a number, not only as a slower convergence.
"""

import math

from diff_drive_tracking.core.estimation import (CommandRecord, corrected, EstimatorConfig,
                                                 predict, predicted, SpeedScaleFilter)
from diff_drive_tracking.core.model import Pose2D, Twist2D, wrap_angle
import numpy as np
import pytest

QUIET = EstimatorConfig(speed_source='estimate', scale_drift=0.0, slip_std=0.0)


def predict_step(config, state, cov, twist, twist_var, dt):
    """Return the filter's prediction (state, covariance) as arrays."""
    new, moved = SpeedScaleFilter(config)._predict(state, cov, twist, twist_var, dt)
    return np.asarray(new), np.asarray(moved)


def motion(state, twist, dt):
    """Return the filter's motion step of ``state`` (no covariance)."""
    new, _ = predict_step(QUIET, np.asarray(state, dtype=float), np.zeros((5, 5)), twist,
                          np.zeros(2), dt)
    return new


def jacobian(state, twist, dt, h=1e-7):
    """Return d motion / d state by central differences."""
    columns = []
    for k in range(5):
        step = np.zeros(5)
        step[k] = h
        columns.append((motion(state + step, twist, dt) - motion(state - step, twist, dt)) /
                       (2 * h))
    return np.array(columns).T


STATE = np.array([0.3, -0.2, 0.7, 1.15, 0.9])
TWIST = Twist2D(0.5, 0.4)
DT = 0.05


@pytest.mark.parametrize('spread, bound', [
    # measured: 4.2e-7 of the largest entry for a random covariance, and 2.7e-5 of the
    # largest x-y entry when the heading and the scales are what is uncertain (the filter
    # linearizes about the step's mid heading, exact to O((omega dt)^2))
    ('random', 1e-6), ('heading and scales', 6e-5)])
def test_the_covariance_moves_with_the_jacobian_of_the_motion_step(spread, bound):
    if spread == 'random':
        root = np.random.default_rng(3).normal(size=(5, 5))
        cov = root @ root.T + 0.1 * np.eye(5)
    else:
        cov = np.diag([1e-6, 1e-6, 0.5, 0.3, 0.3])
    _, moved = predict_step(QUIET, STATE, cov, TWIST, np.zeros(2), DT)
    j = jacobian(STATE, TWIST, DT)
    expected = j @ cov @ j.T
    error = np.abs(moved - expected)
    assert np.max(error[:2, :2]) < bound * np.max(np.abs(expected[:2, :2]))
    assert np.max(error) < bound * np.max(np.abs(expected))


def test_the_twist_noise_enters_the_pose_as_the_motion_step_says():
    twist_var = np.array([4e-2, 9e-2])
    _, q = predict_step(QUIET, STATE, np.zeros((5, 5)), TWIST, twist_var, DT)
    h = 1e-7
    by_twist = []
    for k in range(2):
        up, down = list(TWIST), list(TWIST)
        up[k] += h
        down[k] -= h
        by_twist.append((motion(STATE, Twist2D(*up), DT) -
                         motion(STATE, Twist2D(*down), DT)) / (2 * h))
    g = np.array(by_twist).T
    expected = g @ np.diag(twist_var) @ g.T
    assert np.allclose(q[3:, :], 0.0) and np.allclose(q[:, 3:], 0.0)   # no twist noise
    # the filter leaves out how yaw-rate noise moves x and y within one step (second order
    # in dt): 1.1 % of the largest entry here
    assert np.max(np.abs(q - expected)) < 2.5e-2 * np.max(np.abs(expected))


def test_the_scales_drift_and_the_pose_wanders_by_their_configured_rates():
    config = EstimatorConfig(speed_source='estimate', scale_drift=0.03, slip_std=0.004)
    _, q = predict_step(config, STATE, np.zeros((5, 5)), TWIST, np.zeros(2), 0.5)
    assert q[3, 3] == pytest.approx(0.03 ** 2 * 0.5) and q[4, 4] == pytest.approx(q[3, 3])
    assert q[0, 0] == pytest.approx(0.004 ** 2 * 0.5) and q[1, 1] == pytest.approx(q[0, 0])
    assert q[2, 2] == 0.0


def test_a_retuned_pose_noise_acts_on_the_next_correction():
    """A new config (a parameter set at run time) changes the variances a message lacks."""
    def pulled(retuned_std):
        f = SpeedScaleFilter(EstimatorConfig(speed_source='estimate', pose_std=0.01))
        f.add_odometry(1.0, Pose2D(0.0, 0.0, 0.0), Twist2D(0.0, 0.0))
        if retuned_std is not None:
            f.config = EstimatorConfig(speed_source='estimate', pose_std=retuned_std)
        f.add_odometry(1.02, Pose2D(0.05, 0.0, 0.0), Twist2D(0.0, 0.0))
        return f.estimate.pose.x, np.asarray(f._history[-1].cov)[0, 0]

    kept, retuned = pulled(None), pulled(1.0)
    # a noisier pose pulls the estimate less towards the 5 cm step than the 1 cm one did,
    # and leaves more variance
    assert retuned[0] < kept[0] and retuned[1] > kept[1]


def test_the_filter_starts_at_the_first_pose_with_unit_scales_and_their_prior():
    config = EstimatorConfig(speed_source='estimate', initial_scale_std=0.3, pose_std=0.02,
                             heading_std=0.05)
    for start in ('odometry', 'fix'):
        f = SpeedScaleFilter(config)
        if start == 'odometry':
            f.add_odometry(1.0, Pose2D(0.1, 0.2, 0.3), Twist2D(0.5, 0.1))
        else:
            f.add_pose(1.0, Pose2D(0.1, 0.2, 0.3))
        e = f.estimate
        assert (e.t, tuple(e.pose), e.scale_v, e.scale_omega) == (1.0, (0.1, 0.2, 0.3), 1.0,
                                                                  1.0)
        cov = np.asarray(f._history[-1].cov)
        assert np.allclose(np.diag(cov), [0.02 ** 2, 0.02 ** 2, 0.05 ** 2, 0.09, 0.09])


def test_a_message_variance_is_used_only_when_every_one_is_a_positive_number():
    config = EstimatorConfig(pose_source='localization', pose_std=0.02, heading_std=0.05)
    configured = [0.02 ** 2, 0.02 ** 2, 0.05 ** 2]
    for given, expected in (((1e-4, 2e-4, 3e-4), [1e-4, 2e-4, 3e-4]),
                            ((1, 2, 3), [1.0, 2.0, 3.0]),
                            ((0.0, 2e-4, 3e-4), configured),
                            ((1e-4, math.nan, 3e-4), configured),
                            ((1e-4, 2e-4, -1.0), configured), (None, configured)):
        f = SpeedScaleFilter(config)
        f.add_pose(1.0, Pose2D(0.0, 0.0, 0.0), given)
        cov = np.asarray(f._history[-1].cov)
        assert cov.dtype == float and np.allclose(np.diag(cov)[:3], expected), given


def test_a_pose_after_the_only_state_is_predicted_to_with_that_state_s_twist():
    f = SpeedScaleFilter(EstimatorConfig(pose_source='localization', speed_source='estimate'))
    f.add_pose(0.0, Pose2D(0.0, 0.0, 0.0))
    f.add_pose(1.0, Pose2D(0.0, 0.0, 0.0))      # a pose at rest: it was at rest
    assert tuple(f.estimate.pose) == (0.0, 0.0, 0.0)
    g = SpeedScaleFilter(EstimatorConfig(speed_source='estimate'))
    g.add_odometry(1.0, Pose2D(0.0, 0.0, 0.0), Twist2D(0.5, 0.0))
    g.add_pose(1.1, Pose2D(0.05, 0.0, 0.0))     # where the first twist took it
    assert g.estimate.t == 1.1 and g.estimate.pose.x == pytest.approx(0.05, abs=1e-12)


def test_odometry_at_the_latest_stamp_again_changes_nothing():
    f = SpeedScaleFilter(EstimatorConfig(speed_source='estimate'))
    f.add_odometry(1.0, Pose2D(0.0, 0.0, 0.0), Twist2D(0.5, 0.0))
    f.add_odometry(1.1, Pose2D(0.06, 0.0, 0.0), Twist2D(0.5, 0.0))
    before = (f.estimate, len(f._history))
    f.add_odometry(1.1, Pose2D(0.3, 0.1, 0.2), Twist2D(0.9, 0.3))
    assert (f.estimate, len(f._history)) == before


@pytest.mark.parametrize('sigmas, resets', [(6.0, 0), (10.0, 1)])
def test_the_gate_resets_a_pose_beyond_it_and_keeps_the_scales_uncertainty(sigmas, resets):
    config = EstimatorConfig(pose_source='localization', speed_source='estimate',
                             pose_std=0.01, heading_std=0.01, initial_scale_std=0.2)
    f = SpeedScaleFilter(config)
    f.add_pose(0.0, Pose2D(0.0, 0.0, 0.0), (1e-8, 1e-8, 1e-8))
    scales_before = np.asarray(f._history[-1].cov)[3:, 3:]
    # the innovation's spread is sqrt(1e-8 + 1e-4) in x: a jump of ``sigmas`` of it
    jump = sigmas * math.sqrt(1e-8 + 1e-4)
    f.add_pose(0.0 + 1e-9, Pose2D(jump, 0.0, 0.0))
    assert f.resets == resets
    if resets:
        assert f.estimate.pose.x == jump
        cov = np.asarray(f._history[-1].cov)
        assert np.allclose(cov[:3, :3], np.diag([1e-4, 1e-4, 1e-4]))
        assert np.allclose(cov[3:, 3:], scales_before) and np.allclose(cov[:3, 3:], 0.0)
        f.add_pose(2e-9, Pose2D(2 * jump + 1.0, 0.0, 0.0))
        assert f.resets == 2


# --- the latency prediction ------------------------------------------------------------

def lagged(tau, dead=0.0):
    """Return a base with a first-order speed lag ``tau`` and dead time ``dead`` [s]."""
    return EstimatorConfig(latency_compensation=True, actuator_time_constant=tau,
                           actuator_dead_time=dead)


@pytest.mark.parametrize('tau', [0.05, 0.3, 2.0])
def test_the_prediction_follows_the_closed_form_of_the_first_order_lag(tau):
    w0, g, horizon = 0.5, 0.2, 0.4
    sent = [CommandRecord(0.0, Twist2D(g, 0.0))]       # acts from t_from on (no dead time)
    pose, wheels = predict(Pose2D(0.0, 0.0, 0.0), Twist2D(w0, 0.0), -1e-9, horizon - 1e-9,
                           sent, lagged(tau))
    distance = g * horizon + (w0 - g) * tau * (1.0 - math.exp(-horizon / tau))
    # the measurement 1 ns before the command acts: 3.2e-9 of the distance at most, measured
    assert pose.x == pytest.approx(distance, rel=6e-9) and pose.y == 0.0
    assert wheels.v == pytest.approx(g + (w0 - g) * math.exp(-horizon / tau), rel=2e-9)


def test_a_command_sent_a_dead_time_before_the_measurement_is_in_it_already():
    dead = 0.1
    sent = [CommandRecord(0.9, Twist2D(0.0, 0.0)), CommandRecord(1.0, Twist2D(0.2, 0.0))]
    # measured at 1.0 + dead: the first command acts from 1.0, the second from 1.1
    pose, wheels = predict(Pose2D(0.0, 0.0, 0.0), Twist2D(0.5, 0.0), 1.0, 1.2, sent,
                           lagged(0.0, dead))
    assert wheels.v == 0.2 and pose.x == pytest.approx(0.5 * 0.1 + 0.2 * 0.1)
    pose, wheels = predict(Pose2D(0.0, 0.0, 0.0), Twist2D(0.5, 0.0), 1.1, 1.2, sent,
                           lagged(0.0, dead))
    assert wheels.v == 0.5 and pose.x == pytest.approx(0.05)   # both seen: nothing new


def test_the_prediction_scales_the_speed_by_the_estimate():
    pose, _ = predict(Pose2D(0.0, 0.0, 0.0), Twist2D(0.5, 1.0), 0.0, 0.2, [], lagged(0.0),
                      (1.2, 0.5))
    theta = 0.5 * 1.0 * 0.2
    radius = 1.2 * 0.5 / 0.5
    assert pose.theta == pytest.approx(theta)
    assert pose.x == pytest.approx(radius * math.sin(theta))


# --- the configuration ---------------------------------------------------------------------

# the ranges are the controller node's (each field's row, core.schema.parameter): the
# node names the filter's under estimator.
BOUNDED = [('actuator_dead_time', 1.0), ('actuator_time_constant', 2.0),
           ('scale_drift', 10.0), ('initial_scale_std', 10.0), ('pose_std', 100.0),
           ('heading_std', 10.0), ('twist_std', 100.0), ('slip_std', 10.0)]


@pytest.mark.parametrize('name, high', BOUNDED)
def test_each_noise_and_time_is_taken_within_its_bounds_and_refused_beyond(name, high):
    for value in (0.0, high):
        assert getattr(EstimatorConfig(**{name: value}), name) == value
    node_name = name if name.startswith('actuator') else f'estimator.{name}'
    refused = ((-1e-9, 'must be >= 0'), (math.nextafter(high, math.inf), f'must be <= {high:g}'),
               (math.nan, 'must be a number'))
    for value, said in refused:
        with pytest.raises(ValueError, match=f"^parameter '{node_name}' {said}, got"):
            EstimatorConfig(**{name: value})


def test_the_gate_the_dead_reckoning_and_the_sources_are_refused_by_name():
    assert EstimatorConfig(gate=1.0).gate == 1.0 and EstimatorConfig(gate=1e3).gate == 1e3
    for gate in (math.nextafter(1.0, 0.0), 1000.5, math.nan):
        with pytest.raises(ValueError, match="^parameter 'estimator.gate' must be"):
            EstimatorConfig(gate=gate)
    assert EstimatorConfig(max_dead_reckoning=1e6).max_dead_reckoning == 1e6
    for bound in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="^parameter 'estimator.max_dead_reckoning' must"):
            EstimatorConfig(max_dead_reckoning=bound)
    with pytest.raises(ValueError, match="^parameter 'speed_source' must be one of odometry, "
                                         "estimate, commanded, got 'wheels'"):
        EstimatorConfig(speed_source='wheels')
    with pytest.raises(ValueError, match="^parameter 'pose_source' must be one of odometry, "
                                         "localization, got 'gps'"):
        EstimatorConfig(pose_source='gps')


def test_the_history_keeps_the_last_states_and_a_pose_older_than_all_of_them_is_dropped():
    from diff_drive_tracking.core.estimation import HISTORY
    f = SpeedScaleFilter(EstimatorConfig(speed_source='estimate'))
    for k in range(HISTORY + 50):
        f.add_odometry(0.02 * k, Pose2D(0.01 * k, 0.0, 0.0), Twist2D(0.5, 0.0))
    assert len(f._history) == HISTORY and f._history[0].t == pytest.approx(0.02 * 50)
    before = f.estimate
    f.add_pose(0.02 * 10, Pose2D(5.0, 5.0, 0.0))     # older than every state kept
    assert f.estimate == before


def test_the_first_odometry_and_the_first_pose_start_with_their_own_variances():
    config = EstimatorConfig(speed_source='estimate', pose_source='odometry')
    f = SpeedScaleFilter(config)
    f.add_odometry(1.0, Pose2D(0.0, 0.0, 0.0), Twist2D(0.5, 0.0), (1e-6, 2e-6, 3e-6),
                   (4e-6, 5e-6))
    first = f._history[0]
    assert np.allclose(np.diag(np.asarray(first.cov))[:3], [1e-6, 2e-6, 3e-6])
    assert np.allclose(first.twist_var, [4e-6, 5e-6]) and first.twist == Twist2D(0.5, 0.0)
    f.add_odometry(1.1, Pose2D(0.05, 0.0, 0.0), Twist2D(0.5, 0.0), (1e-6, 2e-6, 3e-6))
    g = SpeedScaleFilter(config)
    g.add_odometry(1.0, Pose2D(0.0, 0.0, 0.0), Twist2D(0.5, 0.0), (1e-6, 2e-6, 3e-6),
                   (4e-6, 5e-6))
    g.add_odometry(1.1, Pose2D(0.05, 0.0, 0.0), Twist2D(0.5, 0.0))
    # the second pose's own variance against the configured one: another correction
    assert not np.allclose(f._history[-1].cov, g._history[-1].cov)
    fix = SpeedScaleFilter(EstimatorConfig(pose_source='localization'))
    fix.add_pose(1.0, Pose2D(0.0, 0.0, 0.0))
    assert fix._history[0].twist == Twist2D(0.0, 0.0)
    assert np.array_equal(fix._history[0].twist_var, [0.0, 0.0])


def test_a_late_pose_rebuilds_the_states_after_it_with_their_own_twists():
    # odometry every 0.1 s at changing twists; a pose arrives for 0.55 s after the 1.0 s
    # state: the states from 0.6 s on are predicted again, each with the twist it had
    f = SpeedScaleFilter(EstimatorConfig(speed_source='estimate'))
    for k in range(11):
        f.add_odometry(0.1 * k, Pose2D(0.03 * k, 0.0, 0.0), Twist2D(0.2 + 0.05 * k, 0.1 * k),
                       twist_var=(1e-4 * (k + 1), 2e-4 * (k + 1)))
    before = list(f._history)
    base, after = before[5], before[6]
    pose = Pose2D(0.17, 0.01, 0.02)
    f.add_pose(0.55, pose)
    stamps = [e.t for e in f._history]
    assert stamps == [e.t for e in before[:6]] + [0.55] + [e.t for e in before[6:]]
    # from the state before it to the pose: the twist that moved the filter on from there
    state, cov = f._predict(base.state, base.cov, after.twist, after.twist_var, 0.55 - base.t)
    state, cov = f._correct(state, cov, pose, np.array([f.config.pose_std ** 2] * 2 +
                                                       [f.config.heading_std ** 2]))
    assert np.array_equal(f._history[6].state, state)
    for old, new in zip(before[6:], list(f._history)[7:]):
        assert new.twist == old.twist and np.array_equal(new.twist_var, old.twist_var)
    # a second late pose replays the rebuilt states again, with the same twists
    f.add_pose(0.62, Pose2D(0.19, 0.01, 0.02))
    assert [e.t for e in f._history][-5:] == [0.62] + [e.t for e in before[7:]]
    assert np.isfinite(f.estimate.pose.x)


# --- the closed form against the matrix form ----------------------------------------------

def matrix_predict(state, cov, twist, twist_var, dt, drift, slip):
    """Return the prediction in the textbook matrix form (J P J^T + Q, numpy)."""
    x, y, theta, sv, sw = state
    v, w = twist
    mid = theta + 0.5 * sw * w * dt
    c, s = math.cos(mid), math.sin(mid)
    jac = np.eye(5)
    jac[0, 2], jac[1, 2] = -sv * v * dt * s, sv * v * dt * c
    jac[0, 3], jac[1, 3] = v * dt * c, v * dt * s
    jac[0, 4], jac[1, 4] = -sv * v * dt * s * 0.5 * w * dt, sv * v * dt * c * 0.5 * w * dt
    jac[2, 4] = w * dt
    noise_in = np.array([[sv * dt * c, 0.0], [sv * dt * s, 0.0], [0.0, sw * dt],
                         [0.0, 0.0], [0.0, 0.0]])
    q = noise_in @ np.diag(twist_var) @ noise_in.T + np.diag(
        [slip * dt, slip * dt, 0.0, drift * dt, drift * dt])
    return jac @ cov @ jac.T + q


def matrix_correct(state, cov, pose, var):
    """Return the correction in the matrix form (Kalman gain, Joseph form, numpy)."""
    innovation = np.array([pose.x - state[0], pose.y - state[1],
                           wrap_angle(pose.theta - state[2])])
    s_inv = np.linalg.inv(cov[:3, :3] + np.diag(var))
    gain = cov[:, :3] @ s_inv
    keep = np.eye(5)
    keep[:, :3] -= gain
    return (np.asarray(state) + gain @ innovation,
            keep @ cov @ keep.T + gain @ np.diag(var) @ gain.T)


def test_the_closed_form_steps_are_the_matrix_form_to_rounding():
    rng = np.random.default_rng(11)
    for _ in range(200):
        state = np.array([*rng.normal(size=3), *rng.uniform(0.8, 1.2, size=2)])
        root = rng.normal(size=(5, 5)) * rng.uniform(1e-3, 1e-1)
        cov = root @ root.T + 1e-6 * np.eye(5)
        twist, dt = Twist2D(*rng.normal(scale=0.5, size=2)), rng.uniform(0.005, 0.1)
        twist_var = rng.uniform(1e-6, 1e-2, size=2)
        _, moved = predicted(state.tolist(), cov.tolist(), twist, tuple(twist_var), dt,
                             1e-4, 4e-6)
        expected = matrix_predict(state, cov, twist, twist_var, dt, 1e-4, 4e-6)
        assert np.max(np.abs(np.asarray(moved) - expected)) <= 1e-12 * np.max(np.abs(expected))
        pose = Pose2D(*(state[:3] + rng.normal(scale=1e-3, size=3)))
        var = tuple(rng.uniform(1e-6, 1e-3, size=3))
        new, new_cov, jumped = corrected(state.tolist(), cov.tolist(), pose, var, math.inf)
        want, want_cov = matrix_correct(state, cov, pose, var)
        assert not jumped
        assert np.max(np.abs(np.asarray(new) - want)) <= 1e-12
        assert np.max(np.abs(np.asarray(new_cov) - want_cov)) <= \
            1e-12 * np.max(np.abs(want_cov))
