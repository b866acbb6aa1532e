"""End-to-end: the console scripts as separate processes, as a user runs them."""

from pathlib import Path
import signal
import subprocess
import sys
import time

from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.boundary.scenario_file import find_scenario, load_scenario
from diff_drive_tracking.core.laws import Law
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.studies.harness import (node_parameters, RunCollector,
                                                 write_parameter_file)
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from process_harness import Processes
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter_client import AsyncParameterClient
from shortened import short_scenario
from std_msgs.msg import Int32

pytestmark = pytest.mark.ros
RUN_TIMEOUT = 180.0   # [s] bound on one lockstep run (measured: about 10 s)
# [s] three processes starting, discovering each other and moving: about 9 s alone here,
# past 30 s twice in a full `make test` on a loaded day
START_TIMEOUT = 90.0
SAME = 1e-9   # [m] lockstep against offline: the same arithmetic (measured: below 1e-14)
ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def processes(tmp_path):
    started = Processes(tmp_path)
    yield started
    started.stop_all()


@pytest.fixture
def listener(ros_context):
    collector = RunCollector(context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(collector)
    yield collector, executor
    collector.destroy_node()


def hearing(context, msg_type, topic, depth, name):
    """Return (the messages heard, the listening node, an executor spinning it)."""
    heard = []
    node = Node(name, context=context)
    node.create_subscription(msg_type, topic, heard.append, depth)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    return heard, node, executor


def spin_until(executor, condition, timeout, what, processes=()):
    start = time.monotonic()
    while not condition():
        for process in processes:
            assert process.poll() is None, f'{process.args[0]} exited:\n' + \
                Processes.log(process)[-2000:]
        if time.monotonic() - start > timeout:
            # the processes' own words, so that a stalled run says where it stalled
            logs = ''.join(f'\n--- {process.args[0]}:\n' + Processes.log(process)[-1500:]
                           for process in processes)
            raise AssertionError(f'timed out waiting for '
                                 f'{what() if callable(what) else what}{logs}')
        executor.spin_once(timeout_sec=0.05)


def first_departure(collector, offline_run):
    """Say where the node run's true x first differs from the offline run's."""
    stamps = sorted(collector.record.truth)
    x = [collector.record.truth[s].x for s in stamps]
    for k, (ours, theirs) in enumerate(zip(x, offline_run.log.x)):
        if abs(ours - theirs) > 1e-9:
            return (f'true x departs from offline at step {k} (stamp {stamps[k]} ns): '
                    f'{ours} vs {theirs}; {len(stamps)} truth, '
                    f'{len(collector.record.references)} reference samples')
    refs = sorted(collector.record.references)
    return (f'no departure in true x; truth {len(stamps)} from {stamps[0]} to {stamps[-1]} ns, '
            f'reference {len(refs)} from {refs[0]} to {refs[-1]} ns')


def lockstep_run(processes, tmp_path, scenario, law, *, remap=(), listeners=1):
    """Start the three nodes as processes on ``scenario`` (a name or a path) in lockstep."""
    path = find_scenario(scenario) if isinstance(scenario, str) else scenario
    run = load_scenario(path).with_law(law)
    params = write_parameter_file(tmp_path / f'{law.value}.yaml', node_parameters(
        path, run, lockstep=True, listeners=listeners))
    started = [processes.start(name, '--params-file', str(params), *remap)
               for name in ('trajectory_publisher', 'controller', 'simulator')]
    return run, started


def test_three_processes_in_lockstep_are_the_offline_run_step_for_step(
        processes, tmp_path, ros_context):
    """Across process boundaries, lockstep is the offline run: every true pose, to 1e-9 m."""
    executor = SingleThreadedExecutor(context=ros_context)
    collector = RunCollector(context=ros_context)
    executor.add_node(collector)
    short = short_scenario(tmp_path, 'paper_infinity', 8.0)
    scenario, started = lockstep_run(processes, tmp_path, short, Law.FF_FB)
    expected = int(round(scenario.duration * scenario.control_rate)) + 1
    # every true pose, which the simulator sends this listener once it is matched (it
    # counts its odometry subscription), not tracking_error, which the controller sends
    # only to the listeners it has discovered: a loaded run had ended, all 400 steps, before
    # the controller saw this one's tracking_error subscription
    spin_until(executor, lambda: len(collector.record.truth) >= expected, RUN_TIMEOUT,
               'the last ground truth', started)
    offline = simulate(scenario)
    stamps = sorted(collector.record.truth)
    assert len(stamps) == len(offline.log.t) == expected
    for k, stamp in enumerate(stamps):
        truth = collector.record.truth[stamp]
        assert abs(truth.x - offline.log.x[k]) <= SAME and \
            abs(truth.y - offline.log.y[k]) <= SAME, first_departure(collector, offline)
    for process in started:
        assert processes.stop(process) == 0, Processes.log(process)[-2000:]
    collector.destroy_node()


def test_remapped_odometry_and_a_parameter_file_work_as_in_a_robot_launch(
        processes, listener, tmp_path, ros_context):
    collector, executor = listener
    remapped = []
    probe = Node('probe', context=ros_context)
    probe.create_subscription(Odometry, '/robot/odom', remapped.append, 5000)
    executor.add_node(probe)
    # on /robot/odom the simulator waits for the controller and the probe
    scenario, started = lockstep_run(processes, tmp_path,
                                     short_scenario(tmp_path, 'paper_circle', 8.0), Law.FF_FB,
                                     remap=('-r', '/odom:=/robot/odom'), listeners=1)
    expected = int(round(scenario.duration * scenario.control_rate)) + 1
    spin_until(executor, lambda: len(collector.record.truth) >= expected, RUN_TIMEOUT,
               'the end of the run', started)
    spin_until(executor, lambda: len(remapped) >= expected, RUN_TIMEOUT,
               'every step on /robot/odom', started)
    assert probe.count_publishers('/odom') == 0
    # remapped, it is still the run: every true pose the offline one, to 1e-9 m (poses,
    # not the metrics: those pair the poses with reference samples, whose last ones may
    # still be on their way when the run's last pose is in)
    offline = simulate(scenario)
    truth = [collector.record.truth[stamp] for stamp in sorted(collector.record.truth)]
    assert len(truth) == len(offline.log.t) == expected
    for k, pose in enumerate(truth):
        assert abs(pose.x - offline.log.x[k]) <= SAME and \
            abs(pose.y - offline.log.y[k]) <= SAME, first_departure(collector, offline)
    probe.destroy_node()


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM, signal.SIGHUP],
                         ids=['SIGINT', 'SIGTERM', 'SIGHUP'])
