"""The scenario family: seeded, varied, valid; the robust suite and its summary (no ROS)."""

from collections import Counter

from diff_drive_tracking.core.batch import unsupported
from diff_drive_tracking.core.disturbance import ModelUncertainty, PoseKick
from diff_drive_tracking.studies.benchmark import (BenchmarkError, load_suite,
                                                   suite_scenario, summary)
from diff_drive_tracking.studies.family import (family, HELD_OUT_SEED, member, parse_name,
                                                TRAINING_SEED)
import numpy as np
import pytest

COUNT = 60


@pytest.fixture(scope='module')
def held_out():
    return family(COUNT, HELD_OUT_SEED)


def test_a_family_is_the_same_for_the_same_seed_and_another_for_another(held_out):
    again = family(5, HELD_OUT_SEED)
    assert again == held_out[:5]
    training = family(5, TRAINING_SEED)
    assert all(a.trajectory != b.trajectory for a, b in zip(training, again))
    assert member(HELD_OUT_SEED, 3) == held_out[3]


def test_the_held_out_family_varies_what_a_robot_meets(held_out):
    kinds = Counter(type(s.trajectory).__name__ for s in held_out)
    assert set(kinds) == {'Circle', 'FigureEight', 'Line'}
    assert min(kinds.values()) >= 8
    kicks = [e for s in held_out for e in s.disturbances.events if isinstance(e, PoseKick)]
    sizes = [np.hypot(e.x, e.y) for e in kicks]
    assert len(kicks) >= 30 and min(sizes) >= 0.05 and max(sizes) <= 0.3
    assert all(any(isinstance(e, ModelUncertainty) for e in s.disturbances.events)
               for s in held_out)
    localized = [s for s in held_out if s.controller.estimator.pose_source == 'localization']
    dead = [s for s in held_out if s.actuators.dead_time > 0.0]
    late = [s for s in held_out if getattr(s.trajectory, 'phase', 0.0) != 0.0]
    assert len(localized) >= 6 and len(dead) >= 6 and len(late) >= 8
    # the controller is told of none of the lag or the dead time
    assert all(s.controller.estimator.actuator_dead_time == 0.0 for s in held_out)
    # identification while tracking runs one by one; without it half the family vectorizes
    assert sum(unsupported(s.with_settings(actuator_identification=False)) is None
               for s in held_out) >= COUNT // 2


def test_a_late_start_puts_the_robot_where_the_reference_was_before_it_started(held_out):
    lates = [s for s in held_out if getattr(s.trajectory, 'phase', 0.0) != 0.0]
    assert {s.trajectory.direction for s in lates} == {'ccw', 'cw'}
    for late in lates:
        start = late.initial_pose()
        # the reference has run 0.5 to 1.5 s: the robot is where it was then, facing its way
        # (cw turns phi the other way: a positive phase would put the robot ahead)
        behind = abs(late.trajectory.phase) * late.trajectory.period / (2.0 * np.pi)
        assert 0.5 <= behind <= 1.5
        then = late.trajectory.sample(-behind)
        assert (start.x, start.y, start.theta) == pytest.approx(
            (float(then.x), float(then.y), float(then.heading)), abs=1e-12)
        # so the reference is ahead of it along its heading, not beside or behind it
        now = late.trajectory.sample(0.0)
        ahead = np.cos(start.theta) * (float(now.x) - start.x) + \
            np.sin(start.theta) * (float(now.y) - start.y)
        gap = np.hypot(start.x - float(now.x), start.y - float(now.y))
        assert ahead > 0.9 * gap > 0.0


def test_member_names_name_their_seed_and_index():
    assert parse_name('family_7919_012') == (7919, 12)
    assert parse_name('paper_circle') is None
    assert parse_name('family_x_1') is None
    assert suite_scenario('family_7919_012') == member(7919, 12)


def test_the_robust_suite_is_the_held_out_family():
    suite = load_suite('robust')
    # config/benchmark.yaml: family 60, seed 7919, every member in order
    assert suite.scenarios == tuple(f'family_7919_{i:03d}' for i in range(60))


def test_a_suite_that_is_neither_a_list_nor_a_family_is_refused(tmp_path):
    path = tmp_path / 'benchmark.yaml'
    path.write_text('laws: {ff: {}}\nsuites:\n  bad: {family: 0, seed: 3}\n')
    with pytest.raises(BenchmarkError, match=r"suite 'bad' .* give a list of scenario names"):
        load_suite('bad', path)


def test_the_summary_gives_the_median_and_p90_per_law():
    rows = [{'law': 'a', 'rmse_x': 0.003 * k, 'rmse_y': 0.004 * k, 'steady_rmse': 0.001 * k,
             'max_error': 0.01 * k} for k in range(1, 11)]
    rows.append({'law': 'b', 'rmse_x': 0.0, 'rmse_y': 0.0, 'steady_rmse': 0.0,
                 'max_error': 0.0})
    table = summary(rows)
    # rmse = 5 mm x k, k = 1..10: the median is 27.5 mm, the 90th percentile 45.5 mm
    assert table['a']['rmse']['p50'] == pytest.approx(0.0275)
    assert table['a']['rmse']['p90'] == pytest.approx(0.0455)
    assert table['a']['steady_rmse']['p50'] == pytest.approx(0.0055)
    assert table['b']['max_error'] == {'p50': 0.0, 'p90': 0.0}


def test_the_physics_suite_spans_the_bases_it_names_within_their_limits():
    suite = load_suite('physics')
    members = [suite_scenario(name) for name in suite.scenarios]
    assert len(members) >= 30 and suite.scenarios[0] == 'physics_6007_000'
    bases = [s.physics for s in members]
    assert all(b.engine == 'mujoco' for b in bases)
    assert {b.model for b in bases} == {'burger', 'heavy'}
    masses = [b.mass for b in bases]
    assert 1.0 <= min(masses) < 2.0 and 15.0 < max(masses) <= 30.0
    assert all(0.3 <= b.friction <= 1.0 for b in bases)
    slopes = np.degrees([b.slope for b in bases])
    assert slopes.max() <= 5.0 and (slopes > 3.0).sum() >= 5
    assert sum(b.payload > 0.0 for b in bases) >= 5
    assert sum(s.actuators.dead_time > 0.0 for s in members) >= 10
    for s, b in zip(members, bases):
        nominal = s.robot.wheel_radius
        for radius in (b.wheel_radius_left, b.wheel_radius_right):
            assert abs(radius / nominal - 1.0) <= 0.02
        # the torque limit covers the base's need at the acceleration limit uphill, by 1.3
        # at least: its half of the mass on a wheel of the nominal radius
        need = 0.5 * (b.mass + b.payload) * nominal * (
            s.controller.max_linear_acceleration + 9.81 * np.sin(b.slope))
        assert b.torque_limit >= 1.3 * need
        # the reference within the base's limits, with room to correct
        t = np.linspace(0.0, s.duration, 2001)
        reference = s.trajectory.sample(t)
        speed, rate = np.abs(reference.speed), np.abs(reference.angular_rate)
        assert speed.max() <= 0.8 * s.controller.max_linear_speed, s.name
        assert rate.max() <= 0.8 * s.controller.max_angular_speed, s.name
        wheel = (speed + 0.5 * s.robot.track_width * rate) / nominal
        assert wheel.max() <= 0.8 * s.robot.max_wheel_speed, s.name
