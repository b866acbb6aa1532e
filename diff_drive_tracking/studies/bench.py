"""
``ddt bench``: the package's performance figures, each beside a floor measured in the same run.

Every figure is measured ``repeats`` times and printed as min, median and max, with the
floor (what the same work costs without the package: a bare reader, a bare relay, a bare
ping-pong) measured in the same run, their ratio, and the load average:

- **analysis**: :func:`~..bags.analysis.analyze_bag` of two generated bags shaped like an
  experiment's (50 Hz, 7 messages a step; 30 s and 600 s), in messages per second, against
  the ``mcap`` reader iterating the same file; and how the time grows with the bag;
- **lockstep**: ``paper_circle`` at 100 Hz through the nodes in this process
  (:func:`~.harness.run_in_process`), without and with the recorder, in steps per second,
  against two bare nodes playing ping-pong on the same executor; and with each node in a
  process of its own (as the tests and a user run them; at 100 Hz and 50 Hz), against a bare
  ping-pong across processes and against the same step's messages relayed across
  processes with nothing computed (:func:`lockstep_relays_across`);
- **answers across processes**: a real-time simulator at 1 kHz and the controller in
  separate processes: the share of odometry answered and the answer latency, against a
  relay process;
- **cycle**: Tracker.step alone (supervision and law, no ROS), and one node cycle,
  odometry in to command out, in process CPU time, against a relay node (both on sim
  time) and against a relay of the controller's own topics (:class:`TopicsRelay`);
- **offline**: ``paper_circle`` (30 s, 200 Hz physics) through the scalar runner
  (:func:`~..core.simulation.simulate`) and 1000 seeds of it through the batch runner
  (:func:`~..core.batch.simulate_batch`), in plant robot-steps per second (physics steps
  times runs), the batch beside the scalar runner measured in the same run; and
  ``burger_circle`` made 60 s long (the Burger on MuJoCo, 1 kHz) through the scalar runner,
  beside the same model's ``mj_step`` alone for as many steps.

``quick`` shrinks every size (for a smoke test; its figures are not those of docs/performance.md).
"""

from dataclasses import dataclass, replace
import os
from pathlib import Path
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from typing import Callable, Dict, List, Optional, Tuple

from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
from mcap.reader import make_reader
from nav_msgs.msg import Odometry, Path as PathMsg
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
import yaml

from .benchmark import step_times
from .harness import node_parameters, run_in_process, RunCollector, write_parameter_file
from ..bags import bag
from ..bags.analysis import analyze_bag
from ..boundary import conversions as conv
from ..boundary.scenario_file import load_scenario, write_variant
from ..core.batch import simulate_batch
from ..core.model import Pose2D, Twist2D
from ..core.parameters.controller import settings_from, specs, values_from
from ..core.physics import MujocoPlant
from ..core.scenario import Scenario
from ..core.simulation import simulate
from ..core.supervision import nearest_rank
from ..core.trajectories import Circle
from ..nodes import qos
from ..nodes.node_main import end_context, init_context, make_executor

CIRCLE = Circle(radius=1.0, period=20.0)
PERIOD = 0.02      # [s] the cycle benchmark's odometry period
RATE = 50.0        # [Hz] the generated bags' step rate
TOPICS = {'/clock': 'rosgraph_msgs/msg/Clock', '/reference/odom': 'nav_msgs/msg/Odometry',
          '/reference/accel': 'geometry_msgs/msg/AccelStamped',
          '/odom': 'nav_msgs/msg/Odometry', '/ground_truth': 'nav_msgs/msg/Odometry',
          '/cmd_vel': 'geometry_msgs/msg/TwistStamped',
          '/tracking_error': 'std_msgs/msg/Float64MultiArray'}
# the paper's law as its scenarios set it (the controller of paper_circle, as parameters)
PAPER_SCENARIO = 'paper_circle'


@dataclass(frozen=True)
class Figure:
    """One measured figure over the repeats, and its floor measured beside it."""

    what: str
    unit: str
    values: Tuple[float, ...]
    floor_what: str = ''
    floor: Tuple[float, ...] = ()

    @property
    def median(self) -> float:
        """Return the median over the repeats."""
        return statistics.median(self.values)

    @property
    def ratio(self) -> Optional[float]:
        """Return the median over the floor's median (None without a floor)."""
        return self.median / statistics.median(self.floor) if self.floor else None

    def as_dict(self) -> Dict[str, object]:
        """Return the figure as JSON-ready values."""
        return {'what': self.what, 'unit': self.unit, 'min': min(self.values),
                'median': self.median, 'max': max(self.values), 'floor': self.floor_what,
                'floor_median': statistics.median(self.floor) if self.floor else None,
                'ratio': self.ratio}

    def line(self) -> str:
        """Return the figure as one line of the table."""
        d = 2 if abs(self.median) < 10.0 else 1    # small figures (ms) with two decimals
        text = (f'{self.what:<46} {self.median:9.{d}f} {self.unit:<11} (min '
                f'{min(self.values):.{d}f}, max {max(self.values):.{d}f})')
        if self.floor:
            text += (f'  floor: {self.floor_what} {statistics.median(self.floor):.{d}f}, '
                     f'ratio {self.ratio:.2f}')
        return text