def test_controller_sends_a_final_zero_on_shutdown(processes, ros_context, sig, tmp_path):
    commands, node, executor = hearing(ros_context, Twist, 'cmd_vel', 100, 'cmd_listener')
    params = write_parameter_file(tmp_path / 'rt.yaml', node_parameters(
        find_scenario('paper_circle'), load_scenario('paper_circle'), lockstep=False))
    started = [processes.start(name, '--params-file', str(params))
               for name in ('trajectory_publisher', 'controller', 'simulator')]
    # moving either way: the paper's law tracks the position, and after a slow start (the
    # odometry seconds late on a loaded machine, the reference already away) it was seen to
    # settle on the circle driving backwards (v = -0.31 m/s), which is still a moving robot
    moving = (lambda: commands and abs(conv.twist_from_command(commands[-1]).v) > 0.1)
    spin_until(executor, moving, START_TIMEOUT,
               lambda: f'a moving command ({len(commands)} heard, the last '
                       f'{conv.twist_from_command(commands[-1]) if commands else None})',
               started)
    controller = started[1]
    before = len(commands)    # all of them moving or on the way: the robot was driving
    assert processes.stop(controller, sig) == 0, Processes.log(controller)[-3000:]
    # the controller has exited: what it sent after the signal is in the queue, and the
    # last of it must be the final zero
    final = (lambda: len(commands) > before and
             conv.twist_from_command(commands[-1]) == (0.0, 0.0))
    spin_until(executor, final, 10.0,
               lambda: f'a zero after the signal ({len(commands) - before} commands after '
                       f'it, the last {conv.twist_from_command(commands[-1])})')
    assert 'Traceback' not in Processes.log(controller)
    node.destroy_node()


def test_invalid_parameter_exits_with_one_line_and_no_traceback(processes):
    process = processes.start('controller', '-p', 'law:=pid')
    assert process.wait(timeout=30) == 2
    log = Processes.log(process).strip().splitlines()
    assert log == ["controller: error: parameter 'law' must be one of ff, fb, ff_fb, "
                   "kanayama, pure_pursuit, mpc, rpp, got 'pid'"]


def test_an_unknown_executor_choice_exits_with_one_line(processes):
    process = processes.start('controller', env={'DDT_EXECUTOR': 'multi'})
    assert process.wait(timeout=30) == 2
    assert Processes.log(process).strip().splitlines() == [
        "controller: error: DDT_EXECUTOR must be events or single, got 'multi'"]


