"""The three nodes in one process: safety behaviour, parameters, and the lockstep loop."""

from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.core.laws import Gains, Law
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.core.supervision import Status
from diff_drive_tracking.core.trajectories import Circle
from diff_drive_tracking.nodes.controller import Controller
from diff_drive_tracking.nodes.parameters import ParameterError
from diff_drive_tracking.nodes.simulator import Simulator
from diff_drive_tracking.nodes.trajectory_publisher import TrajectoryPublisher
from diff_drive_tracking.studies.harness import run_in_process
from nav_msgs.msg import Odometry, Path
from node_harness import Harness, LATCHED
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from shortened import short_scenario
from std_srvs.srv import Trigger

pytestmark = pytest.mark.ros
SAME = 1e-9   # [m] lockstep against offline: the same arithmetic (measured: below 1e-14)
CIRCLE = Circle(radius=1.0, period=20.0)


def sim_time(**values):
    return [Parameter('use_sim_time', value=True)] + \
        [Parameter(k, value=v) for k, v in values.items()]


def feed(harness, controller, t, *, t0=0.0, end=None):
    """Publish reference and odometry (on the reference) at t; wait until both arrived."""
    ref = harness.publish_reference(CIRCLE, t if end is None else min(t, end), t0=t0)
    harness.publish_odometry(t, (ref.x, ref.y, ref.heading), ref.speed)
    expected = (t, t if end is None else min(t, end))
    harness.spin_until(lambda: controller.input_stamps == pytest.approx(expected), 'inputs')


def last_command(harness):
    return conv.twist_from_command(harness.commands[-1])


@pytest.fixture
def controller_rig(ros_context):
    harness = Harness(ros_context)
    controller = harness.add(Controller(context=ros_context, parameter_overrides=sim_time(
        control_rate=50.0, input_timeout=0.5)))
    harness.wait_matched(harness.odom_pub)
    harness.wait_matched(harness.ref_accel_pub)
    harness.wait_publishers('cmd_vel', 'tracking_error')
    harness.announce(controller)
    yield harness, controller
    controller.destroy_node()
    harness.destroy_node()


def test_controller_commands_zero_until_it_has_odometry(controller_rig):
    harness, controller = controller_rig
    harness.tick(1.0, controller.get_clock())
    harness.tick(1.02, controller.get_clock())
    assert controller.status is Status.NO_ODOMETRY
    assert harness.commands and last_command(harness) == (0.0, 0.0)


def test_controller_tracks_then_stops_when_odometry_goes_stale(controller_rig):
    harness, controller = controller_rig
    harness.tick(1.0, controller.get_clock())
    for k in range(5):
        t = 1.0 + 0.02 * k
        feed(harness, controller, t, t0=1.0)
        harness.tick(t + 0.02, controller.get_clock())
    assert controller.status is Status.TRACKING
    assert last_command(harness).v == pytest.approx(CIRCLE.sample(0).speed, rel=1e-3)
    assert harness.errors, 'no tracking error published'
    assert conv.tracking_error_from_message(harness.errors[-1])['rmse_x'] < 1e-6
    harness.tick(1.7, controller.get_clock())   # 0.6 s without odometry > input_timeout
    assert controller.status is Status.STALE_ODOMETRY
    assert last_command(harness) == (0.0, 0.0)


def test_controller_ignores_nan_odometry_and_stays_safe(controller_rig):
    harness, controller = controller_rig
    harness.tick(1.0, controller.get_clock())
    harness.publish_reference(CIRCLE, 1.0)
    harness.publish_odometry(1.0, (float('nan'), 0.0, 0.0), 0.3)
    harness.tick(1.02, controller.get_clock())
    assert controller.status is Status.NO_ODOMETRY
    assert last_command(harness) == (0.0, 0.0)