def repeated(repeats: int, work: Callable[[], float]) -> Tuple[float, ...]:
    """Return ``work()`` measured ``repeats`` times."""
    return tuple(work() for _ in range(repeats))


def seconds_of(work: Callable[[], object]) -> float:
    """Return the wall time [s] of ``work()``."""
    start = time.perf_counter()
    work()
    return time.perf_counter() - start


# --- analysis ------------------------------------------------------------------------------

def write_run(path: Path, seconds: float) -> int:
    """Write a run of ``seconds`` at 50 Hz (the robot 1 cm off a circle); return messages."""
    circle = Circle(radius=1.0, period=20.0)
    with bag.BagWriter(path) as writer:
        for topic, msgtype in TOPICS.items():
            writer.add_topic(topic, msgtype)
        for k in range(int(seconds * RATE) + 1):
            stamp = int(round(k * conv.NANOSECONDS / RATE))
            ref = circle.sample(k / RATE)
            clock, odom, accel = Clock(), Odometry(), AccelStamped()
            conv.fill_clock(clock, stamp)
            conv.fill_reference(odom, accel, ref, stamp_ns=stamp, frame_id='odom',
                                child_frame_id='base_link')
            robot = Odometry()
            conv.fill_odometry(robot, stamp_ns=stamp, frame_id='odom',
                               child_frame_id='base_link',
                               pose=Pose2D(ref.x + 0.01, ref.y, float(ref.heading)),
                               twist=Twist2D(float(ref.speed), float(ref.angular_rate)))
            command = TwistStamped()
            conv.fill_command(command, Twist2D(float(ref.speed), float(ref.angular_rate)),
                              stamp_ns=stamp)
            error = Float64MultiArray()
            conv.fill_tracking_error(error, MultiArrayDimension(), {
                'stamp': stamp / conv.NANOSECONDS, 'error_x': 0.01, 'error_y': 0.0,
                'error_heading': 0.0, 'error_along': 0.0, 'error_cross': 0.01,
                'rmse_x': 0.01, 'rmse_y': 0.0, 'samples': k + 1,
                'actuator_dead_time': 0.0, 'actuator_time_constant': 0.0})
            for topic, msg in (('/clock', clock), ('/reference/odom', odom),
                               ('/reference/accel', accel), ('/odom', robot),
                               ('/ground_truth', robot), ('/cmd_vel', command),
                               ('/tracking_error', error)):
                writer.write(topic, stamp, serialize_message(msg))
        return sum(writer.counts.values())


def mcap_floor(path: Path) -> None:
    """Read every message of the bag's MCAP file with the mcap reader, decoding nothing."""
    with next(path.glob('*.mcap')).open('rb') as stream:
        for _ in make_reader(stream).iter_messages():
            pass


# --- lockstep ------------------------------------------------------------------------------

def ping_pong(steps: int) -> float:
    """Return round trips per second of two bare nodes on one EventsExecutor (or fallback)."""
    context = rclpy.Context()
    rclpy.init(context=context)
    ping, pong = Node('ping', context=context), Node('pong', context=context)
    answers = []
    ping_pub = ping.create_publisher(Odometry, 'ping', 10)
    pong_pub = pong.create_publisher(TwistStamped, 'pong', 10)
    pong.create_subscription(Odometry, 'ping', lambda msg: pong_pub.publish(TwistStamped()),
                             10)
    ping.create_subscription(TwistStamped, 'pong', answers.append, 10)
    executor = make_executor(context, events=True)
    executor.add_node(ping)
    executor.add_node(pong)
    while ping_pub.get_subscription_count() < 1 or pong_pub.get_subscription_count() < 1:
        executor.spin_once(timeout_sec=0.01)
    start = time.perf_counter()
    for k in range(steps):
        ping_pub.publish(Odometry())
        while len(answers) <= k:
            executor.spin_once(timeout_sec=1.0)
    rate = steps / (time.perf_counter() - start)
    executor.shutdown()
    ping.destroy_node()
    pong.destroy_node()
    rclpy.try_shutdown(context=context)
    return rate


