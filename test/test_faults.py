"""
Faults that once ended in motion or a traceback, each with the outcome it must have.

(The fault matrix of issue 11 grows here.)
"""

from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.core.laws import ControllerConfig, Law, MeasuredState
from diff_drive_tracking.core.model import Pose2D
from diff_drive_tracking.core.supervision import input_status, Status
from diff_drive_tracking.core.tracker import Odometry, Tracker
from diff_drive_tracking.core.trajectories import Circle
from nav_msgs.msg import Odometry as OdometryMsg
import pytest

CIRCLE = Circle(radius=1.0, period=20.0)


def test_odometry_stamped_far_in_the_future_is_not_fresh():
    assert input_status(10.0, 40.0, 10.0, 0.5, None) is Status.FUTURE_ODOMETRY
    assert input_status(10.0, 10.3, 10.0, 0.5, None) is Status.TRACKING
    assert Status.FUTURE_ODOMETRY.commands_zero


@pytest.mark.parametrize('pose', [Pose2D(1e308, 1e308, 0.0), Pose2D(-1.7e308, 1e308, 1.0)])
def test_an_overflowing_state_gives_a_zero_command_and_a_status_not_a_crash(pose):
    tracker = Tracker(ControllerConfig(law=Law.FF_FB), 0.02, 0.5)
    out = tracker.step(1.0, Odometry(1.0, MeasuredState(pose, 0.3)), [CIRCLE.sample(1.0)],
                       None)
    assert out.status is Status.LAW_FAILED and out.command == (0.0, 0.0)
    # and the next good odometry tracks again
    ref = CIRCLE.sample(1.02)
    good = Odometry(1.02, MeasuredState(Pose2D(ref.x, ref.y, float(ref.heading)), 0.3))
    assert tracker.step(1.02, good, [ref], None).status is Status.TRACKING


@pytest.mark.parametrize('quaternion', [(0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 2.0)])
def test_an_orientation_that_is_no_rotation_is_refused(quaternion):
    msg = OdometryMsg()
    q = msg.pose.pose.orientation
    q.x, q.y, q.z, q.w = quaternion
    with pytest.raises(conv.MessageError, match='quaternion norm'):
        conv.pose_from_odometry(msg)


@pytest.fixture
def rig(ros_context):
    from diff_drive_tracking.nodes.controller import Controller
    from node_harness import Harness
    from rclpy.parameter import Parameter
    harness = Harness(ros_context)
    controller = harness.add(Controller(context=ros_context, parameter_overrides=[
        Parameter('use_sim_time', value=True)]))
    harness.wait_matched(harness.odom_pub)
    harness.wait_matched(harness.ref_accel_pub)
    harness.wait_publishers('cmd_vel')
    yield harness, controller
    controller.destroy_node()
    harness.destroy_node()


def track(harness, controller, t0, steps):
    t = t0
    for _ in range(steps):
        ref = harness.publish_reference(CIRCLE, t, t0=t0)
        harness.publish_odometry(t, (ref.x, ref.y, ref.heading), ref.speed)
        harness.spin_until(lambda: controller.input_stamps[0] == pytest.approx(t), 'odometry')
        t = round(t + 0.02, 6)
        harness.tick(t, controller.get_clock())
    return t


@pytest.mark.ros
def test_one_odometry_stamped_30_s_ahead_then_silence_stops_the_robot(rig):
    harness, controller = rig
    harness.tick(1.0, controller.get_clock())
    t = track(harness, controller, 1.0, 5)
    assert controller.status is Status.TRACKING
    ref = harness.publish_reference(CIRCLE, t, t0=1.0)
    harness.publish_odometry(t + 30.0, (ref.x, ref.y, ref.heading), ref.speed)
    harness.spin_until(lambda: controller.input_stamps[0] == pytest.approx(t + 30.0), 'odom')
    harness.tick(round(t + 0.02, 6), controller.get_clock())
    assert controller.status is Status.FUTURE_ODOMETRY
    assert conv.twist_from_command(harness.commands[-1]) == (0.0, 0.0)


@pytest.mark.ros
def test_a_clock_that_jumps_back_clears_the_inputs_and_stops(rig):
    harness, controller = rig
    harness.tick(5.0, controller.get_clock())
    track(harness, controller, 5.0, 5)
    assert controller.status is Status.TRACKING
    harness.set_clock(1.0)        # /clock reset: the time goes back 4 s
    harness.spin_until(lambda: controller.get_clock().now().nanoseconds < 2e9, 'the jump')
    harness.tick(1.02, controller.get_clock())
    assert controller.status is Status.NO_ODOMETRY
    assert conv.twist_from_command(harness.commands[-1]) == (0.0, 0.0)
