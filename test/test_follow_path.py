"""The controller follows any nav_msgs/Path on plan: stamped or not, repeated, cancelled."""

from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.core.supervision import Status
from diff_drive_tracking.nodes.controller import Controller
from diff_drive_tracking.studies import harness
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from node_harness import Harness, LATCHED
import pytest
from rclpy.parameter import Parameter

pytestmark = pytest.mark.ros
SPEED = 0.2     # [m/s] along +x


def plan_message(points, *, timed=True, frame_id='odom'):
    """Return a Path along +x: (x, t) pairs, stamped (or all zero), facing +x."""
    path = Path()
    path.header.frame_id = frame_id
    for x, t in points:
        pose = PoseStamped()
        conv.fill_stamp(pose.header.stamp, conv.seconds_to_nanoseconds(t) if timed else 0)
        pose.header.frame_id = frame_id
        pose.pose.position.x = float(x)
        conv.fill_quaternion(pose.pose.orientation, 0.0)
        path.poses.append(pose)
    return path


@pytest.fixture
def path_rig(ros_context):
    harness = Harness(ros_context)
    harness.plan_pub = harness.create_publisher(Path, 'plan', 10)          # volatile
    harness.latched_plan_pub = harness.create_publisher(Path, 'plan', LATCHED)
    controller = harness.add(Controller(context=ros_context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('reference_source', value='path'),
        Parameter('latency_compensation', value=False)]))
    harness.wait_matched(harness.odom_pub)
    harness.wait_matched(harness.plan_pub)
    harness.wait_publishers('cmd_vel')
    yield harness, controller
    controller.destroy_node()
    harness.destroy_node()


def drive(harness, controller, t0, t1, *, x_of_t):
    """Tick from t0 to t1 at 50 Hz with odometry on x_of_t; return the commands sent."""
    sent = len(harness.commands)
    t = t0
    while t < t1 - 1e-9:
        harness.publish_odometry(t, (x_of_t(t), 0.0, 0.0), SPEED)
        harness.spin_until(lambda: controller.input_stamps[0] == pytest.approx(t), 'odometry')
        t = round(t + 0.02, 6)
        harness.tick(t, controller.get_clock())
    return [conv.twist_from_command(m) for m in harness.commands[sent:]]


def test_a_volatile_stamped_plan_is_followed_and_the_same_plan_again_changes_nothing(
        path_rig):
    harness, controller = path_rig
    harness.tick(1.0, controller.get_clock())
    # nothing to follow yet: the controller publishes nothing in timer mode
    assert not harness.commands
    plan = plan_message([(0.0, 1.0), (0.2, 2.0), (0.4, 3.0), (0.6, 4.0)])
    harness.plan_pub.publish(plan)
    harness.spin_until(lambda: controller.plan.active, 'the plan')
    reference = controller.plan.reference
    harness.latched_plan_pub.publish(plan)     # the same plan, now from a latched publisher
    harness.spin_for()
    assert controller.plan.reference is reference
    commands = drive(harness, controller, 1.0, 2.0, x_of_t=lambda t: SPEED * (t - 1.0))
    assert controller.status is Status.TRACKING
    assert commands and max(c.v for c in commands) > 0.1


def test_an_empty_plan_ramps_to_rest_sends_one_zero_and_then_goes_quiet(path_rig):
    harness, controller = path_rig
    harness.tick(1.0, controller.get_clock())
    harness.plan_pub.publish(plan_message([(0.0, 1.0), (1.0, 6.0), (2.0, 11.0)]))
    harness.spin_until(lambda: controller.plan.active, 'the plan')
    drive(harness, controller, 1.0, 2.0, x_of_t=lambda t: SPEED * (t - 1.0))
    harness.plan_pub.publish(Path())
    harness.spin_until(lambda: not controller.plan.active, 'the cancel')
    commands = drive(harness, controller, 2.0, 3.0, x_of_t=lambda t: 0.2)
    speeds = [abs(c.v) for c in commands]
    assert speeds[-1] == 0.0 and all(b <= a + 1e-12 for a, b in zip(speeds, speeds[1:]))
    assert all(c.omega == 0.0 for c in commands)
    # at rest: one zero, then nothing (no stream of zeros to fight teleop)
    quiet = drive(harness, controller, 3.0, 3.5, x_of_t=lambda t: 0.2)
    assert quiet == []


def test_an_untimed_plan_is_timed_and_the_goal_is_reached_then_quiet(path_rig):
    harness, controller = path_rig
    harness.tick(1.0, controller.get_clock())
    harness.plan_pub.publish(plan_message([(0.0, 0.0), (0.3, 0.0), (0.5, 0.0)], timed=False))
    harness.spin_until(lambda: controller.plan.active, 'the plan')
    start, end = controller.plan.span
    assert start == pytest.approx(1.0, abs=0.05) and end - start > 2.0
    reference = controller.plan.reference
    # odometry that follows the reference exactly
    drive(harness, controller, 1.0, end + 2.0,
          x_of_t=lambda t: float(reference.sample(min(t, end)).x))
    assert not controller.plan.active                 # the goal was reached
    assert drive(harness, controller, end + 2.0, end + 2.4,
                 x_of_t=lambda t: float(reference.sample(end).x)) == []