# --- cycle ---------------------------------------------------------------------------------

class Relay(Node):
    """The floor: one TwistStamped out for each Odometry in, nothing computed."""

    def __init__(self, **kwargs):
        super().__init__('relay', **kwargs)
        self._pub = self.create_publisher(TwistStamped, 'cmd_vel', 10)
        self.create_subscription(Odometry, 'odom', self._on_odometry, 10)

    def _on_odometry(self, msg):
        out = TwistStamped()
        out.header.stamp = msg.header.stamp
        out.twist.linear.x = msg.twist.twist.linear.x
        self._pub.publish(out)


class TopicsRelay(Node):
    """
    The floor of the controller's interface: its topics, and nothing computed.

    Odometry, both reference halves and the latched Path in, as the controller hears them
    (the first three as bytes, undecoded), one TwistStamped out for each odometry message.
    """

    def __init__(self, **kwargs):
        super().__init__('relay', **kwargs)
        self._pub = self.create_publisher(TwistStamped, 'cmd_vel', 10)
        self._out = TwistStamped()
        for msg_type, topic in ((Odometry, 'reference/odom'),
                                (AccelStamped, 'reference/accel')):
            self.create_subscription(msg_type, topic, lambda data: None, 10, raw=True)
        self.create_subscription(PathMsg, 'reference/path', lambda msg: None, qos.LATCHED)
        self.create_subscription(Odometry, 'odom', lambda data: self._pub.publish(self._out),
                                 10, raw=True)


class Driver(Node):
    """Publishes clock, reference and odometry; counts the commands."""

    def __init__(self, **kwargs):
        super().__init__('driver', **kwargs)
        self.clock = self.create_publisher(Clock, '/clock', 10)
        self.odom = self.create_publisher(Odometry, 'odom', 10)
        self.ref_odom = self.create_publisher(Odometry, 'reference/odom', 10)
        self.ref_accel = self.create_publisher(AccelStamped, 'reference/accel', 10)
        self.path = self.create_publisher(PathMsg, 'reference/path', qos.LATCHED)
        self.received = 0
        self.create_subscription(TwistStamped, 'cmd_vel', self._on_command, 10)

    def _on_command(self, msg):
        self.received += 1

    def publish_path(self, end):
        """Publish the Path that says where the reference starts and ends."""
        path = PathMsg()
        for t in (0.0, end):
            pose = PoseStamped()
            conv.fill_stamp(pose.header.stamp, conv.seconds_to_nanoseconds(t))
            path.poses.append(pose)
        self.path.publish(path)

    def publish_step(self, t):
        """Publish /clock, the reference halves and the odometry of instant t [s]."""
        stamp = conv.seconds_to_nanoseconds(t)
        clock = Clock()
        conv.fill_clock(clock, stamp)
        self.clock.publish(clock)
        ref = CIRCLE.sample(t)
        odom, accel = Odometry(), AccelStamped()
        conv.fill_reference(odom, accel, ref, stamp_ns=stamp, frame_id='odom',
                            child_frame_id='base_link')
        self.ref_odom.publish(odom)
        self.ref_accel.publish(accel)
        robot = Odometry()
        conv.fill_odometry(robot, stamp_ns=stamp, frame_id='odom', child_frame_id='base_link',
                           pose=Pose2D(float(ref.x) + 0.01, float(ref.y), float(ref.heading)),
                           twist=Twist2D(float(ref.speed), 0.0))
        self.odom.publish(robot)


def node_cycle(context, make_node, cycles: int) -> Tuple[float, float]:
    """
    Return (process CPU, wall) seconds per cycle of ``make_node`` answering the driver.

    The driver publishes one instant and spins until the command comes; a tenth of the
    cycles warm up first.
    """
    driver = Driver(context=context)
    node = make_node(context)
    executor = make_executor(context, events=True)
    executor.add_node(driver)
    executor.add_node(node)
    driver.publish_path(PERIOD * (cycles + 100))
    deadline = time.monotonic() + 10.0
    while driver.odom.get_subscription_count() < 1 and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.01)
    for _ in range(50):
        executor.spin_once(timeout_sec=0.01)
    warm_up = cycles // 10
    for k in range(1, cycles + 1):
        if k == warm_up:
            cpu, wall = time.process_time(), time.perf_counter()
        expected = driver.received + 1
        driver.publish_step(k * PERIOD)
        while driver.received < expected:
            executor.spin_once(timeout_sec=1.0)
    counted = cycles - warm_up + 1
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    executor.shutdown()
    node.destroy_node()
    driver.destroy_node()
    return cpu / counted, wall / counted