def test_controller_ramps_to_rest_after_the_path_ends(controller_rig):
    harness, controller = controller_rig
    harness.publish_path(1.0, 1.1)
    harness.tick(1.0, controller.get_clock())
    t = 1.0
    speeds = []
    while t < 1.6:
        feed(harness, controller, t, t0=1.0, end=1.1)
        t = round(t + 0.02, 6)
        harness.tick(t, controller.get_clock())
        speeds.append(last_command(harness).v)
    assert controller.status is Status.FINISHED
    assert speeds[-1] == 0.0 and max(speeds) > 0.3
    assert all(b <= a + 1e-12 for a, b in zip(speeds[6:], speeds[7:]))


def test_controller_holds_still_before_the_path_starts(controller_rig):
    harness, controller = controller_rig
    harness.publish_path(2.0, 5.0)
    harness.tick(1.0, controller.get_clock())
    for k in range(3):
        t = round(1.9 + 0.02 * k, 6)
        feed(harness, controller, t, t0=2.0)
        harness.tick(round(t + 0.02, 6), controller.get_clock())
    # odometry at 1.9 and 1.92 s is before the start: no reference to follow yet
    assert controller.status is Status.NOT_STARTED
    assert last_command(harness) == (0.0, 0.0)
    feed(harness, controller, 2.0, t0=2.0)
    harness.tick(2.02, controller.get_clock())
    assert controller.status is Status.TRACKING and last_command(harness).v > 0.3


def test_run_time_parameter_changes_are_validated_and_refused_ones_keep_the_old_value(
        controller_rig):
    _, controller = controller_rig
    # outside the descriptor's range: rcl refuses it; on its edge but strict: the node does
    refused = controller.set_parameters([Parameter('k1', value=-1.0)])[0]
    assert not refused.successful and 'k1 out of range' in refused.reason
    refused = controller.set_parameters([Parameter('k1', value=0.0)])[0]
    assert not refused.successful and "parameter 'k1' must be > 0, got 0.0" in refused.reason
    assert controller.get_parameter('k1').value == 4.0
    refused = controller.set_parameters([Parameter('law', value='pid')])[0]
    assert not refused.successful and 'ff, fb, ff_fb' in refused.reason
    assert controller.get_parameter('law').value == 'ff_fb'
    accepted = controller.set_parameters([Parameter('law', value='fb'),
                                          Parameter('natural_frequency_x', value=3)])
    assert all(r.successful for r in accepted)
    assert controller.tracker.config.law is Law.FB
    assert controller.tracker.config.gains.k1 == pytest.approx(9.0)
    read_only = controller.set_parameters([Parameter('control_rate', value=10.0)])[0]
    assert not read_only.successful


def test_each_descriptor_carries_its_type_and_range_as_rclpy_reports_it(ros_context):
    from diff_drive_tracking.core.parameters import SCHEMAS
    from rcl_interfaces.msg import ParameterType
    controller = Controller(context=ros_context,
                            parameter_overrides=[Parameter('k1', value=3)])
    try:
        k1 = controller.describe_parameter('k1')
        assert (k1.type, k1.dynamic_typing) == (ParameterType.PARAMETER_DOUBLE, False)
        assert [(r.from_value, r.to_value, r.step) for r in k1.floating_point_range] == \
            [(0.0, 1e4, 0.0)]
        assert controller.get_parameter('k1').value == 3.0   # -p k1:=3 means 3.0
        length = controller.describe_parameter('driven_path_length')
        assert length.type == ParameterType.PARAMETER_INTEGER
        assert [(r.from_value, r.to_value) for r in length.integer_range] == [(1, 100_000)]
        for spec in SCHEMAS['controller']:
            described = controller.describe_parameter(spec.name)
            assert not described.dynamic_typing, spec.name
            ranged = list(described.floating_point_range) + list(described.integer_range)
            numeric = type(spec.default) in (int, float)
            assert len(ranged) == (numeric and spec.minimum is not None), spec.name
            for bounds in ranged:
                assert (bounds.from_value, bounds.to_value) == (spec.minimum, spec.maximum)
    finally:
        controller.destroy_node()


