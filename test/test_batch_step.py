"""One step of each law's array form against its scalar form, over many random states."""

from dataclasses import replace
import math

from diff_drive_tracking.core.laws import (ControllerConfig, Gains, Law, make_law,
                                           MeasuredState, Preview)
from diff_drive_tracking.core.laws import feedforward_feedback as paper
from diff_drive_tracking.core.laws import kanayama, looped, pure_pursuit
from diff_drive_tracking.core.laws.feedforward_feedback import Memory
from diff_drive_tracking.core.laws.kanayama import PeerMemory
from diff_drive_tracking.core.model import DiffDriveGeometry, Pose2D
from diff_drive_tracking.core.trajectories import Circle, FigureEight, ReferenceSample
import numpy as np
import pytest

RUNS = 400
DT = 0.02
SAME = 1e-12
NARROW = DiffDriveGeometry(max_wheel_speed=8.0)   # [rad/s] binds below the speed limits
# the settings whose branches the array form repeats: each a variation of the defaults
SETTINGS = {
    'paper': {},
    'real base': {'integral_time': 4.0, 'integral_band': 0.05, 'saturation': 'curvature',
                  'turn_gain': 5.0, 'direction': 'reference'},
    'tight limits': {'max_linear_speed': 0.3, 'max_angular_speed': 0.8,
                     'max_linear_acceleration': 0.5, 'saturation': 'curvature'},
    'integral, independent limits': {'integral_time': 2.0, 'integral_band': 1.0,
                                     'integral_limit': 0.05},
    'wheel limit': {'saturation': 'curvature', 'direction': 'reference', 'geometry': NARROW},
    # the reference direction's heading loop unclamped, so the way round shows in omega
    'reference direction, wide yaw limit': {'turn_gain': 5.0, 'direction': 'reference',
                                            'max_angular_speed': 50.0},
}


def states(seed):
    """Return RUNS random states around the reference: pose, speed and the law's memory."""
    rng = np.random.default_rng(seed)
    x, y = rng.normal(0.0, 0.4, RUNS), rng.normal(0.0, 0.4, RUNS)
    theta = rng.uniform(-math.pi, math.pi, RUNS)
    v = np.where(rng.uniform(size=RUNS) < 0.2, 0.0, rng.normal(0.0, 0.5, RUNS))
    v_integrated = np.where(rng.uniform(size=RUNS) < 0.5, v, rng.normal(0.0, 0.5, RUNS))
    along, cross = rng.normal(0.0, 0.05, RUNS), rng.normal(0.0, 0.05, RUNS)
    heading = rng.uniform(-math.pi, math.pi, RUNS)
    saturated = rng.uniform(size=RUNS) < 0.3
    return x, y, theta, v, v_integrated, along, cross, heading, saturated


REFERENCES = {
    'circle': Circle().sample(1.3), 'figure eight': FigureEight().sample(2.1),
    'at rest': Circle().sample(0.0)._replace(vx=0.0, vy=0.0, ax=0.0, ay=0.0),
    # moving along one axis only (the other component exactly zero)
    'along x': ReferenceSample(1.0, 0.1, -0.1, 0.25, 0.0, 0.1, 0.0, 0.0, 0.0),
    'along y': ReferenceSample(1.0, 0.1, -0.1, 0.0, -0.3, 0.0, 0.05, 0.0, 0.0),
    # driven in reverse: a negative signed speed
    'reverse': ReferenceSample(1.0, 0.0, 0.1, -0.2, 0.1, 0.0, 0.0, 0.0, 0.0, direction=-1.0),
    # standing still where it was driven in reverse: no velocity to be opposed to
    'reverse at rest': ReferenceSample(1.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                                       direction=-1.0),
}


@pytest.mark.parametrize('reference', list(REFERENCES), ids=list(REFERENCES))
@pytest.mark.parametrize('setting', list(SETTINGS))
@pytest.mark.parametrize('law', [Law.FF, Law.FB, Law.FF_FB])
def test_the_paper_laws_array_step_is_its_scalar_step(law, setting, reference):
    ref = REFERENCES[reference]
    # unequal axes, so that a swapped gain shows
    config = ControllerConfig(law=law, gains=Gains(9.0, 6.0, 4.0, 3.0), **SETTINGS[setting])
    x, y, theta, v, v_int, along, cross, heading, saturated = states(7)
    memory = paper.BatchMemory(v_int.copy(), along.copy(), cross.copy(), heading.copy(),
                               saturated.copy())
    gains = (config.gains.k1, config.gains.k2, config.gains.k3, config.gains.k4)
    out_v, out_omega, out_memory = paper.step_batch(config, gains, x, y, theta, v, ref,
                                                    memory, DT)
    scalar = make_law(config)
    for i in range(RUNS):
        step = scalar.step(MeasuredState(Pose2D(x[i], y[i], theta[i]), v[i]), ref,
                           Memory(v_int[i], along[i], cross[i], heading[i],
                                  bool(saturated[i])), DT)
        assert out_v[i] == pytest.approx(step.command.v, abs=SAME), i
        assert out_omega[i] == pytest.approx(step.command.omega, abs=SAME), i
        assert out_memory.v_integrated[i] == pytest.approx(step.memory.v_integrated, abs=SAME)
        assert out_memory.integral_along[i] == pytest.approx(step.memory.integral_along,
                                                             abs=SAME)
        assert out_memory.integral_cross[i] == pytest.approx(step.memory.integral_cross,
                                                             abs=SAME)
        assert math.remainder(out_memory.heading[i] - step.memory.heading, math.tau) == \
            pytest.approx(0.0, abs=SAME)
        assert bool(out_memory.saturated[i]) == step.memory.saturated, i