# --- answers across processes -------------------------------------------------------------

NODE = ('import sys; from diff_drive_tracking.nodes.{module} import main; '
        'raise SystemExit(main())')
# a floor node of this module as a process of its own
FLOOR_NODE = ('import sys; from diff_drive_tracking.nodes.node_main import run; '
              'from diff_drive_tracking.studies.bench import {node}; '
              "raise SystemExit(run('{name}', {node}, sys.argv, events=True))")
RELAY = FLOOR_NODE.format(node='Relay', name='relay')
START_TIMEOUT = 60.0   # [s] bound on the processes starting and answering
SETTLE = 1.0   # [s] from the first answer to the start of the count
ANSWER_RATE = 1000.0   # [Hz] the base's odometry rate of the cross-process figures


def answers(answerer: str, rate: float, seconds: float,
            log_dir: Path) -> Tuple[float, List[float]]:
    """
    Return the share of odometry answered and each answer's latency [s], across processes.

    A real-time base (the simulator, physics and odometry at ``rate``) runs in one process
    and the answerer in another: ``controller`` (odometry trigger, following the trajectory
    publisher's stamped Path, which a third process publishes) or ``relay`` (the floor: one
    TwistStamped for each Odometry, nothing computed). A listener here hears the odometry
    and the commands; a command carries the stamp of the odometry it answers, so its latency
    is its arrival here minus the arrival here of that odometry: what the answerer adds,
    whatever the base's own delay (its stamps lag its clock when it falls behind). Arrival
    is the middleware's reception time of each message, not when the listener's callback
    ran: on a loaded machine the listener falls behind at 1 kHz, and its callbacks' times
    would measure its own queue (and once gave latencies below zero).
    """
    heard: Dict[str, List[Tuple[int, bytes]]] = {'cmd_vel': [], 'odom': []}
    context = init_context('error')
    listener = Node('answer_listener', context=context)
    clock = listener.get_clock()
    for topic, msg_type in (('cmd_vel', TwistStamped), ('odom', Odometry)):
        # the bytes and their arrival time, decoded after the run: a listener that decoded
        # as they came would fall behind at 1 kHz and measure its own queue
        listener.create_subscription(
            msg_type, topic,
            lambda data, info, kept=heard[topic]: kept.append((info['received_timestamp'],
                                                               data)),
            1000, raw=True)
    # the SingleThreadedExecutor hands a callback of two arguments the message's info
    executor = make_executor(context, events=False)
    executor.add_node(listener)
    started = []
    try:
        started = _start_answering(answerer, rate, seconds, log_dir)
        deadline = time.monotonic() + START_TIMEOUT
        while not heard['cmd_vel'] and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        begin = time.monotonic() + SETTLE   # the first answers came: let it settle
        while time.monotonic() < begin:
            executor.spin_once(timeout_sec=0.05)
        first = clock.now().nanoseconds
        while time.monotonic() < begin + seconds:
            executor.spin_once(timeout_sec=0.05)
        last = clock.now().nanoseconds
        # the odometry heard in the window gets 0.2 s more to be answered
        for _ in range(4):
            executor.spin_once(timeout_sec=0.05)
    finally:
        stop_processes(started)
        executor.shutdown()
        listener.destroy_node()
        end_context(context)
    return _answered(heard, first, last)


def _start_answering(answerer: str, rate: float, seconds: float,
                     log_dir: Path) -> List[subprocess.Popen]:
    """Start the base and the answerer (with its reference, for the controller)."""
    ros = ['--ros-args', '--log-level', 'error']
    commands_line = {
        'simulator': [*ros, '-p', f'physics_rate:={rate}', '-p', f'odom_rate:={rate}',
                      '-p', 'cmd_vel_stamped:=true'],
        'trajectory_publisher': [*ros, '-p', f'duration:={seconds + START_TIMEOUT}'],
        'controller': [*ros, '-p', 'trigger:=odometry', '-p', 'reference_source:=path',
                       '-p', 'cmd_vel_stamped:=true', '-p', f'control_rate:={rate}'],
    }
    names = ['simulator'] + (['trajectory_publisher', 'controller']
                             if answerer == 'controller' else [])
    started = []
    try:
        for name in names:
            code = NODE.format(module=name)
            started.append(start_process(log_dir / f'{name}.log',
                                         [sys.executable, '-c', code, *commands_line[name]]))
        if answerer == 'relay':
            started.append(start_process(log_dir / 'relay.log',
                                         [sys.executable, '-c', RELAY, *ros]))
    except BaseException:
        stop_processes(started)
        raise
    return started


