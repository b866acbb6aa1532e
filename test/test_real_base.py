"""
A base like a real one, and a controller that copes: the core, without ROS.

The base: actuator lag, dead time and acceleration limit; encoder odometry that drifts
under model error; a localization source with latency. The controller: the speed-scale
filter, integral action, latency compensation, curvature-keeping saturation.
"""

from dataclasses import replace
import math
import re

from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.core.defaults import PAPER, REAL_BASE
from diff_drive_tracking.core.disturbance import (DisturbanceSchedule, ModelUncertainty,
                                                  OdometryNoise, PoseKick, VelocityDisturbance)
from diff_drive_tracking.core.estimation import (CommandRecord, EstimatorConfig, predict,
                                                 SpeedScaleFilter)
from diff_drive_tracking.core.laws import control_step, ControllerConfig, Law, MeasuredState
from diff_drive_tracking.core.laws.limits import limit_scale
from diff_drive_tracking.core.metrics import tracking_metrics
from diff_drive_tracking.core.model import DiffDriveGeometry, Pose2D, Twist2D, unicycle_step
from diff_drive_tracking.core.plant import Actuators, wheel_response
from diff_drive_tracking.core.robot import OdometryReading, RobotSpec, SimulatedRobot
from diff_drive_tracking.core.scenario import scenario_from_dict, ScenarioError
from diff_drive_tracking.core.sensors import Localization, OdometrySource
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.core.trajectories import Line
import numpy as np
import pytest

REALISTIC = ('turtlebot_encoders', 'localization_10hz', 'slipping_base')
STEADY_FROM = 10.0       # [s] the steady state starts after the start-up transient
GEOMETRY = DiffDriveGeometry(0.033, 0.160, 6.67)


def steady(result, start=STEADY_FROM):
    log = result.log
    return tracking_metrics(log.t, log.x, log.y, log.theta, log.x_ref, log.y_ref,
                            log.theta_ref, window_start=start)


# --- the base ---------------------------------------------------------------------------

def test_first_order_wheel_lag_is_solved_exactly():
    actuators = Actuators(time_constant=0.05)
    end, mean = wheel_response(0.0, 10.0, 0.05, actuators)
    assert end == pytest.approx(10.0 * (1.0 - math.exp(-1.0)), rel=1e-12)
    # the mean is the integral of the exponential over the step, divided by the step
    assert mean == pytest.approx(10.0 * (1.0 - (1.0 - math.exp(-1.0))), rel=1e-12)


def test_wheel_acceleration_limit_caps_the_change():
    end, mean = wheel_response(0.0, 10.0, 0.01, Actuators(max_wheel_acceleration=20.0))
    assert (end, mean) == pytest.approx((0.2, 0.1))


def spec(**values):
    base = {'geometry': GEOMETRY, 'schedule': DisturbanceSchedule(), 'noise': OdometryNoise(),
            'period': 0.02, 'substeps': 4, 'initial_pose': Pose2D(0.0, 0.0, 0.0),
            'initial_speed': 0.0, 'seed': 0}
    base.update(values)
    return RobotSpec(**base)


def test_dead_time_delays_the_command_by_exactly_that_long():
    robot = SimulatedRobot(spec(actuators=Actuators(dead_time=0.1)))
    robot.command(0.0, Twist2D(0.2, 0.0))
    robot.advance_to(0.1)
    assert robot.state.pose.x == pytest.approx(0.0, abs=1e-15)
    robot.advance_to(0.3)
    assert robot.state.pose.x == pytest.approx(0.2 * 0.2, rel=1e-9)


def run_straight(robot, speed, seconds):
    robot.command(0.0, Twist2D(speed, 0.0))
    readings = []
    for k in range(1, int(round(seconds / robot.spec.period)) + 1):
        robot.advance_to(k * robot.spec.period)
        readings += [r for r in robot.deliveries(robot.t) if isinstance(r, OdometryReading)]
    return readings


