"""
Every run-time parameter of the controller, set while it tracks, in every mode.

The matrix is generated from the controller's parameter table
(``core.parameters.controller.specs()``): each parameter that is not read-only gets one
valid value (another value in its range or choices) and one invalid value (below its
range, not a choice, or of the wrong type), so a parameter added later is covered without
a test of its own. Each mode is a running controller on sim time fed by a harness; for
each parameter and value the test sets it through the node's parameter interface (what
``ros2 param set`` calls), runs one control period, and holds:

- the node never raises;
- the invalid value is refused with a reason, and nothing changes (the value, the settings
  and what the tracker runs);
- the valid value is in force after one period: the node's settings are the ones the
  values give, and the tracker's last cycle ran them;
- every command published is finite and within the limits in force.

The valid value is then set back (itself a valid change, checked the same way), so that
every parameter is tried in the mode as the mode defines it.
"""

import math

from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.core.model import Pose2D
from diff_drive_tracking.core.parameters.controller import plan_limits, specs
from diff_drive_tracking.core.supervision import Status
from diff_drive_tracking.core.trajectories import Circle
from diff_drive_tracking.nodes import controller as controller_node
from diff_drive_tracking.nodes.lifecycle_controller import LifecycleController
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Path
from node_harness import Harness
import pytest
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter
from test_follow_path import plan_message

pytestmark = pytest.mark.ros

CIRCLE = Circle(radius=1.0, period=20.0)
PERIOD = 0.02         # [s] the controller's default control period
BEHIND = 0.5          # [s] the robot is this far behind the reference, on its path
PATH_SPEED = 0.2      # [m/s] the stamped plan's speed along +x
WARM_UP = 25          # periods of tracking before the first change

RUNTIME = [spec for spec in specs() if not spec.read_only]

# a parameter whose other value the configuration refuses with another's default (Nav2's
# rule: no reversing while rotating to heading), and the value of that other that allows it
PAIRED = {'rpp.allow_reversing': ('rpp.use_rotate_to_heading', False)}

# each mode: the overrides that make it, and whether it is the managed node
MODES = {
    'stream, timer, speed estimate': {},
    'stream, odometry trigger': {'trigger': 'odometry'},
    'path, timer': {'reference_source': 'path'},
    'path, odometry trigger': {'reference_source': 'path', 'trigger': 'odometry'},
    'speed odometry': {'speed_source': 'odometry'},
    'speed commanded': {'speed_source': 'commanded'},
    'pose localization': {'pose_source': 'localization'},
    'managed, active': {'managed': True},
}


def valid_value(spec, current):
    """Return a value other than ``current`` that the parameter's table allows."""
    if isinstance(spec.default, bool):
        return not current
    if spec.choices:
        return next(choice for choice in spec.choices if choice != current)
    if isinstance(spec.default, float):
        if current != 0.0:
            return current * 0.8      # within every range here: all are from 0 or above
        return min(0.1, spec.maximum / 2.0)
    if isinstance(spec.default, int):
        return current + 1
    return f'{current}_other'


def invalid_value(spec):
    """Return a value the parameter's table refuses."""
    if spec.choices:
        return 'no_such_choice'
    if isinstance(spec.default, bool):
        return 'yes'
    if isinstance(spec.default, (float, int)) and spec.minimum is not None:
        return spec.minimum - 1.0 if isinstance(spec.default, float) else spec.minimum - 1
    if isinstance(spec.default, float):
        return math.nan
    return 42       # a number for a string


def test_the_matrix_covers_every_run_time_parameter_with_a_valid_and_an_invalid_value():
    assert len(RUNTIME) >= 45
    for spec in RUNTIME:
        good, bad = valid_value(spec, spec.default), invalid_value(spec)
        controller_node.parameters.validated(spec, good)
        with pytest.raises(controller_node.ParameterError):
            controller_node.parameters.validated(spec, bad)