@pytest.mark.parametrize('name, value, message', [
    ('law', 'pid', "parameter 'law' must be one of ff, fb, ff_fb, kanayama, pure_pursuit, "
                   "mpc, rpp, got 'pid'"),
    ('k2', -3.0, "parameter 'k2' must be > 0, got -3.0"),
    ('input_timeout', 'soon', "parameter 'input_timeout' must be of type float"),
])
def test_invalid_parameters_are_refused_at_start_up(ros_context, name, value, message):
    with pytest.raises(ParameterError) as caught:
        Controller(context=ros_context, parameter_overrides=[Parameter(name, value=value)])
    assert str(caught.value).startswith(message)


def test_integer_for_a_float_parameter_is_accepted(ros_context):
    node = Controller(context=ros_context, parameter_overrides=[
        Parameter('gain_source', value='gains'), Parameter('k1', value=3)])
    k1 = node.settings.law.gains.k1
    assert k1 == 3.0 and isinstance(k1, float)
    node.destroy_node()


def test_gain_source_lqr_takes_k_from_the_weights(ros_context):
    node = Controller(context=ros_context, parameter_overrides=[
        Parameter('gain_source', value='lqr'), Parameter('lqr_q_position_x', value=16.0),
        Parameter('lqr_q_velocity_x', value=1.0), Parameter('lqr_r_y', value=4.0)])
    gains = node.settings.law.gains
    node.destroy_node()
    assert gains == Gains.from_lqr(16.0, 1.0, 1.0, 4.0, 0.0, 4.0)
    assert (gains.k1, gains.k2, gains.k3) == (4.0, 3.0, 1.0)


def test_simulator_stops_the_robot_when_commands_stop_and_reset_puts_it_back(ros_context):
    harness = Harness(ros_context)
    sim = harness.add(Simulator(context=ros_context, parameter_overrides=sim_time(
        physics_rate=100.0, odom_rate=50.0, cmd_timeout=0.2, initial_x=1.0)))
    harness.wait_matched(harness.cmd_pub, 'simulator')
    harness.wait_publishers('odom')
    harness.tick(1.0, sim.get_clock())
    cmd = conv.Twist2D(0.5, 0.0)
    msg = harness.cmd_pub.msg_type()
    conv.fill_command(msg, cmd)
    harness.cmd_pub.publish(msg)
    harness.spin_for()
    t = 1.0
    while t < 1.6:
        t = round(t + 0.01, 6)
        harness.tick(t, sim.get_clock())
    # moved for about cmd_timeout (0.2 s at 0.5 m/s), then stopped
    assert sim.pose.x == pytest.approx(1.1, abs=0.011)
    assert sim.twist == (0.0, 0.0)
    odom = harness.odometry[-1]
    assert (odom.header.frame_id, odom.child_frame_id) == ('odom', 'base_link')
    client = harness.create_client(Trigger, 'simulator/reset')
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(Trigger.Request())
    harness.spin_until(future.done, 'the reset answer')
    assert future.result().success and sim.pose == (1.0, 0.0, 0.0)
    sim.destroy_node()
    harness.destroy_node()


def test_lockstep_needs_stamped_commands(ros_context):
    with pytest.raises(ParameterError, match='needs cmd_vel_stamped: true'):
        Simulator(context=ros_context, parameter_overrides=[Parameter('lockstep', value=True)])


def test_late_subscriber_gets_the_latched_path(ros_context):
    harness = Harness(ros_context)
    publisher = harness.add(TrajectoryPublisher(context=ros_context, parameter_overrides=sim_time(
        duration=5.0, path_period=0.5, anchor='fixed')))
    harness.tick(2.0, publisher.get_clock())
    harness.spin_for()
    late = Node('late_subscriber', context=ros_context)
    paths = []
    late.create_subscription(Path, 'reference/path', paths.append, LATCHED)
    harness.add(late)
    harness.spin_until(lambda: paths, 'the latched path')
    path = paths[0]
    assert len(path.poses) == 11 and path.header.frame_id == 'odom'
    assert conv.path_span_seconds(path) == pytest.approx((2.0, 7.0))
    late.destroy_node()
    publisher.destroy_node()
    harness.destroy_node()


def assert_the_offline_run(node, scenario):
    """Assert that a lockstep run through the nodes is the offline run of ``scenario``."""
    offline = simulate(scenario).metrics
    assert node.metrics.samples == offline.samples
    for field, value in offline.as_dict().items():
        assert getattr(node.metrics, field) == pytest.approx(value, abs=SAME), field