@pytest.mark.parametrize('choice', ['single', 'events'])
def test_either_executor_choice_runs_the_node_and_stops_on_sigint(
        processes, choice, ros_context):
    heard, node, executor = hearing(ros_context, Odometry, 'reference/odom', 10,
                                    'reference_listener')
    process = processes.start('trajectory_publisher', '-p', 'anchor:=fixed',
                              env={'DDT_EXECUTOR': choice})
    # the executor runs the node's timer: the reference is published, again and again
    spin_until(executor, lambda: len(heard) >= 10, START_TIMEOUT,
               lambda: f'ten reference samples ({len(heard)} heard)', [process])
    assert processes.stop(process) == 0, Processes.log(process)
    node.destroy_node()


BURST = """
import sys, time
from rclpy.node import Node
from std_msgs.msg import Int32
from diff_drive_tracking.nodes.node_main import run

class Burst(Node):
    def __init__(self):
        super().__init__('burst')
        self.pub = self.create_publisher(Int32, 'burst', 100)

def burst(node, executor, stop):
    deadline = time.monotonic() + 60.0
    while node.pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.01)
    for k in range(50):       # at once, and the process ends
        node.pub.publish(Int32(data=k))

raise SystemExit(run('burst', Burst, sys.argv, loop=burst))
"""


def test_a_node_ending_right_after_it_publishes_delivers_its_last_messages(
        processes, ros_context, tmp_path):
    """
    The last messages go out before the process ends (a recorder would miss them).

    Published as soon as the publisher sees the subscriber, which may not have seen the
    publisher yet, so that only a resend could bring them: without the wait for their
    acknowledgement on the way out (node_main.deliver_last), this test failed once in five
    runs of three bursts here with three busy loops beside it (and a burst lost all fifty
    in two of four tries by hand); with it, none.
    """
    script = tmp_path / 'burst.py'
    script.write_text(BURST)
    heard, node, executor = hearing(ros_context, Int32, 'burst', 100, 'burst_listener')
    for _ in range(3):
        heard.clear()
        process = processes.start_command('burst', [sys.executable, str(script)])
        spin_until(executor, lambda: process.poll() is not None, START_TIMEOUT,
                   'the burst process to end')
        spin_until(executor, lambda: len(heard) >= 50, 5.0,
                   lambda: f'all 50 messages ({len(heard)} heard)\n{Processes.log(process)}')
        assert process.returncode == 0 and [m.data for m in heard] == list(range(50))
        assert '"/burst": [50, 0]' in Processes.log(process)
    node.destroy_node()


QUIET_LISTENER = """
import sys
from nav_msgs.msg import Odometry
from rclpy.node import Node
from std_msgs.msg import Int32
from diff_drive_tracking.nodes.node_main import run

class Listener(Node):
    def __init__(self):
        super().__init__('quiet_listener')
        for msg_type, topic in ((Int32, 'acked'), (Int32, 'acked_too'),
                                (Odometry, 'reference/odom')):
            self.create_subscription(msg_type, topic, lambda msg: None, 10)

raise SystemExit(run('quiet_listener', Listener, sys.argv))
"""


def test_the_last_messages_wait_is_for_acknowledgement_and_bounded(
        processes, ros_context, tmp_path):
    """deliver_last waits until the subscribers have the messages, and its bound is for all."""
    from diff_drive_tracking.nodes.node_main import deliver_last
    script = tmp_path / 'listener.py'
    script.write_text(QUIET_LISTENER)
    node = Node('acked_talker', context=ros_context)
    publishers = [node.create_publisher(Int32, topic, 10) for topic in ('acked', 'acked_too')]
    listener = processes.start_command('quiet_listener', [sys.executable, str(script)])
    try:
        deadline = time.monotonic() + START_TIMEOUT
        while time.monotonic() < deadline:   # matched both ways: messages are acknowledged
            for publisher in publishers:
                publisher.publish(Int32(data=0))
            if all(p.get_subscription_count() for p in publishers) and deliver_last(node, 0.2):
                break
        assert deliver_last(node, 5.0), Processes.log(listener)
        listener.send_signal(signal.SIGSTOP)      # frozen: it acknowledges nothing
        for publisher in publishers:
            publisher.publish(Int32(data=1))
        start = time.monotonic()
        assert not deliver_last(node, 0.5)
        assert 0.45 < time.monotonic() - start < 0.9   # two publishers waiting: 0.5 s in all
        listener.send_signal(signal.SIGCONT)
        assert deliver_last(node, 10.0)
    finally:
        listener.send_signal(signal.SIGCONT)
        node.destroy_node()


