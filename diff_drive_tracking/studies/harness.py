"""
Launch-free runs of the nodes in this process, the way a user scripts an integration test.

- :func:`node_parameters` turns a scenario into the parameters of the three nodes, and
  :func:`write_parameter_file` into the ROS parameter YAML that ``--params-file`` reads;
  :func:`recorder_parameters` gives the recorder's.
- :class:`RunCollector` is a node that listens to a run (ground truth, reference, tracking
  error) and computes the run's metrics with :class:`~..bags.analysis.RunRecord`, the same
  code that analyses a bag.
- :class:`Graph` holds nodes on one context and executor and tears them down together;
  :meth:`Graph.add_loop` adds one robot's trajectory publisher, controller and listener,
  :meth:`Graph.run` spins until the run is over and everything published is heard, and
  :func:`node_run` gives the outcome from the collector or the recorder's bag.
- :func:`run_in_process` runs one scenario through the three nodes (and, optionally, the
  recorder); :func:`~.fleet.run_fleet` runs several robots on the same pieces.
"""

from dataclasses import dataclass
from pathlib import Path
import time
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.task import Future
from std_msgs.msg import Float64MultiArray
import yaml

from ..bags import bag
from ..bags.analysis import analyze_bag, BagRun, RunRecord
from ..boundary import conversions as conv
from ..boundary.scenario_file import find_scenario, load_scenario
from ..core.laws import Law
from ..core.metrics import TrackingMetrics
from ..core.parameters.controller import values_from
from ..core.scenario import Scenario
from ..nodes.controller import Controller
from ..nodes.node_main import deliver_last, end_context, init_context, make_executor
from ..nodes.parameters import overrides
from ..nodes.recorder import Recorder
from ..nodes.simulator import Simulator
from ..nodes.trajectory_publisher import TrajectoryPublisher

LOCKSTEP_CLOCK_START = 1.0    # [s] first /clock of a lockstep run (0 means "no clock")
REAL_TIME_START_DELAY = 1.0   # [s] real time: the reference starts once the loop is up
REAL_TIME_REFERENCE_FACTOR = 4  # real time: reference samples per control period


def node_parameters(scenario_path: Union[str, Path], scenario: Scenario, *,
                    lockstep: bool = True, listeners: int = 0,
                    clock_listeners: int = 0) -> Dict[str, Dict[str, Any]]:
    """
    Return the parameters of the three nodes that run ``scenario``.

    :param scenario_path: the scenario file (given to simulator and trajectory publisher)
    :param scenario: the same scenario, loaded (its controller section is used)
    :param lockstep: simulator owns the clock, controller runs per odometry message
    :param listeners: lockstep: odometry subscribers besides the controller (collectors,
        recorders) that the simulator waits for before the first step
    :param clock_listeners: lockstep: /clock subscriptions besides the trajectory
        publisher's and the controller's (a recorder on sim time has two)
    :return: {node name: {parameter: value}}
    """
    controller = {
        **values_from(scenario.controller),
        'control_rate': scenario.control_rate,
        'trigger': 'odometry',
        'cmd_vel_stamped': lockstep,
        # lockstep steps only when the controller answers each odometry message: it must
        # get every one, resent if lost (a best-effort reader can miss the first after
        # matching, and the step then waits for the simulator's timeout)
        'odometry_reliability': 'reliable' if lockstep else 'best_effort',
    }
    simulator = {'scenario': str(scenario_path), 'lockstep': lockstep,
                 'cmd_vel_stamped': lockstep, 'lockstep_subscribers': 1 + listeners,
                 'lockstep_clock_subscribers': 2 + clock_listeners}
    # a scenario puts its reference where it is, the robot perhaps off it (start_offset)
    publisher = {'scenario': str(scenario_path), 'publish_rate': scenario.control_rate,
                 'anchor': 'fixed'}
    if not lockstep:
        # the controller answers each odometry message as soon as a reference at or after
        # its stamp is in: publishing the reference faster keeps that wait short
        publisher['start_delay'] = REAL_TIME_START_DELAY
        publisher['publish_rate'] = REAL_TIME_REFERENCE_FACTOR * scenario.control_rate
        simulator['start_delay'] = REAL_TIME_START_DELAY
    if lockstep:
        controller['use_sim_time'] = True
        publisher['use_sim_time'] = True
        # the trajectory starts at the simulator's first step, whichever /clock it sees first
        publisher['start_time'] = LOCKSTEP_CLOCK_START
        simulator['clock_start'] = LOCKSTEP_CLOCK_START
    return {'trajectory_publisher': publisher, 'controller': controller,
            'simulator': simulator}