# pure pursuit, the MPC and RPP look ahead on what the node received: tested below
@pytest.mark.parametrize('law', [law for law in Law
                                 if law not in (Law.PURE_PURSUIT, Law.MPC, Law.RPP)])
def test_lockstep_nodes_are_the_offline_run(law, tmp_path):
    path = short_scenario(tmp_path, 'paper_circle', 8.0)
    node = run_in_process(path, law=law, timeout=240.0)
    assert_the_offline_run(node, load_scenario(path).with_law(law))


def test_a_run_at_its_own_log_level_leaves_the_process_at_its_level(tmp_path):
    """--log-level is process-wide: a quiet run must not silence the caller's nodes after."""
    import rclpy.logging
    before = rclpy.logging.get_logger_level('')
    run_in_process(short_scenario(tmp_path, 'paper_circle', 1.0), log_level='error')
    assert rclpy.logging.get_logger_level('') == before != rclpy.logging.LoggingSeverity.ERROR


def test_lockstep_pure_pursuit_is_the_offline_run_but_for_the_reference_jerk(tmp_path):
    """
    Through the nodes, pure pursuit's goal point lacks the jerk term.

    It is the reference shifted by the look-ahead time, a Taylor series to the jerk offline
    (the trajectory's exact derivatives); the reference stream carries pose, twist and
    acceleration, no jerk. Measured over these 8 s: rmse_x 0.47 % and rmse_y 1.19 % below
    the offline run's; bound 2.4 %.
    """
    path = short_scenario(tmp_path, 'paper_circle', 8.0)
    node = run_in_process(path, law=Law.PURE_PURSUIT, timeout=240.0)
    offline = simulate(load_scenario(path).with_law(Law.PURE_PURSUIT)).metrics
    assert node.metrics.samples == offline.samples
    for axis in ('rmse_x', 'rmse_y'):
        ours, theirs = getattr(node.metrics, axis), getattr(offline, axis)
        assert ours != theirs and ours == pytest.approx(theirs, rel=0.024), axis


@pytest.mark.parametrize('law, bound', [(Law.MPC, 2e-4), (Law.RPP, 1e-5)])
def test_lockstep_the_laws_that_look_ahead_see_the_path_the_node_received(
        law, bound, tmp_path):
    """
    Through the nodes, the MPC and RPP look ahead on the trajectory of the received Path.

    Offline they are given the trajectory itself; the controller node has the Path's poses
    every 0.1 s and the spline through them. Measured over these 8 s, rmse_x and rmse_y
    against the offline run's: the MPC 0.008 and 0.071 mm apart (of 2.09 and 0.44 mm;
    bound 0.2 mm), RPP 0.0002 and 0.0004 mm (of 435 and 196 mm, it does not keep time;
    bound 0.01 mm).
    """
    path = short_scenario(tmp_path, 'paper_circle', 8.0)
    node = run_in_process(path, law=law, timeout=240.0)
    offline = simulate(load_scenario(path).with_law(law)).metrics
    assert node.metrics.samples == offline.samples
    for axis in ('rmse_x', 'rmse_y'):
        ours, theirs = getattr(node.metrics, axis), getattr(offline, axis)
        assert ours != theirs and abs(ours - theirs) < bound, axis


@pytest.mark.parametrize('name', ['localization_10hz', 'turtlebot_encoders'])
def test_lockstep_on_a_realistic_base_is_the_offline_run_seen_at_the_odometry_stamps(
        name, tmp_path):
    """
    Encoder odometry, latency, jitter, localization on its own topic, the default controller.

    The nodes pair each odometry message with the reference at its stamp, which lags the
    control instant by the base's latency and jitter (the offline runner measures at the
    control instants), and the last one falls past the end. Measured over these 8 s: one
    sample fewer, rmse_x and rmse_y within 0.19 % of the offline run's; bound 0.4 %.
    """
    path = short_scenario(tmp_path, name, 8.0)
    node = run_in_process(path, timeout=240.0, events_executor=True)
    offline = simulate(load_scenario(path)).metrics
    assert node.metrics.samples == offline.samples - 1
    for axis in ('rmse_x', 'rmse_y'):
        assert getattr(node.metrics, axis) == pytest.approx(getattr(offline, axis),
                                                            rel=0.004), axis


