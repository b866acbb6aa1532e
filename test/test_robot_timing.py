"""
The simulated base's timing, as properties over its rates, lags and dead times.

A :class:`SimulatedRobot` is driven the way the offline runner and the lockstep simulator
drive it (advance to t_k, take the odometry of t_k, advance to its delivery, send the
command there), with commands that always drive forwards, over runs of up to 10 minutes.
Two properties hold for every draw:

- every command takes effect exactly one dead time after it was sent: the wheel rates of
  each odometry sample are those that the exact solution of the wheels' first-order lag
  gives, with each command switched on at its send time plus the dead time (a switch one
  physics step early or late moves them by far more than the tolerance);
- the base never stands still while it is commanded to move: every sample describes its
  own control instant, and the true pose moves between two samples once a command acts.

Dead times of whole control periods or physics steps are drawn on purpose: their instants
land on sample instants in all but rounding, and the simulator froze on such a one (a
40 ms dead time at 50 Hz stopped the base for good 54.8 s into a run; the first example).
"""

import math
import os

from diff_drive_tracking.core.disturbance import DisturbanceSchedule, OdometryNoise
from diff_drive_tracking.core.model import DiffDriveGeometry, Pose2D, Twist2D
from diff_drive_tracking.core.plant import Actuators
from diff_drive_tracking.core.robot import RobotSpec, SimulatedRobot
from diff_drive_tracking.core.sensors import OdometrySource
from hypothesis import example, given, settings, strategies as st

GEOMETRY = DiffDriveGeometry(0.05, 0.30, 20.0)
RATE_TOLERANCE = 1e-9    # [rad/s] wheel rate against the exact lag solution
SAME_INSTANT = 1e-9      # [s] a sample's time against its control instant
MAX_DURATION = 600.0     # [s] the longest run drawn: 10 minutes
# `make test` runs a fifth of the examples; `make fuzz` (and CI) all of them
EXAMPLES = 60 if os.environ.get('DDT_FUZZ', '') == 'full' else 12


def drive(k):
    """Return the command sent at step k: forwards at all times, both wheels turning on."""
    return Twist2D(0.10 + 0.05 * math.sin(0.37 * k), 0.3 * math.cos(0.23 * k))


@st.composite
def timings(draw):
    """Draw control rate, physics steps per period, dead time, lag, latency and length."""
    rate = draw(st.sampled_from([10.0, 20.0, 25.0, 30.0, 50.0, 100.0, 200.0]))
    substeps = draw(st.integers(1, 10))
    period = 1.0 / rate
    dead_time = draw(st.one_of(
        st.integers(0, 8).map(lambda n: n * period),                   # whole periods
        st.integers(1, 40).map(lambda n: n * period / substeps),       # whole physics steps
        st.integers(0, 200).map(lambda n: n / 1000.0),                 # typed milliseconds
        st.floats(0.0, 0.25)))
    time_constant = draw(st.one_of(st.just(0.0), st.floats(0.005, 0.3)))
    latency = draw(st.one_of(st.just(0.0), st.floats(0.0, 0.5 * period)))
    # long runs at the low rates, so that each example is a few seconds at most
    longest = min(MAX_DURATION, 30000 * period)
    duration = draw(st.floats(1.0, longest))
    return rate, substeps, dead_time, time_constant, latency, duration


class ExactWheels:
    """The wheels' rates from the commands' switch times, solved in closed form."""

    def __init__(self, time_constant):
        self.tau = time_constant
        self.switches = []        # (instant the command acts [s], its wheel targets)
        self.targets = None       # what the wheels follow now: none before the first command
        self.t, self.rates = 0.0, (0.0, 0.0)

    def send(self, effective, command):
        targets = GEOMETRY.limit_wheel_speeds(*GEOMETRY.wheel_speeds(command))
        self.switches.append((effective, targets))

    def at(self, t):
        """Return the wheel rates at t [s] (a command acting at t has not moved them yet)."""
        while self.switches and self.switches[0][0] < t - SAME_INSTANT:
            start, targets = self.switches.pop(0)
            self._hold(start)
            self.targets = targets
        self._hold(t)
        return self.rates

    def _hold(self, t):
        if self.targets is not None and t > self.t:
            if self.tau > 0.0:
                decay = math.exp(-(t - self.t) / self.tau)
                self.rates = tuple(target + (rate - target) * decay
                                   for rate, target in zip(self.rates, self.targets))
            else:
                self.rates = self.targets
        self.t = max(self.t, t)


@settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None)
@given(timings())
@example((50.0, 4, 0.04, 0.0, 0.0, 120.0))       # the run: froze at 54.8 s
@example((50.0, 20, 0.04, 0.1, 0.0, 60.0))       # the same at 1 kHz physics, with a lag
@example((20.0, 4, 0.05, 0.0, 0.0, 60.0))        # two and a half periods at 20 Hz: 49.55 s
def test_every_command_acts_one_dead_time_after_it_was_sent_and_the_base_never_freezes(
        timing):
    rate, substeps, dead_time, time_constant, latency, duration = timing
    period = 1.0 / rate
    spec = RobotSpec(GEOMETRY, DisturbanceSchedule(), OdometryNoise(), period, substeps,
                     Pose2D(0.0, 0.0, 0.0), 0.0, 0,
                     actuators=Actuators(time_constant=time_constant, dead_time=dead_time),
                     odometry=OdometrySource(latency=latency))
    robot = SimulatedRobot(spec)
    exact = ExactWheels(time_constant)
    first_effect = None
    previous = None
    for k in range(int(round(duration * rate)) + 1):
        t = k * period
        robot.advance_to(t)
        sample = robot.last_sample
        assert abs(sample.sample_time - t) <= SAME_INSTANT, \
            f'step {k}: the odometry describes {sample.sample_time!r} s, not {t!r} s'
        expected = exact.at(t)
        for axis in (0, 1):
            assert abs(sample.truth.wheels[axis] - expected[axis]) <= RATE_TOLERANCE, \
                f'step {k} ({t:.6f} s): wheel {axis} at {sample.truth.wheels[axis]!r} rad/s, ' \
                f'the command timing gives {expected[axis]!r}'
        if first_effect is not None and previous is not None and previous[0] >= first_effect:
            moved = math.dist(sample.truth.pose[:2], previous[1][:2])
            assert moved > 0.0, f'step {k} ({t:.6f} s): standing still while commanded'
        previous = (t, sample.truth.pose)
        robot.advance_to(sample.delivery)
        robot.deliveries(sample.delivery)
        robot.command(sample.delivery, drive(k))
        exact.send(sample.delivery + dead_time, drive(k))
        if first_effect is None:
            first_effect = sample.delivery + dead_time
