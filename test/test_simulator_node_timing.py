"""
The simulator node's timing: dead time through the topics, and runs that stop making progress.

- lockstep: a run with a dead time of whole control periods goes past the instant where
  the base used to freeze (54.8 s with 40 ms at 50 Hz), ends, and is the offline run;
- real time on a /clock the test drives: every command acts exactly one dead time after
  the simulator received it, and the base moves whenever it is commanded to;
- a lockstep run nobody answers ends with a clear error instead of stepping on for ever,
  and so does a run through the harness that makes no progress.
"""

import math
import time

from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.core.model import Twist2D
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.nodes.node_main import failed
from diff_drive_tracking.nodes.simulator import Simulator
from diff_drive_tracking.studies.harness import run_in_process, RunStalled, spin_until
from nav_msgs.msg import Odometry
from node_harness import Harness, WAIT
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from shortened import short_scenario

pytestmark = pytest.mark.ros
SAME = 1e-9          # [m] lockstep against offline; x against its exact integral
DEAD_TIME = 0.04     # [s] two control periods at 50 Hz: the instants land on samples


def test_a_lockstep_run_with_a_dead_time_of_whole_periods_ends_and_is_the_offline_run(
        tmp_path):
    path = short_scenario(tmp_path, 'circle_undisturbed', 60.0,
                          actuators={'dead_time': DEAD_TIME})
    node = run_in_process(path, timeout=600.0)
    offline = simulate(load_scenario(path))
    assert node.steps == offline.metrics.samples == 3001
    for field, value in offline.metrics.as_dict().items():
        assert getattr(node.metrics, field) == pytest.approx(value, abs=SAME), field
    # the base went on tracking after 54.8 s (measured 0.8 mm at most; frozen, 2 m)
    assert node.metrics.max_position_error < 2e-3


def speed_at_step(k):
    """Return the speed commanded at the test's step k [m/s], never zero."""
    return 0.2 + 0.1 * math.sin(0.7 * k)


def exact_x(t, switches):
    """Return x at robot time t [s] of a straight run at the speeds switched on at instants."""
    x = 0.0
    for (start, speed), (end, _) in zip(switches, switches[1:] + [(math.inf, 0.0)]):
        if start < t:
            x += speed * (min(t, end) - start)
    return x


def test_in_real_time_every_command_acts_one_dead_time_after_it_arrived(ros_context):
    period, physics = 0.02, 0.01      # [s] odometry and integration steps
    harness = Harness(ros_context)
    sim = harness.add(Simulator(context=ros_context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('odom_rate', value=1.0 / period),
        Parameter('physics_rate', value=1.0 / physics), Parameter('cmd_timeout', value=60.0),
        Parameter('actuator_dead_time', value=DEAD_TIME)]))
    harness.wait_matched(harness.cmd_pub, 'simulator')
    harness.wait_publishers('ground_truth')
    clock = sim.get_clock()
    harness.tick(1.0, clock)        # the robot's time 0
    origin = 1.0
    switches = []                   # (robot time the command acts [s], its speed)
    msg = harness.cmd_pub.msg_type()
    t = origin
    for k in range(150):
        if k % 3 == 0:              # a new command every 30 ms: on and off the samples
            conv.fill_command(msg, Twist2D(speed_at_step(k), 0.0))
            harness.cmd_pub.publish(msg)
            arrived = conv.seconds_to_nanoseconds(t)
            harness.spin_until(lambda: sim.bases[0].command_ns == arrived, 'the command')
            switches.append((t - origin + DEAD_TIME, speed_at_step(k)))
        t = round(t + physics, 9)
        harness.tick(t, clock)
    harness.spin_for()
    truth = [(conv.stamp_to_seconds(m.header.stamp) - origin, m.pose.pose.position.x)
             for m in harness.truth]
    truth = [(s, x) for s, x in truth if s >= 0.0]
    assert len(truth) >= 70
    for (s, x), (_, before) in zip(truth[1:], truth):
        assert x == pytest.approx(exact_x(s, switches), abs=SAME), f'sample at {s:.3f} s'
        if s - period >= switches[0][0]:
            assert x > before, f'standing still at {s:.3f} s while commanded to move'
    sim.destroy_node()
    harness.destroy_node()


def test_a_lockstep_run_that_nobody_answers_ends_with_a_clear_error(ros_context):
    listener = Node('listener', context=ros_context)     # hears odom, answers nothing
    heard = []
    listener.create_subscription(Odometry, 'odom', heard.append, 100)
    sim = Simulator(context=ros_context, parameter_overrides=[
        Parameter('lockstep', value=True), Parameter('cmd_vel_stamped', value=True),
        Parameter('lockstep_clock_subscribers', value=0), Parameter('lockstep_settle', value=0.0),
        Parameter('lockstep_timeout', value=0.2), Parameter('lockstep_max_timeouts', value=3),
        Parameter('duration', value=10.0)])
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (listener, sim):
        executor.add_node(node)
    deadline = time.monotonic() + WAIT
    while not sim.failed and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.01)
    assert sim.finished and sim.failure == (
        'no command for 3 steps in a row (steps 0 to 2, 0.2 s each): the run has stalled')
    assert failed(sim)      # the process ends with status 1 (node_main.run)
    for _ in range(50):      # 0.5 s more: nothing is stepped or re-sent after the end
        executor.spin_once(timeout_sec=0.01)
    # steps 0, 1 and 2 went out (each re-sent while unanswered), none after the third
    assert len({conv.header_stamp_nanoseconds(m) for m in heard}) == 3
    executor.shutdown()
    sim.destroy_node()
    listener.destroy_node()


def test_a_harness_run_without_progress_or_with_a_node_that_gave_up_raises_run_stalled(
        ros_context):
    host = Node('host', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(host)
    with pytest.raises(RunStalled, match=r'^the run made no progress for 0.3 s '
                                         r'\(5 of 10 steps\)$'):
        spin_until(executor, host, lambda: False, timeout=30.0, should_stop=None,
                   what='the run', progress=lambda: '5 of 10 steps', stall_timeout=0.3)
    with pytest.raises(RunStalled, match=r'^the run stopped \(5 of 10 steps\): simulator: '
                                         r'it gave up$'):
        spin_until(executor, host, lambda: False, timeout=30.0, should_stop=None,
                   what='the run', progress=lambda: '5 of 10 steps',
                   failure=lambda: 'simulator: it gave up')
    executor.shutdown()
    host.destroy_node()
