"""The batch runner: N runs at once, each equal to its scalar run (core.batch)."""

from dataclasses import replace

from diff_drive_tracking.boundary.scenario_file import find_scenario, load_scenario
from diff_drive_tracking.core.batch import check_batch, simulate_batch, unsupported
from diff_drive_tracking.core.disturbance import DisturbanceSchedule, PoseKick
from diff_drive_tracking.core.laws import Gains, Law
from diff_drive_tracking.core.scenario import InitialState
from diff_drive_tracking.core.simulation import simulate
import numpy as np
import pytest

TOLERANCE = 1e-9    # [m] the batch against the scalar runner (issue: "within 1e-9 m")
SHIPPED = sorted(p.stem for p in find_scenario('paper_circle').parent.glob('*.yaml'))
VECTORIZED = [name for name in SHIPPED if unsupported(load_scenario(name)) is None]
# the real-base controller identifies its base while it tracks, which runs one by one; with
# that off, its scenarios run vectorized as well
WITHOUT_IDENTIFICATION = [name for name in SHIPPED if unsupported(
    load_scenario(name).with_settings(actuator_identification=False)) is None and
    name not in VECTORIZED]


def assert_same_run(batch, index, scalar):
    log = batch.log
    for name in ('x', 'y', 'theta', 'v_cmd', 'omega_cmd'):
        ours, theirs = getattr(log, name)[index], getattr(scalar.log, name)
        assert np.max(np.abs(ours - theirs)) <= TOLERANCE, name
    assert batch.metrics[index].rmse_x == pytest.approx(scalar.metrics.rmse_x, abs=1e-12)
    assert batch.metrics[index].rmse_y == pytest.approx(scalar.metrics.rmse_y, abs=1e-12)


def test_most_shipped_scenarios_run_vectorized_and_the_others_say_why():
    assert {'paper_circle', 'paper_infinity'} <= set(VECTORIZED)
    assert {'slipping_base', 'line_reverse'} <= set(WITHOUT_IDENTIFICATION)
    for name in set(SHIPPED) - set(VECTORIZED):
        assert unsupported(load_scenario(name))     # a reason, in words
    assert unsupported(load_scenario('line_reverse')) == \
        'identification while tracking (actuator_identification)'


@pytest.mark.parametrize('name', VECTORIZED + WITHOUT_IDENTIFICATION)
def test_a_run_of_the_batch_equals_the_scalar_run(name):
    scenario = load_scenario(name)
    if name in WITHOUT_IDENTIFICATION:
        scenario = scenario.with_settings(actuator_identification=False)
    batch = simulate_batch([scenario])
    assert batch.vectorized
    assert_same_run(batch, 0, simulate(scenario))


def test_runs_differing_in_seed_gains_magnitudes_and_start_each_equal_their_own_run():
    base = load_scenario('paper_circle')
    events = base.disturbances.events
    variants = [
        base,
        replace(base, seed=17),
        replace(base, controller=replace(base.controller, gains=Gains(9.0, 6.0, 1.0, 2.0))),
        replace(base, disturbances=DisturbanceSchedule((
            replace(events[0], linear=-0.1, angular=0.2), events[1],
            replace(events[2], angular=0.3)))),
        replace(base, initial=InitialState(x=1.2, y=-0.1, theta=1.0, speed=0.0)),
        replace(base, disturbances=DisturbanceSchedule((
            events[0], replace(events[1], wheel_radius_scale=0.9), events[2]))),
    ]
    for law in (Law.FF, Law.FB, Law.FF_FB):
        runs = [v.with_law(law) for v in variants]
        batch = simulate_batch(runs)
        assert batch.vectorized
        rmse = [batch.metrics[i].rmse_x for i in range(len(runs))]
        if law is Law.FF:
            # FF ignores the gains: that variant runs as the base does, every other differs
            assert rmse[2] == rmse[0] and len(set(rmse)) == len(runs) - 1
        else:
            assert len(set(rmse)) == len(runs)
        for index, run in enumerate(runs):
            assert_same_run(batch, index, simulate(run))