RECORDER_CLOCK_SUBSCRIPTIONS = 2   # a recorder on sim time: its time source and /clock itself


def recorder_parameters(output: Union[str, Path], scenario_path: Union[str, Path],
                        scenario: Scenario, *, lockstep: bool = True) -> Dict[str, Any]:
    """
    Return the recorder's parameters for recording ``scenario`` into the bag ``output``.

    In lockstep the recorder is on sim time and subscribes to ``odom`` last, so the
    simulator (counting it in ``lockstep_subscribers``) starts once it hears everything.
    """
    values = {'output': str(output), 'scenario': str(scenario_path),
              'law': scenario.controller.law.value}
    if lockstep:
        values['use_sim_time'] = True
        values['subscribe_last'] = ['odom']
    return values


def write_parameter_file(path: Union[str, Path], parameters: Dict[str, Dict[str, Any]]) -> Path:
    """Write node parameters as a ROS 2 parameter file (``--params-file``); return its path."""
    path = Path(path)
    document = {node: {'ros__parameters': values} for node, values in parameters.items()}
    with path.open('w', encoding='utf-8') as stream:
        yaml.safe_dump(document, stream, sort_keys=False)
    return path


QUEUE = 5000   # subscription depth: a listener that falls behind a lockstep run loses nothing


class RunCollector(Node):
    """
    Listens to a run and keeps what its metrics need, in a :class:`~..bags.analysis.RunRecord`.

    It subscribes to ``odom`` only once its reference and ground-truth subscriptions have
    publishers: a lockstep simulator waiting for its odometry subscribers then also waits
    for this listener to be matched to the trajectory publisher, which it cannot see
    itself (discovery between processes can take seconds).
    """

    def __init__(self, **kwargs):
        super().__init__('run_collector', **kwargs)
        self.record = RunRecord()
        self._needed = [
            self._listen(Odometry, 'ground_truth'),
            self._listen(Odometry, 'reference/odom'),
            self._listen(AccelStamped, 'reference/accel'),
        ]
        self._listen(Float64MultiArray, 'tracking_error')
        self._gate = self.create_timer(0.02, self._subscribe_odometry_when_matched)

    def _listen(self, msg_type, role: str):
        # raw bytes, decoded by the bags' decoder: the same objects analyze_bag reads
        name = bag.type_name(msg_type)
        return self.create_subscription(
            msg_type, role, lambda data: self.record.add(role, bag.deserialize(data, name)),
            QUEUE, raw=True)

    def _subscribe_odometry_when_matched(self) -> None:
        if all(s.get_publisher_count() >= 1 for s in self._needed):
            self.destroy_timer(self._gate)
            self._listen(Odometry, 'odom')

    def metrics(self) -> TrackingMetrics:
        """Compute the run's metrics: ground truth against the reference (eq. 17)."""
        return self.record.metrics()

    def last_error(self) -> Optional[Dict[str, float]]:
        """Return the controller's last published tracking error, if any."""
        return self.record.last_error()


@dataclass(frozen=True)
class NodeRun:
    """The outcome of a run through the nodes."""

    scenario: Scenario
    metrics: TrackingMetrics
    steps: int                  # ground-truth samples received
    wall_time: float            # [s]
    last_error: Optional[Dict[str, float]]
    bag: Optional[Path] = None              # the run's bag, when it was recorded
    bag_counts: Optional[Dict[str, int]] = None   # messages written per topic
    record: Optional[RunRecord] = None      # what the collector heard (other windows)
    analysis: Optional[BagRun] = None       # a recorded lockstep run: its analysed bag


class RunInterrupted(Exception):
    """A run stopped on request (SIGINT, SIGTERM) before it finished; its bag is closed."""


class RunStalled(TimeoutError):
    """A run that stopped making progress, or one of whose nodes gave up, before its end."""


QUIET_PERIOD = 0.2   # [s] a finished run is over once the recorder got nothing for this long
IN_PROCESS_SETTLE = 0.1   # [s] the simulator's lockstep_settle when all nodes share a process
ACK_TIMEOUT = 5.0   # [s] bound on waiting for a node's samples to be acknowledged
CHECK_PERIOD = 0.02   # [s, wall time] how often a run checks whether it is over
# [s, wall time] a run whose progress stays put this long has stalled: longer than the
# simulator's lockstep_timeout, and than discovery before the first step under load
STALL_TIMEOUT = 30.0
WALL_CLOCK = Clock(clock_type=ClockType.STEADY_TIME)