def test_the_array_start_is_the_scalar_start():
    x, _, theta, v, *_ = states(3)
    memory = paper.start_batch(x, theta, v)
    scalar = make_law(ControllerConfig())
    for i in range(RUNS):
        start = scalar.start(MeasuredState(Pose2D(x[i], 0.0, theta[i]), v[i]))
        assert (memory.v_integrated[i], memory.integral_along[i], memory.integral_cross[i],
                memory.heading[i], bool(memory.saturated[i])) == tuple(start)
    assert memory.saturated.dtype == bool     # negated (~) by the step: no float zeros
    peer = kanayama.start_peer_batch(x, theta, v)
    assert np.array_equal(peer.v, v) and not peer.saturated.any()
    assert peer.saturated.dtype == bool


@pytest.mark.parametrize('reference', list(REFERENCES), ids=list(REFERENCES))
@pytest.mark.parametrize('saturation', ['independent', 'curvature', 'curvature, wheels'])
@pytest.mark.parametrize('law', [Law.KANAYAMA, Law.PURE_PURSUIT])
def test_the_peer_laws_array_step_is_their_scalar_step(law, saturation, reference):
    ref = REFERENCES[reference]
    geometry = NARROW if saturation.endswith('wheels') else DiffDriveGeometry()
    own = {Law.KANAYAMA: {'kx': 3.0, 'ky': 20.0, 'kth': 7.0},
           Law.PURE_PURSUIT: {'lookahead_time': 0.7, 'min_lookahead': 0.1}}[law]
    config = ControllerConfig(law=law, saturation=saturation.split(',')[0], geometry=geometry,
                              max_linear_speed=0.5,
                              max_angular_speed=1.5).with_parameters(**own)
    x, y, theta, v, v_sent, *_ = states(11)
    memory = kanayama.BatchPeerMemory(v_sent.copy(), np.zeros(RUNS, bool))
    if law == Law.KANAYAMA:
        gains = (config.parameters.kx, config.parameters.ky, config.parameters.kth)
        out_v, out_omega, out_memory = kanayama.step_batch(config, gains, x, y, theta, v, ref,
                                                           memory, DT)
    else:
        out_v, out_omega, out_memory = pure_pursuit.step_batch(
            config, (config.parameters.lookahead_time,), x, y, theta, v, ref, memory, DT)
    np.testing.assert_array_equal(out_memory.v, out_v)     # the speed sent, remembered
    scalar = make_law(config)
    for i in range(RUNS):
        step = scalar.step(MeasuredState(Pose2D(x[i], y[i], theta[i]), v[i]), ref,
                           PeerMemory(v_sent[i]), DT)
        assert out_v[i] == pytest.approx(step.command.v, abs=SAME), i
        assert out_omega[i] == pytest.approx(step.command.omega, abs=SAME), i
        assert bool(out_memory.saturated[i]) == step.memory.saturated, i


def test_per_run_gains_are_each_runs_own():
    """The gains of a batch may differ per run: run i is the scalar law with gains i."""
    ref = Circle().sample(0.7)
    x, y, theta, v, v_int, *_ = states(5)
    k = np.linspace(1.0, 16.0, RUNS)
    config = ControllerConfig(max_angular_speed=50.0, max_linear_speed=20.0,
                              max_linear_acceleration=50.0)
    memory = paper.start_batch(x, theta, v_int)
    out_v, out_omega, _ = paper.step_batch(config, (k, 2.0 * np.sqrt(k), k / 2.0, np.sqrt(k)),
                                           x, y, theta, v, ref, memory, DT)
    for i in range(0, RUNS, 7):
        gains = Gains(k[i], 2.0 * math.sqrt(k[i]), k[i] / 2.0, math.sqrt(k[i]))
        step = make_law(replace(config, gains=gains)).step(
            MeasuredState(Pose2D(x[i], y[i], theta[i]), v[i]), ref,
            Memory(v_int[i], heading=theta[i]), DT)
        assert (out_v[i], out_omega[i]) == pytest.approx(tuple(step.command), abs=SAME)


