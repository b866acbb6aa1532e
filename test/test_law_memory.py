"""The paper law's memory: the speed integrator's start and the integral action, step by step."""

import math

from diff_drive_tracking.core.laws import (control_step, ControllerConfig, Gains, Law,
                                           MeasuredState)
from diff_drive_tracking.core.laws.feedforward_feedback import (FeedforwardFeedback, Memory,
                                                                MOVING)
from diff_drive_tracking.core.model import Pose2D
from diff_drive_tracking.core.trajectories import ReferenceSample
import pytest

DT = 0.02
# unequal axes, so that min(k1, k3) and max(k1, k3) differ: k1 = 9, k3 = 4
GAINS = Gains.from_poles(3.0, 1.0, 2.0, 1.0)
HEADING = 0.6                      # [rad] the reference's direction of travel
SPEED = 0.2                        # [m/s]


def reference(x=0.0, y=0.0, speed=SPEED, heading=HEADING):
    """Return a reference at (x, y) moving at ``speed`` along ``heading``, no acceleration."""
    return ReferenceSample(0.0, x, y, speed * math.cos(heading), speed * math.sin(heading),
                           0.0, 0.0, 0.0, 0.0)


def law(**settings):
    """Return the FF+FB law with the integral action (T_i 4 s) and a wide band."""
    values = {'gains': GAINS, 'integral_time': 4.0, 'integral_band': 1.0,
              'integral_limit': 0.5, 'max_angular_speed': 50.0}
    values.update(settings)
    return FeedforwardFeedback(ControllerConfig(**values))


def robot(dx, dy, speed=SPEED, heading=HEADING):
    """Return the robot at (dx, dy) from the origin, driving ``speed`` along ``heading``."""
    return MeasuredState(Pose2D(dx, dy, heading), speed)


def along_and_across(ex, ey, heading=HEADING):
    """Return the error (ex, ey) in the reference's frame: along and to the left of it."""
    c, s = math.cos(heading), math.sin(heading)
    return ex * c + ey * s, -ex * s + ey * c


def test_start_takes_the_measured_speed_and_heading_and_a_zero_integral():
    memory = law().start(MeasuredState(Pose2D(1.0, 2.0, -0.7), 0.35))
    assert memory == Memory(v_integrated=0.35, integral_along=0.0, integral_cross=0.0,
                            heading=-0.7, saturated=False)


def test_one_step_integrates_the_error_along_and_across_the_reference():
    ex, ey = 0.03, -0.05                     # the reference minus the robot
    measured = robot(-ex, -ey)
    step = law().step(measured, reference(), Memory(SPEED, heading=HEADING), DT)
    along, across = along_and_across(ex, ey)
    assert step.memory.integral_along == pytest.approx(along * DT, rel=1e-12)
    assert step.memory.integral_cross == pytest.approx(across * DT, rel=1e-12)
    assert step.memory.heading == pytest.approx(HEADING, rel=1e-12)
    assert step.memory.v_integrated == step.command.v


def test_the_integral_term_is_ki_times_the_integral_rotated_back_to_odom():
    integral_along, integral_cross = 0.08, -0.03
    memory = Memory(SPEED, integral_along, integral_cross, HEADING)
    measured, ref = robot(0.0, 0.0), reference()
    config = law(integral_band=1e-9).config        # out of band: the integral is only read
    step = FeedforwardFeedback(config).step(measured, ref, memory, DT)
    ki = min(GAINS.k1, GAINS.k3) / 4.0
    c, s = math.cos(HEADING), math.sin(HEADING)
    extra = (ki * (integral_along * c - integral_cross * s),
             ki * (integral_along * s + integral_cross * c))
    expected = control_step(config, measured, ref, SPEED, DT, extra)
    assert step.command == expected.command
    kept = (step.memory.integral_along, step.memory.integral_cross)
    assert kept == (integral_along, integral_cross)
    # and it is not zero: the term moves the command
    assert step.command != control_step(config, measured, ref, SPEED, DT).command


def test_the_integral_gain_is_the_smaller_position_gain_over_the_integral_time():
    assert law().config.integral_gain == pytest.approx(4.0 / 4.0)
    assert law(integral_time=0.0).config.integral_gain == 0.0