def _answered(heard: Dict[str, List[Tuple[int, bytes]]], first: int,
              last: int) -> Tuple[float, List[float]]:
    """Return the share of the odometry heard in [first, last) answered, and the latencies."""
    stamps = {topic: [(arrival, conv.header_stamp_nanoseconds(
                          bag.deserialize(data, bag.type_name(kind))))
                      for arrival, data in heard[topic]]
              for topic, kind in (('cmd_vel', TwistStamped), ('odom', Odometry))}
    commands: Dict[int, int] = {}
    for arrival, stamp in stamps['cmd_vel']:
        commands.setdefault(stamp, arrival)
    sent = [(arrival, stamp) for arrival, stamp in stamps['odom'] if first <= arrival < last]
    latencies = [(commands[stamp] - arrival) / conv.NANOSECONDS for arrival, stamp in sent
                 if stamp in commands]
    return (len(latencies) / len(sent) if sent else 0.0), latencies


def start_process(log: Path, command: List[str]) -> subprocess.Popen:
    """Start ``command``, its output (and errors) to the file ``log``."""
    with log.open('w') as out:
        return subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT)


def stop_processes(started: List[subprocess.Popen]) -> None:
    """Stop the processes as a user would (SIGINT), killing those that do not end."""
    for process in started:
        process.send_signal(signal.SIGINT)
    for process in started:
        try:
            process.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def cpu_seconds(pid: int) -> float:
    """Return a process's CPU time so far [s] (user and system, ``/proc/PID/stat``)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rpartition(')')[2].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def lockstep_across_processes(scenario_path: Path, log_dir: Path,
                              cpu: Optional[Dict[str, float]] = None) -> float:
    """
    Return the steps per second of a lockstep run with each node in its own process.

    The three nodes run from their parameter file as a user starts them
    (:func:`~.harness.node_parameters`), a :class:`~.harness.RunCollector` here
    hears the run; the rate counts from the first ground truth to the last. ``cpu``, if
    given, gets each process's CPU seconds per counted step (``collector``: this one).
    """
    scenario = load_scenario(scenario_path)
    params = write_parameter_file(log_dir / 'lockstep_parameters.yaml', node_parameters(
        scenario_path, scenario, lockstep=True, listeners=1))
    expected = int(round(scenario.duration * scenario.control_rate)) + 1
    context = init_context('error')
    collector = RunCollector(context=context)
    executor = make_executor(context, events=True)
    executor.add_node(collector)
    started = []
    names = ('trajectory_publisher', 'controller', 'simulator')
    try:
        for name in names:
            started.append(start_process(log_dir / f'lockstep_{name}.log', [
                sys.executable, '-c', NODE.format(module=name), '--ros-args',
                '--log-level', 'error', '--params-file', str(params)]))
        deadline = time.monotonic() + START_TIMEOUT
        while not collector.record.truth and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        begin, first = time.monotonic(), len(collector.record.truth)
        before = [cpu_seconds(p.pid) for p in started] + [time.process_time()]
        deadline = begin + START_TIMEOUT + 10.0 * scenario.duration
        while len(collector.record.truth) < expected and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        steps = len(collector.record.truth) - first
        if cpu is not None and steps > 0:
            after = [cpu_seconds(p.pid) for p in started] + [time.process_time()]
            cpu.update(zip((*names, 'collector'),
                           ((b - a) / steps for a, b in zip(before, after))))
        return steps / (time.monotonic() - begin) if steps > 0 else 0.0
    finally:
        stop_processes(started)
        executor.shutdown()
        collector.destroy_node()
        end_context(context)


def ping_pong_across(steps: int, log_dir: Path) -> float:
    """
    Return round trips per second between this process and a bare relay process.

    The floor of a lockstep step across processes: Odometry out, the relay's TwistStamped
    back (:class:`Relay`), nothing computed on either side.
    """
    context = init_context('error')
    ping = Node('ping', context=context)
    answers: List[object] = []
    publisher = ping.create_publisher(Odometry, 'odom', 10)
    ping.create_subscription(TwistStamped, 'cmd_vel', answers.append, 10)
    executor = make_executor(context, events=True)
    executor.add_node(ping)
    started = [start_process(log_dir / 'ping_pong_relay.log',
                             [sys.executable, '-c', RELAY, '--ros-args', '--log-level', 'error'])]
    try:
        deadline = time.monotonic() + START_TIMEOUT
        while not answers and time.monotonic() < deadline:   # matched both ways
            publisher.publish(Odometry())
            executor.spin_once(timeout_sec=0.05)
        answers.clear()
        start = time.perf_counter()
        for k in range(steps):
            publisher.publish(Odometry())
            while len(answers) <= k and time.perf_counter() - start < START_TIMEOUT:
                executor.spin_once(timeout_sec=1.0)
        return len(answers) / (time.perf_counter() - start)
    finally:
        stop_processes(started)
        executor.shutdown()
        ping.destroy_node()
        end_context(context)


def floor(node_class):
    """
    Return a factory of a floor node on sim time, as the controller of :func:`controller` is.

    The same clock for both: rclpy's /clock subscription and its callback are then in the
    floor too, not counted against the controller alone.
    """
    def make(context):
        return node_class(context=context,
                          parameter_overrides=[Parameter('use_sim_time', value=True)])
    return make


class ReferenceRelay(Node):
    """A lockstep step's reference, no trajectory: both halves, stamped as each /clock in."""

    def __init__(self, **kwargs):
        super().__init__('reference_relay', **kwargs)
        halves = ((self.create_publisher(Odometry, 'reference/odom', 10), Odometry()),
                  (self.create_publisher(AccelStamped, 'reference/accel', 10), AccelStamped()))

        def on_clock(msg):
            for publisher, half in halves:
                half.header.stamp = msg.clock
                publisher.publish(half)
        self.create_subscription(Clock, '/clock', on_clock, 10)