def recorded_steps(recorder: Recorder) -> Callable[[], Tuple[int, int]]:
    """Return a function giving the ground-truth and reference messages written so far."""
    truth, reference = (recorder.resolve_topic_name(name)
                        for name in ('ground_truth', 'reference/odom'))

    def steps() -> Tuple[int, int]:
        counts = recorder.bag.counts if recorder.bag is not None else {}
        return counts.get(truth, 0), counts.get(reference, 0)
    return steps


def spin_until(executor, host: Node, condition: Callable[[], bool], *, timeout: float,
               should_stop: Optional[Callable[[], bool]], what: str,
               progress: Callable[[], str],
               failure: Optional[Callable[[], Optional[str]]] = None,
               stall_timeout: float = STALL_TIMEOUT) -> None:
    """
    Spin ``executor`` until ``condition()``; RunInterrupted on a stop, TimeoutError after timeout.

    The executor spins in C++ until a future completes: a wall-clock timer on ``host``, not a
    Python loop around every event, checks for the end, a stop request or the timeout.

    :param what: the run, for the messages; ``progress()`` says how far it got
    :param failure: says why the run cannot go on (a node gave up), None while it can
    :param stall_timeout: [s, wall time] RunStalled once ``progress()`` said the same for
        this long, or at once when ``failure()`` says something
    """
    start = time.monotonic()
    finished = Future()
    seen = {'progress': None, 'since': start}

    def stalled() -> Optional[str]:
        reason = failure() if failure is not None else None
        if reason:
            return f'{what} stopped ({progress()}): {reason}'
        now, said = time.monotonic(), progress()
        if said != seen['progress']:
            seen.update(progress=said, since=now)
        elif now - seen['since'] > stall_timeout:
            return f'{what} made no progress for {stall_timeout:g} s ({said})'
        return None

    def check():
        if finished.done():
            return
        if should_stop is not None and should_stop():
            finished.set_exception(RunInterrupted(f'{what} interrupted'))
        elif time.monotonic() - start > timeout:
            msg = f'{what} did not finish within {timeout:g} s ({progress()})'
            finished.set_exception(TimeoutError(msg))
        elif condition():
            finished.set_result(True)
        else:
            reason = stalled()
            if reason is not None:
                finished.set_exception(RunStalled(reason))

    timer = host.create_timer(CHECK_PERIOD, check, clock=WALL_CLOCK)
    try:
        # (without a timeout, rclpy's EventsExecutor never returns here)
        executor.spin_until_future_complete(finished, timeout_sec=timeout + 1.0)
    finally:
        host.destroy_timer(timer)
    if not finished.done():
        check()
    finished.result()


def wait_until_heard(executor, host: Node, total: Callable[[], int], nodes: Sequence[Node],
                     timeout: float) -> None:
    """
    Return once the listeners (recorders, collectors) hold every message the nodes published.

    The last messages may still be on their way when a run is over: wait until every
    publisher's samples are acknowledged (then they are in the listeners' queues), and spin
    until ``total()``, what the listeners hold, stays put for QUIET_PERIOD. A run then ends
    with everything heard, whatever the executor did first: the same run, the same record.
    """
    for node in nodes:
        deliver_last(node, ACK_TIMEOUT)
    state = {'total': -1, 'since': time.monotonic()}

    def quiet():
        now = total()
        if now != state['total']:
            state['total'], state['since'] = now, time.monotonic()
        return time.monotonic() - state['since'] >= QUIET_PERIOD

    spin_until(executor, host, quiet, timeout=timeout, should_stop=None,
               what='the last messages', progress=lambda: f'{total()} messages heard')


def recorded_total(recorders: Sequence[Recorder]) -> Callable[[], int]:
    """Return a function giving the messages the recorders wrote so far."""
    return lambda: sum(sum(r.counts.values()) for r in recorders)


def heard_total(records: Sequence[RunRecord]) -> Callable[[], int]:
    """Return a function giving the samples the collectors' records hold so far."""
    return lambda: sum(len(r.truth) + len(r.references) + len(r.errors) + len(r.odometry)
                       for r in records)


def node_run(scenario: Scenario, wall: float, *, collector: Optional[RunCollector] = None,
             recorder: Optional[Recorder] = None) -> NodeRun:
    """
    Return a finished run's outcome: from what ``collector`` heard, else from the bag.

    Without a collector the recorder is stopped and its bag analysed (a recorded lockstep
    run, every step in its bag); with one, the bag (if any) is only named.
    """
    if collector is not None:
        return NodeRun(scenario, collector.metrics(), len(collector.record.truth), wall,
                       collector.last_error(), recorder.output if recorder else None,
                       recorder.counts if recorder else None, collector.record)
    recorder.stop()
    analysed = analyze_bag(recorder.output)
    return NodeRun(scenario, analysed.metrics, len(analysed.record.truth), wall,
                   analysed.record.last_error(), recorder.output, analysed.counts,
                   analysed.record, analysed)