def test_the_band_counts_the_error_and_its_rate_over_the_slower_axis_frequency():
    # |e| = 0.01 m, and a speed error of 0.02 m/s over sqrt(min(k1, k3)) = 2 rad/s: 0.01 m
    ex, speed = 0.01, SPEED - 0.02
    measured = robot(-ex * math.cos(HEADING), -ex * math.sin(HEADING), speed)
    memory = Memory(speed, heading=HEADING)
    inside = law(integral_band=0.02 + 1e-12).step(measured, reference(), memory, DT)
    outside = law(integral_band=0.02 - 1e-6).step(measured, reference(), memory, DT)
    assert inside.memory.integral_along == pytest.approx(ex * DT, rel=1e-9)
    assert outside.memory.integral_along == 0.0 and outside.memory.integral_cross == 0.0


def test_the_band_is_inclusive():
    ex, speed = 0.01, SPEED - 0.02
    measured = robot(-ex * math.cos(HEADING), -ex * math.sin(HEADING), speed)
    # the law's own arithmetic for |e| + |e'| / w_n, w_n = sqrt(min(k1, k3)) = 2 exactly
    rate = math.hypot(reference().vx - speed * math.cos(HEADING),
                      reference().vy - speed * math.sin(HEADING))
    band = math.hypot(reference().x - measured.pose.x, reference().y - measured.pose.y) + \
        rate / 2.0
    step = law(integral_band=band).step(measured, reference(), Memory(speed, heading=HEADING),
                                        DT)
    assert step.memory.integral_along != 0.0


def test_a_saturated_last_command_holds_the_integral():
    memory = Memory(SPEED, 0.01, 0.02, HEADING, saturated=True)
    step = law().step(robot(-0.03, 0.01), reference(), memory, DT)
    assert (step.memory.integral_along, step.memory.integral_cross) == (0.01, 0.02)


def test_the_integral_is_bounded_by_the_limit_over_ki():
    bound = 0.5 / 1.0                        # integral_limit / ki
    memory = Memory(SPEED, bound - 1e-4, -(bound - 1e-4), HEADING)
    c, s = math.cos(HEADING), math.sin(HEADING)
    ex, ey = 0.3 * c + 0.3 * s, 0.3 * s - 0.3 * c      # 0.3 m along, 0.3 m to the right
    assert along_and_across(ex, ey) == pytest.approx((0.3, -0.3))
    step = law().step(robot(-ex, -ey), reference(), memory, DT)
    assert step.memory.integral_along == bound
    assert step.memory.integral_cross == -bound


def test_a_reference_at_rest_keeps_the_last_direction_of_travel():
    still = reference(speed=MOVING / 2.0)
    memory = Memory(0.0, heading=-1.2)
    step = law().step(robot(-0.02, 0.0, speed=0.0, heading=0.0), still, memory, DT)
    assert step.memory.heading == -1.2
    along, across = along_and_across(0.02, 0.0, -1.2)
    assert step.memory.integral_along == pytest.approx(along * DT, rel=1e-12)
    assert step.memory.integral_cross == pytest.approx(across * DT, rel=1e-12)


@pytest.mark.parametrize('settings', [{'integral_time': 0.0}, {'law': Law.FF}])
def test_without_the_integral_the_memory_carries_the_integral_unchanged(settings):
    memory = Memory(SPEED, 0.01, -0.02, 0.3)
    measured, ref = robot(-0.03, 0.01), reference()
    step = law(**settings).step(measured, ref, memory, DT)
    config = law(**settings).config
    plain = control_step(config, measured, ref, SPEED, DT)
    assert step.command == plain.command
    assert step.memory == Memory(plain.v_integrated, 0.01, -0.02, 0.3, plain.saturated)


def test_the_memory_says_when_the_command_was_cut_by_a_limit():
    memory = Memory(SPEED, heading=HEADING)
    free = law().step(robot(-0.01, 0.0), reference(), memory, DT)
    cut = law(max_linear_speed=0.1).step(robot(-0.01, 0.0), reference(), memory, DT)
    assert not free.memory.saturated and cut.memory.saturated
    assert cut.command.v == 0.1