def test_encoder_odometry_drifts_by_the_wheel_radius_error():
    # the real wheels are 5 % larger: the base goes 5 % further than its odometry says
    wrong = DisturbanceSchedule((ModelUncertainty(0.0, wheel_radius_scale=1.05),))
    robot = SimulatedRobot(spec(schedule=wrong, odometry=OdometrySource('encoders',
                                                                        'encoders', 4096)))
    last = run_straight(robot, 0.2, 5.0)[-1]
    assert last.truth.pose.x == pytest.approx(1.05 * 0.2 * 5.0, rel=1e-9)
    assert last.pose.x == pytest.approx(0.2 * 5.0, abs=2 * 2 * math.pi * 0.033 / 4096)
    assert last.twist.v == pytest.approx(0.2, rel=0.01)


def test_odometry_stamps_carry_the_clock_offset_and_arrive_after_the_latency():
    robot = SimulatedRobot(spec(odometry=OdometrySource(latency=0.005, clock_offset=-0.003)))
    robot.advance_to(0.02)
    sample = robot.last_sample
    assert (sample.sample_time, sample.stamp, sample.delivery) == pytest.approx(
        (0.02, 0.017, 0.025))
    assert not [r for r in robot.deliveries(0.024) if r is sample]
    robot.advance_to(0.025)
    assert sample in robot.deliveries(0.025)


def test_localization_poses_describe_their_stamp_and_arrive_late():
    loc = Localization(rate=10.0, latency=0.1, position_std=0.0)
    robot = SimulatedRobot(spec(localization=loc))
    robot.command(0.0, Twist2D(0.1, 0.0))
    robot.advance_to(0.35)
    fixes = [r for r in robot.deliveries(0.35) if not isinstance(r, OdometryReading)]
    assert [f.stamp for f in fixes] == pytest.approx([0.0, 0.1, 0.2])
    assert [f.pose.x for f in fixes] == pytest.approx([0.0, 0.01, 0.02])


# --- the controller's parts -------------------------------------------------------------

@pytest.mark.parametrize('scale_v, scale_w', [(0.9, 1.1), (1.1, 0.9), (0.8, 1.2), (1.0, 1.0),
                                              (1.05, 1.05), (0.7, 1.0)])
def test_speed_scale_filter_converges_to_the_true_scales(scale_v, scale_w):
    rng = np.random.default_rng(5)
    flt = SpeedScaleFilter(EstimatorConfig(speed_source='estimate'))
    pose, reported = Pose2D(0.0, 0.0, 0.0), Twist2D(0.15, 0.3)
    true = Twist2D(scale_v * reported.v, scale_w * reported.omega)
    for k in range(1500):     # 30 s at 50 Hz, 3 mm / 3 mrad pose noise
        if k:
            pose = unicycle_step(pose, true, 0.02)
        noisy = Pose2D(pose.x + 0.003 * rng.standard_normal(),
                       pose.y + 0.003 * rng.standard_normal(),
                       pose.theta + 0.003 * rng.standard_normal())
        flt.add_odometry(0.02 * k, noisy, reported, (9e-6, 9e-6, 9e-6), (1e-6, 1e-6))
    estimate = flt.estimate
    assert estimate.scale_v == pytest.approx(scale_v, abs=0.01)
    assert estimate.scale_omega == pytest.approx(scale_w, abs=0.01)
    assert math.hypot(estimate.pose.x - pose.x, estimate.pose.y - pose.y) < 0.003


def test_a_late_pose_is_fused_at_its_own_stamp():
    flt = SpeedScaleFilter(EstimatorConfig(pose_source='localization'))
    flt.add_pose(0.0, Pose2D(0.0, 0.0, 0.0), (1e-6, 1e-6, 1e-6))
    reported = Twist2D(0.1, 0.0)
    for k in range(1, 11):
        flt.add_odometry(0.02 * k, None, reported, twist_var=(1e-6, 1e-6))
    # told at 0.2 s: at 0.1 s the robot was where predicted along x, but 1 cm to the left
    flt.add_pose(0.1, Pose2D(0.01, 0.01, 0.0), (1e-8, 1e-8, 1e-8))
    estimate = flt.estimate
    assert estimate.t == pytest.approx(0.2)
    assert estimate.pose.y == pytest.approx(0.01, abs=1e-3)
    # the twists since 0.1 s are replayed from the corrected state
    assert estimate.pose.x == pytest.approx(0.02, abs=1e-3)


