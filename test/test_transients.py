"""
The integral action and the transients it must not wind up on (no ROS).

A pose that jumps (a kick, a localization correction, a late or turned start) leaves a
large error for a moment. An integral that integrates it winds up and takes tens of
seconds to unwind; the conditional integration of the paper's law with the real-base
defaults (:mod:`..core.laws.feedforward_feedback`, ``integral_band``) integrates only near
the reference, and so still removes the small error a persistent disturbance leaves.
"""

from dataclasses import replace
import math

from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.core.laws import ControllerConfig, FeedforwardFeedback, Law
from diff_drive_tracking.core.laws import MeasuredState
from diff_drive_tracking.core.model import Pose2D
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.core.trajectories import Line
from diff_drive_tracking.studies.benchmark import load_suite, with_gains
from diff_drive_tracking.studies.family import HELD_OUT_SEED, member
import numpy as np
import pytest

KICK = 0.2        # [m] kicked_line's kick, sideways at KICK_TIME
KICK_TIME = 8.0   # [s]
DT = 0.02


def law_with_integral(**changes):
    return FeedforwardFeedback(ControllerConfig(law=Law.FF_FB, integral_time=4.0, **changes))


def on_line(offset_y: float, speed: float = 0.2) -> MeasuredState:
    """Return the robot at the reference's point of a line at t = 5 s, moved by offset_y."""
    reference = Line(speed=speed).sample(5.0)
    return MeasuredState(Pose2D(float(reference.x), float(reference.y) + offset_y, 0.0),
                         speed), reference


@pytest.mark.parametrize('offset, integrates', [(0.005, True), (0.015, True), (0.03, False),
                                                (0.2, False)])
def test_the_integral_integrates_only_within_the_band(offset, integrates):
    law = law_with_integral(integral_band=0.02)
    measured, reference = on_line(offset)
    memory = law.start(measured)
    out = law.step(measured, reference, memory, DT)
    # the error across the track (to the reference's left) is -offset: integrated over DT
    expected = -offset * DT if integrates else 0.0
    assert out.memory.integral_cross == pytest.approx(expected, abs=1e-15)
    assert out.memory.integral_along == pytest.approx(0.0, abs=1e-15)


def test_the_band_counts_the_error_rate_over_the_loop_frequency():
    # 5 mm of error, but closing at 0.05 m/s: 0.005 + 0.05 / 2 = 0.03 > 0.02, not near
    law = law_with_integral(integral_band=0.02)
    measured, reference = on_line(0.005)
    moving_away = MeasuredState(Pose2D(measured.pose.x, measured.pose.y, 0.25),
                                measured.v)
    rate = math.hypot(reference.vx - measured.v * math.cos(0.25),
                      reference.vy - measured.v * math.sin(0.25))
    assert 0.005 + rate / 2.0 > 0.02 > 0.005 + 0.0
    out = law.step(moving_away, reference, law.start(moving_away), DT)
    assert out.memory.integral_cross == 0.0
    out = law.step(measured, reference, law.start(measured), DT)
    assert out.memory.integral_cross != 0.0


def errors(scenario):
    log = simulate(scenario).log
    return log.t, log.x - log.x_ref, log.y - log.y_ref


def test_the_defaults_recover_from_a_kick_without_overshoot_or_windup():
    """Back within 3x the noise 3 s after a 0.2 m kick; overshoot within 1 % of it."""
    scenario = load_scenario('kicked_line')
    noise = scenario.noise.position_std
    t, ex, ey = errors(scenario)
    distance = np.hypot(ex, ey)
    after = t >= KICK_TIME + 3.0
    # measured: 1.07 mm at 3 s (4.1 mm with the paper's 2 rad/s), 0.3 mm after
    assert distance[after].max() <= 3.0 * noise
    # the kick moved the robot to the reference's left (+y): an overshoot is a -y error
    assert ey[t >= KICK_TIME].max() == pytest.approx(KICK, abs=0.01)
    # measured 0.89 mm on this seeded run: within 1 % of the kick (2 mm), where an
    # underdamped loop or a wound-up integral overshoots by several
    assert -ey[t >= KICK_TIME].min() <= 0.01 * KICK


def test_an_unconditional_integral_winds_up_on_the_same_kick():
    """The band is what holds it: without it the kick leaves millimetres for many seconds."""
    scenario = load_scenario('kicked_line')
    free = replace(scenario, controller=replace(scenario.controller, integral_band=100.0))
    steady = {}
    for name, run in (('band', scenario), ('free', free)):
        t, ex, ey = errors(run)
        window = t >= KICK_TIME + 5.0
        steady[name] = float(np.sqrt(np.mean(ex[window] ** 2 + ey[window] ** 2)))
    # measured: 0.33 mm with the band, 1.81 mm without (8.3 mm with the paper's 2 rad/s)
    assert steady['free'] > 3.0 * steady['band']
    assert steady['band'] < 0.0007


def test_the_conditional_integral_still_removes_a_wrong_wheel_radius():
    """What the integral is for: the steady error of wheels 10 % small, with and without."""
    scenario = load_scenario('wrong_wheel_radius')

    def steady(run):
        t, ex, ey = errors(run)
        window = t >= 10.0
        return float(np.sqrt(np.mean(ex[window] ** 2 + ey[window] ** 2)))

    without = steady(replace(scenario,
                             controller=replace(scenario.controller, integral_time=0.0)))
    # measured: 0.24 mm with the integral, 0.43 mm without
    assert steady(scenario) < 0.75 * without


def test_a_start_turned_round_behind_the_path_backs_on_while_it_turns():
    # held-out member 39: a line, the robot at rest 0.26 m off its start, behind it and
    # turned 2.2 rad from its heading; the robust suite's gains, the first 2 s
    scenario = replace(member(HELD_OUT_SEED, 39), duration=2.0)
    run = with_gains(scenario, Law.FF_FB, load_suite('robust').parameters[Law.FF_FB])
    log = simulate(run).log
    t, v = log.t, log.v_cmd
    # it backs towards the path at once while it turns (measured: -0.19 m/s by 0.2 s) and
    # drives forwards by 1 s (0.30 m/s); braked to rest instead, it stood for 1.5 s
    assert v[t < 0.3].min() < -0.15
    assert v[np.searchsorted(t, 1.0)] > 0.25
    assert np.mean(np.abs(v[t < 1.5]) < 0.01) < 0.05     # measured: 1.3 %, braked 96 %


def test_a_start_turned_off_the_path_drives_while_it_turns_at_the_yaw_rate_limit():
    # held-out member 51: a figure-eight, the robot at rest 0.23 m off its start and turned
    # 1 rad; below the divisor's floor curvature saturation once scaled v down with the
    # yaw rate (0.035 m/s at -2.84 rad/s 0.2 s in); now each is clamped alone and only the
    # wheels' limit scales both (docs/robustness.md, section 4)
    scenario = replace(member(HELD_OUT_SEED, 51), duration=1.0)
    run = with_gains(scenario, Law.FF_FB, load_suite('robust').parameters[Law.FF_FB])
    assert run.controller.saturation == 'curvature'
    log = simulate(run).log
    k = np.searchsorted(log.t, 0.2)
    # measured: 0.183 m/s at -2.66 rad/s, the wheels' limit (0.183 + 2.66 * 0.08 = 0.396 m/s)
    assert log.v_cmd[k] > 0.15 and abs(log.omega_cmd[k]) > 2.5