def test_a_node_stopping_waits_for_its_last_messages_to_be_acknowledged(
        processes, ros_context, tmp_path):
    """Stopped while a subscriber is frozen, a node waits its bound for it, then says so."""
    script = tmp_path / 'listener.py'
    script.write_text(QUIET_LISTENER)
    listener = processes.start_command('quiet_listener', [sys.executable, str(script)])
    talker = processes.start('trajectory_publisher', '-p', 'anchor:=fixed')
    graph = Node('graph_watch', context=ros_context)
    try:
        deadline = time.monotonic() + START_TIMEOUT
        while not (graph.count_publishers('reference/odom') and
                   graph.count_subscribers('reference/odom')):
            assert time.monotonic() < deadline, Processes.log(talker)
            time.sleep(0.05)
        time.sleep(2.0)                       # both ends matched, the reference flowing
        listener.send_signal(signal.SIGSTOP)  # it acknowledges nothing from now on
        time.sleep(0.2)
        start = time.monotonic()
        assert processes.stop(talker) == 0
        assert time.monotonic() - start > 0.9   # the bound, 1 s
        assert 'messages not yet acknowledged after 1 s' in Processes.log(talker)
    finally:
        listener.send_signal(signal.SIGCONT)
        graph.destroy_node()


@pytest.mark.slow
def test_colcon_build_installs_executables_where_ros2_run_looks(
        processes, tmp_path, ros_context):
    workspace = tmp_path / 'ws'
    (workspace / 'src').mkdir(parents=True)
    (workspace / 'src' / 'diff_drive_tracking').symlink_to(ROOT)
    build = subprocess.run([str(Path(sys.executable).parent / 'colcon'), 'build',
                            '--build-base', 'build', '--install-base', 'install',
                            '--base-paths', 'src'], cwd=workspace, capture_output=True,
                           text=True, timeout=300)
    assert build.returncode == 0, build.stdout + build.stderr
    prefix = workspace / 'install' / 'diff_drive_tracking'
    lib = prefix / 'lib' / 'diff_drive_tracking'
    for executable in ('controller', 'simulator', 'trajectory_publisher', 'recorder', 'ddt'):
        assert (lib / executable).is_file()
    assert (prefix / 'share' / 'diff_drive_tracking' / 'config' / 'scenarios' /
            'paper_circle.yaml').is_file()
    site = next(prefix.glob('lib/python3*/site-packages'))
    controller = processes.start('controller', '-p', 'law:=fb', bin_dir=lib,
                                 env={'PYTHONPATH': str(site),
                                      'AMENT_PREFIX_PATH': str(prefix)})
    node = Node('param_probe', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    client = AsyncParameterClient(node, 'controller')
    assert client.wait_for_services(timeout_sec=30.0), Processes.log(controller)
    future = client.get_parameters(['law'])
    executor.spin_until_future_complete(future, timeout_sec=10.0)
    assert future.result().values[0].string_value == 'fb'
    node.destroy_node()


# the controller with a fault injected into its control cycle: it commands (0.3, 0.1)
# until the file named by DDT_FAULT_FILE exists, then its cycle raises
FAULTY_CONTROLLER = """
import os, sys
from diff_drive_tracking.core import tracker
from diff_drive_tracking.core.model import Twist2D
from diff_drive_tracking.core.supervision import Status
from diff_drive_tracking.nodes import controller

def step(self, now, *args, **kwargs):
    if os.path.exists(os.environ['DDT_FAULT_FILE']):
        raise RuntimeError('injected fault')
    return tracker.CycleOutput(Twist2D(0.3, 0.1), Status.TRACKING, None)

tracker.Tracker.step = step
raise SystemExit(controller.main(sys.argv))
"""


def test_a_fault_in_a_callback_sends_a_zero_logs_one_line_and_exits_1(
        processes, ros_context, tmp_path):
    commands, node, executor = hearing(ros_context, Twist, 'cmd_vel', 100, 'cmd_listener')
    fault_file = tmp_path / 'fault'
    controller = processes.start_command(
        'controller', [sys.executable, '-c', FAULTY_CONTROLLER, '--ros-args'],
        env={'DDT_FAULT_FILE': str(fault_file)})
    spin_until(executor, lambda: commands and commands[-1].linear.x == 0.3, START_TIMEOUT,
               'the controller commanding (0.3, 0.1)', [controller])
    fault_file.touch()
    assert controller.wait(timeout=30) == 1
    spin_until(executor, lambda: conv.twist_from_command(commands[-1]) == (0.0, 0.0), 5.0,
               'the zero command after the fault')
    log = Processes.log(controller)
    errors = [line for line in log.splitlines() if 'internal error' in line]
    assert len(errors) == 1, log
    assert 'RuntimeError: injected fault' in errors[0]
    assert 'commanding zero and stopping the controller' in errors[0]
    assert 'Traceback' not in log
    node.destroy_node()