class StepRelay(Node):
    """A lockstep step's answer, no law: once odometry and both halves of a stamp are in."""

    def __init__(self, **kwargs):
        super().__init__('step_relay', **kwargs)
        self._pub = self.create_publisher(TwistStamped, 'cmd_vel', 10)
        self._latest: Dict[str, Tuple[int, int]] = {}
        self._answered: Optional[Tuple[int, int]] = None
        for msg_type, topic in ((Odometry, 'odom'), (Odometry, 'reference/odom'),
                                (AccelStamped, 'reference/accel')):
            self.create_subscription(msg_type, topic,
                                     lambda msg, topic=topic: self._take(topic, msg), 10)

    def _take(self, topic: str, msg) -> None:
        self._latest[topic] = stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        if len(self._latest) == 3 and len(set(self._latest.values())) == 1 and \
                stamp != self._answered:
            self._answered = stamp
            out = TwistStamped()
            out.header.stamp = msg.header.stamp
            self._pub.publish(out)


def lockstep_relays_across(steps: int, log_dir: Path) -> float:
    """
    Return the lockstep steps per second of this process and two bare relay processes.

    The floor of a lockstep step's messages across processes, nothing computed: this
    process is the base (/clock and odometry of step k out, the step's command awaited),
    :class:`ReferenceRelay` answers /clock with the reference halves, :class:`StepRelay`
    answers once the odometry and both halves of the step are in.
    """
    context = init_context('error')
    base = Node('lockstep_base', context=context)
    clock, odom = (base.create_publisher(Clock, '/clock', 10),
                   base.create_publisher(Odometry, 'odom', 10))
    answered: List[int] = []
    base.create_subscription(TwistStamped, 'cmd_vel',
                             lambda msg: answered.append(msg.header.stamp.sec), 10)
    executor = make_executor(context, events=True)
    executor.add_node(base)
    started = [start_process(log_dir / f'{name}.log', [
        sys.executable, '-c', FLOOR_NODE.format(node=node.__name__, name=name),
        '--ros-args', '--log-level', 'error'])
        for node, name in ((ReferenceRelay, 'reference_relay'), (StepRelay, 'step_relay'))]

    def step(k: int, timeout: float) -> bool:
        tick, robot = Clock(), Odometry()
        tick.clock.sec = robot.header.stamp.sec = k
        clock.publish(tick)
        odom.publish(robot)
        deadline = time.perf_counter() + timeout
        while (not answered or answered[-1] != k) and time.perf_counter() < deadline:
            executor.spin_once(timeout_sec=timeout)
        return bool(answered) and answered[-1] == k
    try:
        deadline, k = time.monotonic() + START_TIMEOUT, 1
        while not (step(k, 0.2) and step(k + 1, 1.0)):
            k += 2    # until two steps in a row are answered: every subscription matched
            if time.monotonic() > deadline:
                return 0.0
        start, done = time.perf_counter(), 0
        while done < steps and step(k + 2 + done, START_TIMEOUT):
            done += 1
        return done / (time.perf_counter() - start)
    finally:
        stop_processes(started)
        executor.shutdown()
        base.destroy_node()
        end_context(context)