class Rig:
    """A controller in one mode, tracking, and the harness that feeds it on sim time."""

    def __init__(self, context, overrides, managed):
        self.harness = Harness(context)
        self.fix_pub = self.harness.create_publisher(PoseWithCovarianceStamped,
                                                     'localization', 10)
        self.plan_pub = self.harness.create_publisher(Path, 'plan', 10)
        cls = LifecycleController if managed else controller_node.Controller
        parameters = [Parameter('use_sim_time', value=True)] + [
            Parameter(name, value=value) for name, value in overrides.items()]
        self.controller = self.harness.add(cls(context=context,
                                               parameter_overrides=parameters))
        if managed:
            assert self.controller.trigger_configure() == TransitionCallbackReturn.SUCCESS
            assert self.controller.trigger_activate() == TransitionCallbackReturn.SUCCESS
        self.follows_path = overrides.get('reference_source') == 'path'
        self.localized = overrides.get('pose_source') == 'localization'
        self.t = 1.0
        harness = self.harness
        harness.wait_matched(harness.odom_pub)
        if self.follows_path:
            harness.wait_matched(self.plan_pub)
        else:
            harness.wait_matched(harness.ref_accel_pub)
        if self.localized:
            harness.wait_matched(self.fix_pub)
        harness.wait_publishers('cmd_vel')
        harness.tick(self.t, self.controller.get_clock())
        if self.follows_path:
            self.plan_pub.publish(plan_message([(PATH_SPEED * k, 1.0 + k) for k in range(60)]))
            harness.spin_until(lambda: self.controller.plan.active, 'the plan')
        else:
            harness.announce(self.controller)

    def robot(self, t):
        """Return the robot's pose and speed at t: on the reference's path, behind it."""
        if self.follows_path:
            return Pose2D(PATH_SPEED * max(t - 1.0 - BEHIND, 0.0), 0.0, 0.0), PATH_SPEED
        ref = CIRCLE.sample(t - BEHIND)
        return Pose2D(float(ref.x), float(ref.y), float(ref.heading)), float(ref.speed)

    def period(self, change=None):
        """
        Feed one period's inputs and let one control period pass; return its commands.

        :param change: called once the odometry is in and before the cycle runs (a
            parameter set lands between the two, as the crash a user met did)
        """
        harness, controller, t = self.harness, self.controller, self.t
        sent = len(harness.commands)
        if not self.follows_path:
            harness.publish_reference(CIRCLE, t)
        pose, speed = self.robot(t)
        if self.localized:
            fix = PoseWithCovarianceStamped()
            conv.fill_pose_with_covariance(fix, stamp_ns=conv.seconds_to_nanoseconds(t),
                                           frame_id='odom', pose=pose,
                                           variance=(1e-4, 1e-4, 1e-4))
            self.fix_pub.publish(fix)
        harness.publish_odometry(t, pose, speed)
        harness.spin_until(lambda: controller.input_stamps[0] == pytest.approx(t), 'odometry')
        if change is not None:
            change()
        self.t = round(t + PERIOD, 6)
        harness.tick(self.t, controller.get_clock())
        return [conv.twist_from_command(m) for m in harness.commands[sent:]]

    def destroy(self):
        self.controller.destroy_node()
        self.harness.destroy_node()


def assert_within_limits(commands, settings):
    for v, omega in commands:
        assert math.isfinite(v) and math.isfinite(omega), (v, omega)
        assert abs(v) <= settings.law.max_linear_speed + 1e-9, (v, settings.law)
        assert abs(omega) <= settings.law.max_angular_speed + 1e-9, (omega, settings.law)


def assert_in_force(controller):
    """Assert that the node runs what its parameter values say (after one period)."""
    settings = controller_node.settings_from(controller._values)
    assert controller.settings == settings
    assert controller.tracker.in_force is controller.settings.law
    assert controller.tracker.timeout == settings.input_timeout
    assert controller.plan.limits == plan_limits(controller._values)
    assert controller.plan.blend_time == controller._values['path.blend_time']


def set_and_check(rig, spec, value, *, valid):
    controller = rig.controller
    before_values, before_settings = dict(controller._values), controller.settings
    results = []
    commands = rig.period(lambda: results.extend(
        controller.set_parameters([Parameter(spec.name, value=value)])))
    result = results[0]
    if controller.settings.trigger == 'odometry':
        # the period's cycle ran on its odometry, before the change, under the limits of
        # then: the next one is the first that can run it
        assert_within_limits(commands, before_settings)
        commands = rig.period()
    assert not controller.failed, controller._failure
    if valid:
        assert result.successful, (spec.name, value, result.reason)
        assert controller.get_parameter(spec.name).value == value
        assert_in_force(controller)
        # tracking goes on through the change, and the period published its command
        assert controller.status is Status.TRACKING, (spec.name, value, controller.status)
        assert commands, (spec.name, value)
    else:
        assert not result.successful and result.reason, (spec.name, value)
        assert controller._values == before_values
        assert controller.settings is before_settings
        assert controller.get_parameter(spec.name).value == before_values[spec.name]
        assert controller.tracker.in_force is before_settings.law
    assert_within_limits(commands, controller.settings)


@pytest.mark.parametrize('mode', list(MODES))
def test_every_run_time_parameter_set_while_tracking_is_refused_or_in_force(ros_context,
                                                                            mode):
    overrides = dict(MODES[mode])
    managed = overrides.pop('managed', False)
    rig = Rig(ros_context, overrides, managed)
    try:
        for _ in range(WARM_UP):
            assert_within_limits(rig.period(), rig.controller.settings)
        assert rig.controller.status is Status.TRACKING, rig.controller.status
        for spec in RUNTIME:
            original = rig.controller._values[spec.name]
            set_and_check(rig, spec, invalid_value(spec), valid=False)
            partner = PAIRED.get(spec.name)
            if partner is not None:
                # valid alone, refused with its partner as it is: valid once that is changed
                set_and_check(rig, spec, valid_value(spec, original), valid=False)
                partner_spec = next(s for s in RUNTIME if s.name == partner[0])
                set_and_check(rig, partner_spec, partner[1], valid=True)
            set_and_check(rig, spec, valid_value(spec, original), valid=True)
            set_and_check(rig, spec, original, valid=True)
            if partner is not None:
                set_and_check(rig, partner_spec, not partner[1], valid=True)
        # back to the mode as it was: still tracking
        for _ in range(WARM_UP):
            assert_within_limits(rig.period(), rig.controller.settings)
        assert rig.controller.status is Status.TRACKING, rig.controller.status
        assert not rig.controller.failed
    finally:
        rig.destroy()