def test_a_pose_beyond_the_gate_resets_the_pose_and_keeps_the_scales():
    flt = SpeedScaleFilter(EstimatorConfig(speed_source='estimate'))
    flt.add_odometry(0.0, Pose2D(0.0, 0.0, 0.0), Twist2D(0.1, 0.0), (1e-6,) * 3, (1e-6,) * 2)
    flt.add_odometry(0.02, Pose2D(0.5, 0.0, 0.0), Twist2D(0.1, 0.0), (1e-6,) * 3, (1e-6,) * 2)
    assert flt.resets == 1 and flt.estimate.pose.x == 0.5
    assert flt.estimate.scale_v == pytest.approx(1.0)


def test_integral_action_removes_a_constant_push():
    scenario = load_scenario('circle_undisturbed')
    push = DisturbanceSchedule((VelocityDisturbance(0.0, 1e9, linear=-0.05),))
    pushed = replace(scenario, disturbances=push, duration=40.0)
    without = steady(simulate(pushed), 30.0)
    with_integral = steady(simulate(pushed.with_settings(integral_time=2.0)), 30.0)
    assert without.rmse_position > 0.003         # eq. (12) alone holds about 4 mm
    assert with_integral.rmse_position < 0.05 * without.rmse_position


def test_latency_compensation_cancels_a_known_dead_time():
    scenario = replace(load_scenario('paper_infinity'), disturbances=DisturbanceSchedule(),
                       noise=OdometryNoise())
    neither = steady(simulate(scenario), 5.0)
    delayed = replace(scenario, actuators=Actuators(dead_time=0.1))
    uncompensated = steady(simulate(delayed), 5.0)
    compensated = steady(simulate(delayed.with_settings(latency_compensation=True,
                                                        actuator_dead_time=0.1)), 5.0)
    assert uncompensated.rmse_position > 2.5 * neither.rmse_position
    assert compensated.rmse_position < 1.15 * neither.rmse_position


def test_curvature_saturation_keeps_the_arc_and_the_integrator_does_not_wind_up():
    config = ControllerConfig(law=Law.FF_FB, saturation='curvature', max_linear_speed=0.22,
                              max_angular_speed=2.84, geometry=GEOMETRY)
    unlimited = replace(config, max_linear_speed=20.0, max_angular_speed=50.0,
                        geometry=DiffDriveGeometry(0.033, 0.160))
    # far behind a fast reference: the law asks for more than the wheels give
    reference = Line(speed=1.0).sample(2.0)
    measured = MeasuredState(Pose2D(0.0, 0.1, 0.3), 0.2)
    v, arcs = 0.2, 0
    for _ in range(50):
        out = control_step(config, measured, reference, v, 0.02)
        wheels = GEOMETRY.wheel_speeds(out.command)
        assert max(abs(w) for w in wheels) <= GEOMETRY.max_wheel_speed + 1e-9
        assert out.saturated
        if abs(v) >= config.min_speed:
            # eq. (16) proper: one factor for both, the curvature is the unsaturated one
            raw = control_step(unlimited, measured, reference, v, 0.02).command
            assert out.command.omega / out.command.v == pytest.approx(raw.omega / raw.v,
                                                                      rel=1e-9)
            arcs += 1
        v = out.v_integrated
        # back-calculation: the integrator is what was sent, never above the limit
        assert v == out.command.v <= 0.22
    assert arcs >= 10


def test_below_the_floor_the_yaw_limit_does_not_cut_the_speed():
    """The guard's heading loop is no arc: omega is clamped alone, the wheels scale both."""
    config = ControllerConfig(law=Law.FF_FB, saturation='curvature', max_linear_speed=0.22,
                              max_angular_speed=1.0, turn_gain=5.0,
                              geometry=DiffDriveGeometry(0.033, 0.160, 100.0))
    reference = Line(speed=0.2).sample(2.0)
    # at rest, 0.4 m beside the reference and turned from it: a fast turn is asked for
    measured = MeasuredState(Pose2D(reference.x, 0.4, 0.0), 0.0)
    out = control_step(config, measured, reference, 0.0, 0.02)
    assert out.command.omega == pytest.approx(-1.0, abs=1e-12)
    assert out.command.v == out.v_integrated == pytest.approx(out.vdot * 0.02, rel=1e-12)
    assert out.command.v > 0.0 and out.saturated
    # the same with wheels that cannot give both: one factor brings them within their limit
    wheels = DiffDriveGeometry(0.033, 0.160, 2.5)
    cut = control_step(replace(config, geometry=wheels), measured, reference, 0.1, 0.02)
    free = control_step(config, measured, reference, 0.1, 0.02)
    assert max(map(abs, wheels.wheel_speeds(cut.command))) == pytest.approx(2.5, rel=1e-12)
    assert cut.command.omega / cut.command.v == pytest.approx(
        free.command.omega / free.command.v, rel=1e-12)


