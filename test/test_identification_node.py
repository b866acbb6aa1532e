"""
The controller node says what it identified and what the reference asks too much of.

- the dead time and lag in force are in every tracking_error message and on /diagnostics;
- a reference beyond the limits in force is said once, with the numbers, and /diagnostics
  warns;
- the trajectory publisher says that it waits for odometry while ``anchor: robot`` holds
  the reference back.
"""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.nodes.trajectory_publisher import TrajectoryPublisher
from node_harness import Harness
import pytest
from rclpy.parameter import Parameter
from test_faults import make_rig, track  # noqa: F401 (make_rig: a fixture they share)

pytestmark = pytest.mark.ros


def test_the_tracking_error_and_diagnostics_carry_the_dead_time_and_lag_in_force(
        make_rig):  # noqa: F811
    harness, controller = make_rig(actuator_dead_time=0.03, actuator_time_constant=0.07)
    harness.tick(1.0, controller.get_clock())
    track(harness, controller, 1.0, 5)
    error = conv.tracking_error_from_message(harness.errors[-1])
    # a few cycles from rest tell nothing yet: the configured values are in force
    assert (error['actuator_dead_time'], error['actuator_time_constant']) == (0.03, 0.07)
    values = controller.diagnostic_values()
    assert values['actuator_identification'] is True
    assert (values['actuator_dead_time'], values['actuator_time_constant']) == (0.03, 0.07)
    assert values['reference_demand'] == ''


def test_a_reference_beyond_the_speed_limit_is_said_once_and_diagnostics_warn(
        make_rig, capfd):  # noqa: F811
    harness, controller = make_rig(max_linear_speed=0.2)     # the circle runs at 0.314 m/s
    heard = []
    harness.create_subscription(DiagnosticArray, '/diagnostics', heard.append, 10)
    harness.tick(1.0, controller.get_clock())
    capfd.readouterr()
    t = track(harness, controller, 1.0, 10)
    said = [line for line in capfd.readouterr().err.splitlines() if 'reference asks' in line]
    assert len(said) == 1, said
    assert 'the reference asks a speed of 0.314 m/s, beyond the limit of 0.2 m/s' in said[0]
    track(harness, controller, t, 50)     # on past 2 s: a diagnostics period, tracking
    assert not [line for line in capfd.readouterr().err.splitlines() if 'reference asks' in line]
    harness.spin_until(lambda: heard, '/diagnostics')
    status = heard[-1].status[0]
    assert status.level == DiagnosticStatus.WARN
    assert 'beyond the limit of 0.2 m/s' in status.message
    values = {kv.key: kv.value for kv in status.values}
    assert 'speed of 0.314 m/s' in values['reference_demand']


def test_the_trajectory_publisher_says_it_waits_for_odometry_to_anchor(ros_context, capfd):
    harness = Harness(ros_context)
    publisher = harness.add(TrajectoryPublisher(context=ros_context, parameter_overrides=[
        Parameter('use_sim_time', value=True)]))
    harness.tick(1.0, publisher.get_clock())
    harness.tick(1.1, publisher.get_clock())
    harness.spin_for()
    lines = [line for line in capfd.readouterr().err.splitlines()
             if 'waiting for odometry' in line]
    assert len(lines) == 1 and 'on /odom to start the trajectory at the robot' in lines[0]
    publisher.destroy_node()
    harness.destroy_node()