@dataclass
class Loop:
    """One robot's nodes in a :class:`Graph`: reference, controller and its listeners."""

    scenario: Scenario
    publisher: TrajectoryPublisher
    controller: Controller
    collector: Optional[RunCollector]
    recorder: Optional[Recorder]

    def heard(self) -> Tuple[int, int]:
        """Return the ground-truth and reference samples its listener holds so far."""
        if self.collector is not None:
            record = self.collector.record
            return len(record.truth), len(record.references)
        return recorded_steps(self.recorder)()

    def outcome(self, wall: float) -> NodeRun:
        """Return what the run measured (see :func:`node_run`)."""
        return node_run(self.scenario, wall, collector=self.collector, recorder=self.recorder)


class Graph:
    """
    Nodes in this process on one context and one executor, torn down together.

    Use it as a context manager: on leaving, the recorders are stopped (their bags closed),
    every node is destroyed and the context shut down, however the run ended.
    """

    def __init__(self, *, log_level: str = 'info', domain_id: Optional[int] = None,
                 events_executor: bool = True):
        self._log_level, self._domain_id = log_level, domain_id
        self._events_executor = events_executor
        self.nodes: List[Node] = []
        self.recorders: List[Recorder] = []
        self.collectors: List[RunCollector] = []

    def __enter__(self) -> 'Graph':
        self.context = init_context(self._log_level, self._domain_id)
        return self

    def __exit__(self, *exc) -> None:
        for recorder in self.recorders:
            recorder.stop()
        for node in self.nodes:
            node.destroy_node()
        end_context(self.context)

    def failure(self) -> Optional[str]:
        """Return the first node's fault (``failure``: the node gave up), None for none."""
        return next((f'{node.get_name()}: {node.failure}' for node in self.nodes
                     if getattr(node, 'failure', None)), None)

    def add(self, cls, parameters: Dict[str, Any], namespace: Optional[str] = None):
        """Create node ``cls`` with ``parameters`` in this graph and return it."""
        extra = {} if namespace is None else {'namespace': namespace}
        node = cls(context=self.context, parameter_overrides=overrides(parameters), **extra)
        self.nodes.append(node)
        if isinstance(node, Recorder):
            self.recorders.append(node)
        return node

    def add_collector(self, namespace: Optional[str] = None) -> RunCollector:
        """Add a :class:`RunCollector` (in ``namespace``) and return it."""
        extra = {} if namespace is None else {'namespace': namespace}
        collector = RunCollector(context=self.context, **extra)
        self.nodes.append(collector)
        self.collectors.append(collector)
        return collector

    def add_loop(self, path: Path, scenario: Scenario, parameters: Dict[str, Dict[str, Any]],
                 *, collect: bool, bag_path: Optional[Union[str, Path]] = None,
                 lockstep: bool = True, namespace: Optional[str] = None) -> Loop:
        """Add one robot's trajectory publisher and controller, a collector and a recorder."""
        collector = self.add_collector(namespace) if collect else None
        publisher = self.add(TrajectoryPublisher, parameters['trajectory_publisher'],
                             namespace)
        controller = self.add(Controller, parameters['controller'], namespace)
        recorder = None
        if bag_path is not None:
            recorder = self.add(Recorder, recorder_parameters(bag_path, path, scenario,
                                                              lockstep=lockstep), namespace)
        return Loop(scenario, publisher, controller, collector, recorder)

    def run(self, done: Callable[[], bool], *, timeout: float,
            should_stop: Optional[Callable[[], bool]], what: str,
            progress: Callable[[], str], lockstep: bool = True) -> float:
        """
        Spin until ``done()``, then until the listeners hold everything; return the wall time.

        :raises RunInterrupted: when ``should_stop()`` says so
        :raises RunStalled: when a node failed (a controller's fault, a stalled simulator)
            or ``progress()`` stayed put for STALL_TIMEOUT
        :raises TimeoutError: after ``timeout`` [s, wall time]
        """
        executor = make_executor(self.context, self._events_executor)
        for node in self.nodes:
            executor.add_node(node)
        host = self.nodes[0]
        start = time.monotonic()
        spin_until(executor, host, done, timeout=timeout, should_stop=should_stop,
                   what=what, progress=progress, failure=self.failure)
        wall = time.monotonic() - start
        if self.recorders:
            wait_until_heard(executor, host, recorded_total(self.recorders), self.nodes,
                             timeout)
        elif lockstep:
            wait_until_heard(executor, host, heard_total([c.record for c in self.collectors]),
                             self.nodes, timeout)
        return wall