def test_controller_sends_one_zero_at_rest_after_the_end_and_then_nothing(controller_rig):
    harness, controller = controller_rig
    harness.publish_path(1.0, 1.1)
    harness.tick(1.0, controller.get_clock())
    t = 1.0
    while t < 1.6:
        feed(harness, controller, t, t0=1.0, end=1.1)
        t = round(t + 0.02, 6)
        harness.tick(t, controller.get_clock())
    assert last_command(harness) == (0.0, 0.0)
    sent = len(harness.commands)
    for _ in range(5):      # still fed, still at rest: no stream of zeros to fight teleop
        feed(harness, controller, t, t0=1.0, end=1.1)
        t = round(t + 0.02, 6)
        harness.tick(t, controller.get_clock())
    assert len(harness.commands) == sent


@pytest.mark.parametrize('rate, timeout, period', [(50.0, 0.5, 0.02), (1000.0, 0.5, 0.02),
                                                   (1000.0, 0.05, 0.005), (10.0, 0.5, 0.1)])
def test_the_odometry_trigger_watchdog_does_not_wake_at_a_high_control_rate(
        ros_context, rate, timeout, period):
    node = Controller(context=ros_context, parameter_overrides=sim_time(
        trigger='odometry', control_rate=rate, input_timeout=timeout))
    # the control timer is the fastest (the others: the /clock check, every 2 s)
    assert min(timer.timer_period_ns for timer in node.timers) / 1e9 == pytest.approx(period)
    node.destroy_node()


def test_odometry_published_best_effort_is_heard(controller_rig):
    """Drivers with the sensor-data profile: a reliable subscription would hear nothing."""
    from rclpy.qos import qos_profile_sensor_data
    harness, controller = controller_rig
    sensor_pub = harness.create_publisher(Odometry, 'odom', qos_profile_sensor_data)
    harness.wait_matched(sensor_pub)
    harness.odom_pub = sensor_pub            # publish_odometry goes through it now
    harness.tick(1.0, controller.get_clock())
    for k in range(3):
        feed(harness, controller, round(1.0 + 0.02 * k, 6), t0=1.0)
        harness.tick(round(1.02 + 0.02 * k, 6), controller.get_clock())
    assert controller.status is Status.TRACKING


def test_anchor_robot_starts_the_trajectory_at_the_first_odometry_pose(ros_context):
    """The base at (2, -1) facing 2 rad: the reference's Path starts there, facing so."""
    harness = Harness(ros_context)
    publisher = harness.add(TrajectoryPublisher(context=ros_context, parameter_overrides=sim_time(
        duration=5.0, path_period=0.5)))
    paths = []
    harness.create_subscription(Path, 'reference/path', paths.append, LATCHED)
    harness.tick(1.0, publisher.get_clock())
    harness.spin_for()
    assert paths == []                  # no odometry yet: nothing is published
    harness.wait_matched(harness.odom_pub, 'trajectory_publisher')
    harness.publish_odometry(1.0, (2.0, -1.0, 2.0), 0.0)
    harness.spin_until(lambda: publisher._anchored, 'the anchor')
    harness.tick(1.5, publisher.get_clock())
    harness.spin_until(lambda: paths, 'the Path')
    first = paths[0].poses[0].pose
    assert (first.position.x, first.position.y) == pytest.approx((2.0, -1.0), abs=1e-9)
    assert conv.yaw_from_quaternion(first.orientation) == pytest.approx(2.0, abs=1e-9)
    assert conv.path_span_seconds(paths[0])[0] == pytest.approx(1.5)
    # anchored, it listens to odometry no more (no message decoded for nothing)
    assert [s.topic_name for s in publisher.subscriptions if s.topic_name == '/odom'] == []
    publisher.destroy_node()
    harness.destroy_node()