def test_the_real_base_controller_with_its_filter_varies_per_run_too():
    # the default controller: filter, integral (identification off, which runs one by one)
    base = load_scenario('line_reverse').with_settings(actuator_identification=False)
    runs = [base, replace(base, seed=5,
                          controller=replace(base.controller, gains=Gains(2.0, 3.0, 5.0, 4.0)))]
    batch = simulate_batch(runs)
    for index, run in enumerate(runs):
        assert_same_run(batch, index, simulate(run))


def test_a_scenario_it_cannot_vectorize_runs_one_by_one_and_says_so():
    scenario = replace(load_scenario('paper_circle'), duration=2.0)
    late = replace(scenario, odometry=replace(scenario.odometry, latency=0.004))
    assert 'latency' in unsupported(late)
    batch = simulate_batch([late, replace(late, seed=3)])
    assert not batch.vectorized
    assert_same_run(batch, 1, simulate(replace(late, seed=3)))
    assert batch.run(1).metrics == simulate(replace(late, seed=3)).metrics


def test_a_batch_refuses_runs_that_differ_in_what_it_shares():
    base = load_scenario('paper_circle')
    with pytest.raises(ValueError, match='run 1 differs from run 0 in duration'):
        check_batch([base, replace(base, duration=10.0)])
    with pytest.raises(ValueError, match='in disturbances'):
        check_batch([base, replace(base, disturbances=DisturbanceSchedule())])
    with pytest.raises(ValueError, match='at least one'):
        simulate_batch([])


def test_turned_round_the_batch_brakes_and_turns_as_the_scalar_law_does():
    # the real-base turn gain and reference direction act in these runs (each a kick of
    # a different size at t = 10 s); the batch must take the same branches per run
    base = load_scenario('paper_circle')
    for turn_gain in (5.0, 0.0):
        controller = replace(base.controller, turn_gain=turn_gain, direction='reference')
        runs = [replace(base, controller=controller, disturbances=DisturbanceSchedule(
            base.disturbances.events + (PoseKick(10.0, theta=angle),)))
            for angle in (3.0, -2.0)]
        batch = simulate_batch(runs)
        assert batch.vectorized
        braked = []
        for index, run in enumerate(runs):
            scalar = simulate(run)
            free = simulate(replace(run, controller=replace(controller, direction='free')))
            braked.append(bool(np.any(scalar.log.v_cmd != free.log.v_cmd)))
            assert_same_run(batch, index, scalar)
        if turn_gain == 0.0:
            assert any(braked)     # without the turn gain, the 3 rad turn takes the brake


@pytest.mark.parametrize('law, changed', [
    (Law.MPC, {'position_weight': 300.0, 'heading_weight': 3.0}),
    (Law.RPP, {'desired_linear_vel': 0.3, 'lookahead_time': 2.0}),
])
def test_the_laws_run_step_by_step_equal_their_scalar_runs_to_the_bit(law, changed):
    # their batch form is their scalar step run by run (core/laws/looped.py); the MPC's
    # solves depend only on their data, so runs that share a configuration share nothing
    base = replace(load_scenario('kicked_line').with_law(law).with_settings(
        actuator_identification=False), duration=10.0)  # kick at 8 s
    variants = [base, replace(base, seed=5),
                replace(base, controller=base.controller.with_parameters(**changed))]
    batch = simulate_batch(variants)
    assert batch.vectorized
    assert len({batch.metrics[i].rmse_y for i in range(3)}) == 3
    for index, run in enumerate(variants):
        scalar = simulate(run)
        for name in ('x', 'y', 'theta', 'v_cmd', 'omega_cmd'):
            assert np.array_equal(getattr(batch.log, name)[index], getattr(scalar.log, name))
