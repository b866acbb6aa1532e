"""The peer laws: Kanayama et al. 1990 and pure pursuit, each against a case by hand."""

import math

from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.core.laws import ControllerConfig, Law, make_law, MeasuredState
from diff_drive_tracking.core.laws.kanayama import KanayamaParameters, robot_frame_error
from diff_drive_tracking.core.laws.pure_pursuit import goal_point, pursuit_curvature
from diff_drive_tracking.core.model import DiffDriveGeometry, Pose2D, Twist2D, unicycle_step
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.core.trajectories import ReferenceSample
import pytest

HAND = 1e-6     # the hand computations below carry six decimals
# the widest limits the controller takes: none of them cuts the laws' output below
OPEN = {'max_linear_speed': 20.0, 'max_angular_speed': 50.0,
        'max_linear_acceleration': 50.0,
        'geometry': DiffDriveGeometry(0.05, 0.3)}


def sample(x, y, heading, speed, yaw_rate, t=0.0):
    """Return a reference sample moving at ``speed`` along ``heading``, turning."""
    c, s = math.cos(heading), math.sin(heading)
    a = yaw_rate * speed    # centripetal: omega_r = (vx ay - vy ax) / v^2
    return ReferenceSample(t, x, y, speed * c, speed * s, -a * s, a * c, 0.0, 0.0)


def test_kanayama_one_step_by_hand():
    # robot at (0.2, -0.1) facing 0.5 rad; reference at (1, 0.5) heading 0.3 rad at
    # 0.5 m/s turning at 0.2 rad/s; K = (10, 64, 16), the law's defaults
    reference = sample(1.0, 0.5, 0.3, 0.5, 0.2)
    assert reference.angular_rate == pytest.approx(0.2)
    e_x, e_y, e_th = robot_frame_error(0.2, -0.1, 0.5, reference)
    # e_x = cos(0.5) 0.8 + sin(0.5) 0.6, e_y = -sin(0.5) 0.8 + cos(0.5) 0.6, e_th = -0.2
    assert (e_x, e_y, e_th) == pytest.approx((0.989721, 0.143009, -0.2), abs=HAND)
    law = make_law(ControllerConfig(law=Law.KANAYAMA, **OPEN))
    step = law.step(MeasuredState(Pose2D(0.2, -0.1, 0.5), 0.4), reference,
                    law.start(MeasuredState(Pose2D(0.2, -0.1, 0.5), 0.4)), 1.0)
    # (a step of 1 s: the acceleration limit, 50 m/s^2 at most, lets v reach it)
    # v = 0.5 cos(-0.2) + 10 e_x = 0.4900333 + 9.8972137
    # omega = 0.2 + 0.5 (64 e_y + 16 sin(-0.2)) = 0.2 + 4.5762915 - 1.5893546
    assert step.command.v == pytest.approx(10.387247, abs=HAND)
    assert step.command.omega == pytest.approx(3.186937, abs=HAND)


def test_kanayama_turns_towards_the_heading_when_reversing():
    # backing up along x (heading 0, v_r < 0), the robot turned +0.1 rad too far: the
    # heading term must turn it back (omega < 0), as it does going forward
    law = make_law(ControllerConfig(law=Law.KANAYAMA, **OPEN))
    measured = MeasuredState(Pose2D(0.0, 0.0, 0.1), -0.3)
    forward = ReferenceSample(0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0)
    backward = forward._replace(vx=-0.3, direction=-1.0)    # heading 0, v_r = -0.3
    assert backward.heading == 0.0 and backward.speed == -0.3
    for reference in (forward, backward):
        omega = law.step(measured, reference, law.start(measured), 0.02).command.omega
        # omega = |v_r| kth sin(-0.1) = 0.3 16 (-0.0998334)
        assert omega == pytest.approx(-0.479200, abs=HAND), reference.speed