def run_in_process(scenario_name: Union[str, Path], *, law: Optional[Law] = None,
                   lockstep: bool = True, timeout: float = 300.0,
                   bag_path: Optional[Union[str, Path]] = None, events_executor: bool = True,
                   should_stop: Optional[Callable[[], bool]] = None,
                   log_level: str = 'info', domain_id: Optional[int] = None) -> NodeRun:
    """
    Run a scenario through the three nodes in this process.

    :param scenario_name: scenario file or name
    :param law: run this variant instead of the scenario's
    :param lockstep: simulator owns the clock (deterministic, faster than real time);
        False runs everything on the wall clock at the scenario's rates
    :param timeout: wall-clock limit [s]; a run that does not finish raises TimeoutError
    :param bag_path: record the run with the recorder node into this new bag directory
    :param events_executor: spin with rclpy's EventsExecutor instead of the
        SingleThreadedExecutor (same messages, faster here)
    :param should_stop: polled while the run goes; True ends it with RunInterrupted
    :param log_level: the nodes' log level (debug, info, warn, error, fatal)
    :param domain_id: the ROS domain of the run; None for ROS_DOMAIN_ID
    :return: metrics from ground truth and reference, computed by the core: from what a
        collector node heard, or, for a recorded lockstep run, from its bag
    :raises BagError: if ``bag_path`` exists already
    """
    path = find_scenario(scenario_name)
    scenario = load_scenario(path)
    if law is not None:
        scenario = scenario.with_law(law)
    recording = bag_path is not None
    # a recorded lockstep run is measured from its bag: no collector hears it as well
    collecting = not (recording and lockstep)
    parameters = node_parameters(path, scenario, lockstep=lockstep,
                                 listeners=int(recording) + int(collecting),
                                 clock_listeners=RECORDER_CLOCK_SUBSCRIPTIONS
                                 if recording and lockstep else 0)
    if lockstep:
        # one process, one participant: the nodes find each other at once
        parameters['simulator']['lockstep_settle'] = IN_PROCESS_SETTLE
    with Graph(log_level=log_level, domain_id=domain_id,
               events_executor=events_executor) as graph:
        loop = graph.add_loop(path, scenario, parameters, collect=collecting,
                              bag_path=bag_path, lockstep=lockstep)
        simulator = graph.add(Simulator, parameters['simulator'])
        expected = int(round(scenario.duration * scenario.control_rate)) + 1

        def done():
            if lockstep:
                # a controller following the Path does not wait for the stream, so the
                # stream (kept for the metrics) may lag /clock and miss samples
                truth, references = loop.heard()
                return (simulator.finished and truth >= expected and
                        (references >= expected or loop.controller.follows_path))
            record = loop.collector.record
            return loop.publisher.finished and record.truth and record.references and \
                max(record.truth) / conv.NANOSECONDS >= max(record.references.values(),
                                                            key=lambda r: r.t).t

        wall = graph.run(done, timeout=timeout, should_stop=should_stop,
                         what=f'run of {scenario.name!r}', lockstep=lockstep,
                         progress=lambda: f'{loop.heard()[0]} of {expected} steps')
        return loop.outcome(wall)


def format_comparison(title: str, run: NodeRun, offline: TrackingMetrics,
                      run_steady: TrackingMetrics, offline_steady: TrackingMetrics,
                      steady_from: float) -> str:
    """Return a run through the nodes beside the offline run (``ddt nodes`` prints it)."""
    duration = run.scenario.duration
    lines = [f'{title}:',
             f'  {duration:g} s of robot time in {run.wall_time:.1f} s wall '
             f'({duration / run.wall_time:.1f}x real time), {run.metrics.samples} samples',
             f'{"":>16}{"nodes":>10}{"offline":>10}{"difference":>12}']
    for label, ours_m, theirs_m in (('', run.metrics, offline),
                                    (f'steady (after {steady_from:g} s) ', run_steady,
                                     offline_steady)):
        for axis in ('rmse_x', 'rmse_y'):
            ours, theirs = getattr(ours_m, axis), getattr(theirs_m, axis)
            lines.append(f'  {label + axis + " [m]":<14}{ours:>10.5f}{theirs:>10.5f}'
                         f'{100.0 * (ours / theirs - 1.0):>+11.1f}%')
    return '\n'.join(lines)