@pytest.mark.parametrize('law, names, values', [
    (Law.MPC, ('position_weight', 'heading_weight', 'yaw_rate_weight'),
     ((100.0, 9000.0, 500.0), (1.0, 0.5, 5.0), (1.0, 0.2, 2.0))),
    (Law.RPP, ('desired_linear_vel', 'lookahead_time', 'min_lookahead_dist'),
     ((0.5, 0.2, 0.3), (1.5, 3.0, 0.5), (0.3, 0.1, 0.6))),
])
def test_a_scalar_law_run_by_run_is_each_runs_own_scalar_step(law, names, values):
    # looped.step_batch: every run its own parameters and memory, the scalar call each
    circle = Circle(radius=1.0, period=30.0)
    preview = Preview(circle.sample, 0.0, 60.0)
    reference = ReferenceSample(*map(float, circle.sample(5.0)))
    x = np.array([reference.x + 0.05, reference.x - 0.1, math.nan])
    y = np.array([reference.y, reference.y + 0.2, reference.y])
    theta = np.array([reference.heading, reference.heading + 0.4, 0.0])
    v = np.array([0.1, 0.0, 0.2])
    gains = tuple(np.array(column) for column in values)
    memory = looped.start_batch(x, theta, v)
    assert list(memory.runs) == [None] * 3 and np.array_equal(memory.v, v)
    base = ControllerConfig(law=law)
    out_v, out_omega, stepped = looped.step_batch(base, names, gains, x, y, theta, v,
                                                  reference, memory, DT, preview)
    for i in range(2):
        scalar = make_law(base.with_parameters(**{n: float(g[i]) for n, g in zip(names, gains)}))
        measured = MeasuredState(Pose2D(float(x[i]), float(y[i]), float(theta[i])),
                                 float(v[i]))
        one = scalar.step(measured, reference, scalar.start(measured), DT, preview)
        assert (out_v[i], out_omega[i]) == tuple(one.command)
        assert stepped.v[i] == one.command.v and stepped.runs[i] is not None
    assert (out_v[0], out_omega[0]) != (out_v[1], out_omega[1])
    # a run whose state is not finite fails alone: NaN out, its memory to start afresh
    assert math.isnan(out_v[2]) and math.isnan(out_omega[2]) and stepped.runs[2] is None
    assert stepped.v[2] == 0.0
    # the next step goes on from each run's own memory
    again = looped.step_batch(base, names, gains, x, y, theta, v, reference, stepped, DT,
                              preview)
    i = 0
    scalar = make_law(base.with_parameters(**{n: float(g[i]) for n, g in zip(names, gains)}))
    measured = MeasuredState(Pose2D(float(x[i]), float(y[i]), float(theta[i])), float(v[i]))
    first = scalar.step(measured, reference, scalar.start(measured), DT, preview)
    second = scalar.step(measured, reference, first.memory, DT, preview)
    assert (again[0][0], again[1][0]) == tuple(second.command)


@pytest.mark.parametrize('law', [Law.FB, Law.FF_FB])
def test_the_reference_directions_exact_ties_are_its_scalar_steps(law):
    # backing, facing +x: U straight along the heading (the reference ahead on the robot's
    # line, leaving along -x: no side to prefer), and a reference leaving square to the
    # heading (no sense to oppose): the zeros the reference direction's tests meet
    config = ControllerConfig(law=law, gains=Gains(9.0, 6.0, 4.0, 3.0), turn_gain=5.0,
                              direction='reference', max_angular_speed=50.0)
    gains = (config.gains.k1, config.gains.k2, config.gains.k3, config.gains.k4)
    scalar = make_law(config)
    for ref in (ReferenceSample(1.0, 0.5, 0.0, -0.2, 0.0, 0.0, 0.0, 0.0, 0.0),
                ReferenceSample(1.0, 0.0, 0.3, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0)):
        zero = np.zeros(1)
        memory = paper.BatchMemory(np.full(1, -0.1), zero, zero, zero, np.zeros(1, bool))
        out_v, out_omega, _ = paper.step_batch(config, gains, zero, zero, zero,
                                               np.full(1, -0.1), ref, memory, DT)
        step = scalar.step(MeasuredState(Pose2D(0.0, 0.0, 0.0), -0.1), ref,
                           Memory(-0.1, 0.0, 0.0, 0.0, False), DT)
        assert out_v[0] == pytest.approx(step.command.v, abs=SAME)
        assert out_omega[0] == pytest.approx(step.command.omega, abs=SAME)