def test_limit_scale_is_one_inside_the_limits():
    assert limit_scale(Twist2D(0.1, 0.5), 0.22, 2.84, GEOMETRY) == 1.0
    assert limit_scale(Twist2D(0.44, 0.0), 0.22, 2.84, GEOMETRY) == pytest.approx(0.5)


def test_prediction_moves_the_pose_along_the_commands_sent_after_the_measurement():
    config = EstimatorConfig(latency_compensation=True, actuator_dead_time=0.05)
    commands = [CommandRecord(0.0, Twist2D(0.2, 0.0)), CommandRecord(0.01, Twist2D(0.4, 0.0))]
    pose, reported = predict(Pose2D(0.0, 0.0, 0.0), Twist2D(0.2, 0.0), 0.0, 0.1, commands,
                             config)
    # 0.2 m/s until 0.06 s, when the second command starts to act, then 0.4 m/s
    assert pose.x == pytest.approx(0.2 * 0.06 + 0.4 * 0.04, rel=1e-9)
    assert reported.v == pytest.approx(0.4)


# --- the defaults on realistic bases ----------------------------------------------------

@pytest.mark.parametrize('name', REALISTIC)
def test_defaults_hold_the_steady_error_within_three_noise_deviations(name):
    scenario = load_scenario(name)
    noise = scenario.localization.position_std if scenario.localization.enabled else \
        scenario.noise.position_std
    m = steady(simulate(scenario))
    assert m.rmse_x <= 3.0 * noise and m.rmse_y <= 3.0 * noise


def test_the_paper_law_loses_where_the_wheels_and_the_pose_disagree():
    scenario = load_scenario('slipping_base')
    plain = steady(simulate(scenario.with_settings(**PAPER)))
    default = steady(simulate(scenario))
    assert plain.rmse_position > 5.0 * default.rmse_position


# --- turned round: the other solution of eqs. (9)-(16), and a standstill with late poses --

def turned_round(name: str, angle: float = 3.0, **controller):
    """Return the run of scenario ``name`` with the robot turned by ``angle`` at t = 10 s."""
    scenario = load_scenario(name)
    kick = DisturbanceSchedule(scenario.disturbances.events + (PoseKick(10.0, theta=angle),))
    return simulate(replace(scenario, disturbances=kick,
                            controller=replace(scenario.controller, **controller))).log


def test_turned_round_the_paper_law_as_written_tracks_the_circle_backwards():
    # X of eq. (9) holds no heading: (v, theta) and (-v, theta + pi) give the same
    # velocity, and the paper's law settles on whichever it is nearer
    log = turned_round('paper_circle')
    later = log.t > 20.0
    assert np.all(log.v_cmd[later] < 0.0)
    assert np.max(np.hypot(log.x - log.x_ref, log.y - log.y_ref)[later]) < 0.01


@pytest.mark.parametrize('angle', [3.0, -2.5, 1.8])
def test_turned_round_with_the_reference_direction_the_robot_drives_forwards_again(angle):
    log = turned_round('paper_circle', angle, direction=REAL_BASE['direction'])
    later = log.t > 20.0
    assert np.all(log.v_cmd[later] > 0.0), \
        f'{np.mean(log.v_cmd[later] < 0.0):.0%} of the commands after 20 s drive backwards'
    assert np.max(np.hypot(log.x - log.x_ref, log.y - log.y_ref)[later]) < 0.01