@pytest.mark.parametrize('name', ['line_reverse', 'three_point_turn'])
def test_lockstep_on_the_published_path_tracks_like_the_stream(name, monkeypatch):
    node_parameters = harness.node_parameters

    def following_the_path(*args, **kwargs):
        values = node_parameters(*args, **kwargs)
        values['controller']['reference_source'] = 'path'
        return values

    monkeypatch.setattr(harness, 'node_parameters', following_the_path)
    run = harness.run_in_process(name, timeout=240.0, events_executor=True)
    offline = simulate(load_scenario(name)).metrics
    # the plan is the Path's spline through poses 0.1 s apart, not the analytic curve
    assert run.metrics.rmse_x <= 1.2 * offline.rmse_x + 0.0005
    assert run.metrics.rmse_y <= 1.2 * offline.rmse_y + 0.0005


def test_a_plan_latched_before_the_controller_started_is_heard(ros_context):
    harness = Harness(ros_context)
    latched = harness.create_publisher(Path, 'plan', LATCHED)
    latched.publish(plan_message([(0.0, 1.0), (0.5, 3.0), (1.0, 5.0)]))
    controller = harness.add(Controller(context=ros_context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('reference_source', value='path')]))
    harness.spin_until(lambda: controller.plan.active, 'the latched plan')
    assert controller.plan.span == (1.0, 5.0)
    controller.destroy_node()
    harness.destroy_node()


def test_a_finished_plan_sent_again_or_its_last_piece_leaves_the_robot_at_rest(
        path_rig, capfd):
    """A planner republishes its plan and replans its remaining piece: no motion after."""
    harness, controller = path_rig
    harness.tick(1.0, controller.get_clock())
    plan = plan_message([(0.0, 0.0), (0.3, 0.0), (0.5, 0.0)], timed=False)
    harness.plan_pub.publish(plan)
    harness.spin_until(lambda: controller.plan.active, 'the plan')
    _, end = controller.plan.span
    reference = controller.plan.reference
    drive(harness, controller, 1.0, end + 2.0,
          x_of_t=lambda t: float(reference.sample(min(t, end)).x))
    assert not controller.plan.active                 # the goal was reached
    goal_x = float(reference.sample(end).x)
    piece = plan_message([(0.45, 0.0), (0.5, 0.0)], timed=False)
    t = end + 2.0
    for again in (plan, plan, piece, piece, plan):
        again.header.stamp.sec += 1                   # a republish renews the header stamp
        harness.plan_pub.publish(again)
        assert drive(harness, controller, t, t + 0.3, x_of_t=lambda t: goal_x) == []
        t += 0.3
    assert not controller.plan.active
    log = capfd.readouterr().err
    assert log.count('following a new plan') == 1, log
    assert log.count('goal reached: at rest') == 1 and 'beyond goal_tolerance' not in log
    assert log.count('at the end of the new plan already') == 1


def test_replanning_at_5_hz_from_the_nearest_pose_keeps_the_speed_and_rests_quiet(
        path_rig, capfd):
    """A planner in the loop: every 0.2 s the plan from the pose nearest the robot on."""
    harness, controller = path_rig
    harness.tick(1.0, controller.get_clock())
    xs = [0.05 * k for k in range(21)]                     # 1 m along +x, 5 cm apart
    harness.plan_pub.publish(plan_message([(x, 0.0) for x in xs], timed=False))
    harness.spin_until(lambda: controller.plan.active, 'the plan')
    x, v, t, speeds = 0.0, 0.0, 1.0, []
    rested = None
    for step in range(int(12.0 / 0.02)):
        sent = len(harness.commands)
        harness.publish_odometry(t, (x, 0.0, 0.0), v)
        harness.spin_until(lambda: controller.input_stamps[0] == pytest.approx(t), 'odometry')
        if step % 10 == 0 and step:
            nearest = min(range(len(xs)), key=lambda i: abs(xs[i] - x))
            piece = xs[nearest:] if nearest < len(xs) - 1 else xs[-2:]
            harness.plan_pub.publish(plan_message([(p, 0.0) for p in piece], timed=False))
            harness.spin_for(5)
        t = round(t + 0.02, 6)
        harness.tick(t, controller.get_clock())
        commands = [conv.twist_from_command(m) for m in harness.commands[sent:]]
        if commands:
            v = commands[-1].v          # a kinematic base: it drives the command
            speeds.append(v)
        elif rested is None and not controller.plan.active:
            rested, v = t, 0.0
        x += v * 0.02
    assert rested is not None and rested < 9.0           # at rest after the 1 m, then quiet
    assert x == pytest.approx(1.0, abs=0.01)
    # the time law cruises at path.max_speed (0.2 m/s): no dip and no surge at the replans
    # (measured: 0.198 to 0.200 m/s). The cruise is every command from the first at 0.19
    # m/s to the last, so a dip at a replan, however deep, is inside it
    reached = [i for i, s in enumerate(speeds) if s >= 0.19]
    cruise = speeds[reached[0]:reached[-1] + 1]
    assert len(cruise) > 150
    assert 0.19 <= min(cruise) and max(speeds) < 0.21
    log = capfd.readouterr().err
    assert log.count('following a new plan') == 1 and log.count('goal reached') == 1, log