def test_pure_pursuit_one_step_by_hand():
    # reference at (0.1, 0) moving along x at 0.5 m/s, accelerating to the left at
    # 0.5 m/s^2; lookahead 0.4 s: goal = (0.1 + 0.5 0.4, 0.5 0.5 0.4^2) = (0.3, 0.04)
    reference = ReferenceSample(0.0, 0.1, 0.0, 0.5, 0.0, 0.0, 0.5, 0.0, 0.0)
    config = ControllerConfig(law=Law.PURE_PURSUIT, **OPEN).with_parameters(lookahead_time=0.4)
    assert goal_point(reference, 0.4) == pytest.approx((0.3, 0.04), abs=1e-12)
    # kappa = 2 y_l / L^2 = 0.08 / (0.09 + 0.0016) = 0.873362; omega = 0.5 kappa
    law = make_law(config)
    measured = MeasuredState(Pose2D(0.0, 0.0, 0.0), 0.5)
    command = law.step(measured, reference, law.start(measured), 0.02).command
    assert command.v == 0.5
    assert command.omega == pytest.approx(0.436681, abs=HAND)


def test_the_pursuit_arc_passes_through_the_goal_point():
    # Coulter's arc: tangent to the heading, through the goal point
    pose, goal = Pose2D(0.3, -0.2, 0.7), (1.1, 0.4)
    kappa = pursuit_curvature(*pose, goal, 0.05)
    chord = math.hypot(goal[0] - pose.x, goal[1] - pose.y)
    arc = 2.0 * math.asin(chord * kappa / 2.0) / kappa      # arc length to the goal
    end = unicycle_step(pose, Twist2D(1.0, kappa), arc)
    assert (end.x, end.y) == pytest.approx(goal, abs=1e-9)


@pytest.mark.parametrize('law', [Law.KANAYAMA, Law.PURE_PURSUIT])
def test_the_peers_run_through_the_shared_limits(law):
    # on the real-base defaults the limits apply to every law alike: no command beyond them
    scenario = load_scenario('three_point_turn').with_law(law)
    run = simulate(scenario)
    c = scenario.controller
    assert max(abs(run.log.v_cmd)) <= c.max_linear_speed + 1e-12
    assert max(abs(run.log.omega_cmd)) <= c.max_angular_speed + 1e-12
    left, right = c.geometry.wheel_speeds(Twist2D(run.log.v_cmd, run.log.omega_cmd))
    assert max(max(abs(left)), max(abs(right))) <= c.geometry.max_wheel_speed * (1 + 1e-12)
    assert run.metrics.rmse_position < 0.05


def test_a_scenario_file_selects_a_peer_law_and_its_gains(tmp_path):
    path = tmp_path / 'peer.yaml'
    path.write_text('name: peer\ntrajectory: {type: circle, radius: 1.0, period: 20.0}\n'
                    'duration: 5.0\ncontrol_rate: 50.0\n'
                    'controller: {law: kanayama, kanayama.kx: 3.0, kanayama.ky: 25.0, '
                    'kanayama.kth: 10.0}\n')
    c = load_scenario(path).controller
    assert c.law is Law.KANAYAMA and c.parameters == KanayamaParameters(3.0, 25.0, 10.0)
    with pytest.raises(ValueError, match="'kanayama.kx' must be > 0"):
        c.with_parameters(kx=0.0)
    # a mapping under the law's name says the same; the names of before are refused
    path.write_text(path.read_text().replace(
        'kanayama.kx: 3.0, kanayama.ky: 25.0, kanayama.kth: 10.0',
        'kanayama: {kx: 3.0, ky: 25.0, kth: 10.0}'))
    assert load_scenario(path).controller.parameters == c.parameters
    path.write_text(path.read_text().replace('kanayama: {kx: 3.0, ky: 25.0, kth: 10.0}',
                                             'kanayama_kx: 3.0'))
    with pytest.raises(ValueError, match='kanayama_kx is a name of before; did you mean '
                                         "'kanayama.kx'"):
        load_scenario(path)
    # another law's parameters would not act: refused
    path.write_text(path.read_text().replace('kanayama_kx: 3.0', 'mpc.horizon: 1.0'))
    with pytest.raises(ValueError, match='is a parameter of law mpc, not of kanayama'):
        load_scenario(path)