@pytest.mark.parametrize('angle', [3.0, -2.0])
def test_turned_round_with_late_localization_the_robot_is_back_within_10_s(angle):
    log = turned_round('localization_10hz', angle)
    error = np.hypot(log.x - log.x_ref, log.y - log.y_ref)
    worst = float(error[log.t > 20.0].max())
    assert worst < 0.05, f'{worst:.3f} m from the reference 10 s and more after the turn'
    assert np.all(log.v_cmd[log.t > 20.0] > 0.0)


def test_without_the_turn_gain_late_localization_holds_the_robot_near_a_standstill():
    # the guard's heading loop at rest, |U| / min_speed (about 60 1/s here), is too fast
    # for poses 100 ms late: omega swings between its limits, and the curvature-keeping
    # saturation scales v down to almost zero each period (with the base's 50 ms lag left
    # unknown; identified while tracking, the robot gets going: 0.12 m at most, measured)
    from dataclasses import replace as changed
    base = load_scenario('localization_10hz').controller.estimator
    log = turned_round('localization_10hz', turn_gain=0.0,
                       estimator=changed(base, actuator_identification=False))
    later = log.t > 20.0
    assert np.max(np.hypot(log.x - log.x_ref, log.y - log.y_ref)[later]) > 0.5
    assert np.median(np.abs(log.v_cmd[later])) < 0.05


def test_realistic_scenarios_use_the_real_base_defaults_and_paper_ones_the_paper_law():
    for name in REALISTIC:
        c = load_scenario(name).controller
        expected = (REAL_BASE['speed_source'], REAL_BASE['saturation'])
        assert (c.estimator.speed_source, c.saturation) == expected
    for name in ('paper_circle', 'paper_infinity'):
        c = load_scenario(name).controller
        assert (c.estimator.speed_source, c.estimator.latency_compensation,
                c.integral_time, c.saturation, c.turn_gain, c.direction) == \
            tuple(PAPER.values())


@pytest.mark.parametrize('section, key, value, message', [
    ('odometry', 'pose', 'gps', 'odometry.pose must be one of truth, encoders'),
    ('actuators', 'dead_time', -0.1, 'actuators.dead_time must be in [0, 10] s'),
    ('localization', 'rate', 5000.0, 'localization.rate must be in [0, 1000] Hz'),
    ('controller', 'speed_source', 'gps', 'controller.speed_source must be one of'),
    ('controller', 'integral_time', 0.1, 'controller.integral_time must be 0 (off) or in'),
    ('controller', 'saturation', 'soft', 'controller.saturation must be one of'),
    ('controller', 'direction', 'back', 'controller.direction must be one of'),
    ('controller', 'turn_gain', -5.0, 'controller.turn_gain must be'),
])
def test_a_bad_real_base_key_names_the_key_and_what_is_allowed(section, key, value,
                                                               message):
    data = {'name': 'bad', 'trajectory': {'type': 'line'}, 'duration': 1.0,
            'control_rate': 50.0, section: {key: value}}
    with pytest.raises(ScenarioError, match=re.escape(f"scenario 'bad.yaml': {message}")):
        scenario_from_dict(data, source='bad.yaml')


@pytest.mark.ros    # studies.ablation imports the experiment, which imports ROS messages
def test_ablate_runs_every_variant_and_prints_the_heading(tmp_path):
    from diff_drive_tracking.boundary.scenario_file import find_scenario
    from diff_drive_tracking.studies.ablation import ablate, format_rows, VARIANTS
    text = find_scenario('turned_round').read_text()
    assert 'duration: 60.0' in text   # else the run below is not the 20 s one it claims
    text = text.replace('duration: 60.0', 'duration: 20.0')
    short = tmp_path / 'turned_round.yaml'
    short.write_text(text)
    rows = ablate([str(short)])
    assert [r.variant for r in rows] == [label for label, _ in VARIANTS]
    by_variant = {r.variant: r.overall for r in rows}
    # from the turn at 10 s on the paper's law drives backwards (heading about pi off), the
    # defaults turn about (0.64 and 2.15 rad RMS over the 20 s when written)
    assert by_variant['paper law'].rmse_heading > 2.0 * by_variant['as configured'].rmse_heading
    table = format_rows(rows)
    assert 'heading' in table.splitlines()[1] and len(table.splitlines()) == 2 + len(VARIANTS)