def controller(values: Dict[str, object]):
    """Return a factory of the controller on sim time, odometry trigger, with ``values``."""
    def make(context):
        from ..nodes.controller import Controller
        overrides = {'use_sim_time': True, 'trigger': 'odometry', 'cmd_vel_stamped': True,
                     **values}
        return Controller(context=context, parameter_overrides=[
            Parameter(name, value=value) for name, value in overrides.items()])
    return make


def core_cycle(scenario: Scenario, cycles: int = 750) -> float:
    """Return the mean seconds of one Tracker.step (supervision and law, no ROS) on a scenario."""
    return statistics.fmean(step_times(scenario, cycles))


def real_base(scenario: Scenario) -> Scenario:
    """Return ``scenario`` with the controller node's defaults: the real-base defaults."""
    values = {spec.name: spec.default for spec in specs()}
    return replace(scenario, controller=settings_from(values).law)


def engine_rate(scenario: Scenario) -> float:
    """Return MuJoCo steps per second of the scenario's model stepped alone (the floor)."""
    spec = scenario.robot_spec()
    plant = MujocoPlant(scenario.physics, spec.geometry, 1.0 / scenario.physics_rate,
                        scenario.initial_pose(), 0.0)
    steps = int(round(scenario.duration * scenario.physics_rate))
    return steps / seconds_of(lambda: plant.step_engine(steps))


def offline_rate(scenario: Scenario, runs: int) -> float:
    """Return plant robot-steps per second of ``runs`` seeds (1: the scalar runner)."""
    steps = int(round(scenario.duration * scenario.physics_rate)) * runs
    if runs == 1:
        return steps / seconds_of(lambda: simulate(scenario))
    batch = [replace(scenario, seed=scenario.seed + i) for i in range(runs)]
    return steps / seconds_of(lambda: simulate_batch(batch))


# --- all -----------------------------------------------------------------------------------

def lockstep_scenario(directory: str, rate: float, duration: Optional[float]) -> Path:
    """Write paper_circle at ``rate`` Hz (physics four times that) into ``directory``."""
    path = write_variant('paper_circle', directory, file_name='lockstep.yaml')
    data = yaml.safe_load(path.read_text())
    data.update(control_rate=rate, physics_rate=4 * rate)
    if duration is not None:
        data.update(duration=duration, disturbances=[])
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def run_bench(repeats: int = 3, quick: bool = False,
              progress: Optional[Callable[[str], None]] = None) -> List[Figure]:
    """Measure every figure ``repeats`` times; ``progress`` gets each line as it is done."""
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    figures: List[Figure] = []

    def add(figure: Figure) -> None:
        figures.append(figure)
        if progress is not None:
            progress(figure.line())

    with tempfile.TemporaryDirectory() as directory:
        _analysis_figures(add, repeats, quick, Path(directory))
        _lockstep_figures(add, repeats, quick, Path(directory))
    _offline_figures(add, repeats, quick)
    with tempfile.TemporaryDirectory() as directory:
        _answer_figures(add, repeats, quick, Path(directory))
    _node_figures(add, repeats, quick)
    return figures


def _analysis_figures(add, repeats: int, quick: bool, directory: Path) -> None:
    """Measure the analysis of a short and a long bag, against the mcap library reading it."""
    short, long = (3.0, 30.0) if quick else (30.0, 600.0)
    times = {}
    for seconds in (short, long):
        path = directory / f'run_{seconds:g}'
        count = write_run(path, seconds)
        analyze_bag(path)    # warm up: rosbags builds its decoders on first use
        runs = repeated(repeats, lambda: seconds_of(lambda: analyze_bag(path)))
        floors = repeated(repeats, lambda: seconds_of(lambda: mcap_floor(path)))
        times[seconds] = statistics.median(runs)
        add(Figure(f'analysis of a {seconds:g} s bag ({count} messages)', 'k msg/s',
                   tuple(count / t / 1e3 for t in runs), 'mcap reader',
                   tuple(count / t / 1e3 for t in floors)))
    add(Figure(f'analysis: {long / short:g}x the bag takes', 'x the time',
               (times[long] / times[short],)))


def _lockstep_figures(add, repeats: int, quick: bool, directory: Path) -> None:
    """Measure lockstep in one process (with and without a recorder) and across processes."""
    scenario = lockstep_scenario(str(directory), 100.0, 3.0 if quick else None)
    steps = int(round(load_scenario(scenario).duration * 100.0)) + 1
    for record in (False, True):
        rates = []
        for k in range(repeats):
            bag_path = directory / f'lockstep_{record}_{k}' if record else None
            run = run_in_process(scenario, log_level='error', bag_path=bag_path)
            rates.append(run.steps / run.wall_time)
        floors = repeated(repeats, lambda: ping_pong(steps))
        add(Figure(f'lockstep at 100 Hz, {steps} steps' + (', recorded' if record else ''),
                   'steps/s', tuple(rates), 'ping-pong', floors))
    scenario = lockstep_scenario(str(directory), 100.0, 3.0 if quick else None)
    across = repeated(repeats, lambda: lockstep_across_processes(scenario, directory))
    add(Figure('lockstep across processes, paper_circle at 100 Hz', 'steps/s', across,
               'ping-pong across processes',
               repeated(repeats, lambda: ping_pong_across(steps, directory))))
    add(Figure('lockstep across processes, 100 Hz, topology floor', 'steps/s', across,
               'its messages relayed',
               repeated(repeats, lambda: lockstep_relays_across(steps, directory))))
    scenario = lockstep_scenario(str(directory), 50.0, 3.0 if quick else None)
    add(Figure('lockstep across processes, paper_circle at 50 Hz', 'steps/s',
               repeated(repeats, lambda: lockstep_across_processes(scenario, directory))))


def _offline_figures(add, repeats: int, quick: bool) -> None:
    """Measure the core's cycle, the offline and batch runners, and a physics base."""
    paper = load_scenario(PAPER_SCENARIO)
    alone = repeated(repeats, lambda: core_cycle(paper) * 1e6)
    add(Figure(f"Tracker.step, the paper's law ({PAPER_SCENARIO})", 'us', alone))
    add(Figure(f'Tracker.step, real-base defaults ({PAPER_SCENARIO})', 'us',
               repeated(repeats, lambda: core_cycle(real_base(paper)) * 1e6),
               "the paper's law alone", alone))
    offline = load_scenario('paper_circle')
    runs = 1000
    if quick:
        offline, runs = replace(offline, duration=3.0), 50
    scalar = repeated(repeats, lambda: offline_rate(offline, 1) / 1e3)
    add(Figure('offline runner, paper_circle', 'k steps/s', scalar))
    add(Figure(f'batch runner, paper_circle, {runs} runs', 'k steps/s',
               repeated(repeats, lambda: offline_rate(offline, runs) / 1e3),
               'scalar runner', scalar))
    physical = replace(load_scenario('burger_circle'), duration=3.0 if quick else 60.0)
    add(Figure(f'offline runner, burger_circle on MuJoCo, {physical.duration:g} s at '
               f'{physical.physics_rate:g} Hz', 'k steps/s',
               repeated(repeats, lambda: offline_rate(physical, 1) / 1e3), 'mj_step alone',
               repeated(repeats, lambda: engine_rate(physical) / 1e3)))


def _answer_figures(add, repeats: int, quick: bool, directory: Path) -> None:
    """Measure the odometry answered and the latency across processes, against a relay."""
    seconds = 2.0 if quick else 10.0
    rate = ANSWER_RATE
    runs = {who: [answers(who, rate, seconds, directory) for _ in range(repeats)]
            for who in ('controller', 'relay')}
    shares = {who: tuple(100.0 * share for share, _ in found) for who, found in runs.items()}
    add(Figure(f'odometry answered across processes, {rate:g} Hz', '%',
               shares['controller'], 'relay', shares['relay']))
    for share in (0.5, 0.99):
        late = {who: tuple(1e3 * nearest_rank(latencies, share) for _, latencies in found)
                for who, found in runs.items()}
        add(Figure(f'answer latency, p{100 * share:g}, {rate:g} Hz', 'ms',
                   late['controller'], 'relay', late['relay']))


def _node_figures(add, repeats: int, quick: bool) -> None:
    """Measure the controller node's CPU per cycle, against a relay's and its topics'."""
    cycles = 200 if quick else 2000
    context = init_context('error')
    try:
        relay = [node_cycle(context, floor(Relay), cycles)[0] * 1e6 for _ in range(repeats)]
        topics = [node_cycle(context, floor(TopicsRelay), cycles)[0] * 1e6
                  for _ in range(repeats)]
        paper = values_from(load_scenario(PAPER_SCENARIO).controller)
        for label, values in (('paper law', paper), ('real-base defaults', {})):
            cpu = [node_cycle(context, controller(values), cycles)[0] * 1e6
                   for _ in range(repeats)]
            add(Figure(f'node cycle (CPU), {label}', 'us', tuple(cpu), 'relay', tuple(relay)))
        add(Figure('node cycle (CPU), real-base defaults, topics floor', 'us', tuple(cpu),
                   'its topics relayed', tuple(topics)))
    finally:
        end_context(context)
