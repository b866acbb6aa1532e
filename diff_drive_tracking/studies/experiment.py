"""
Launch-free runs of the three nodes, the way a user scripts an integration test.

- :func:`node_parameters` turns a scenario into the parameters of the three nodes, and
  :func:`write_parameter_file` into the ROS parameter YAML that ``--params-file`` reads.
- :class:`RunCollector` is a node that listens to a run (ground truth, reference, tracking
  error) and computes the run's metrics with :class:`~..bags.analysis.RunRecord`, the same code
  that analyses a bag.
- :func:`run_in_process` runs trajectory publisher, controller, simulator, collector and
  (optionally) the recorder on one executor, in lockstep, in a context of its own.
- :func:`run_experiment` is the paper's experiment: six recorded runs, analysed from their
  bags, and the figures.
"""

from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
import multiprocessing
import os
from pathlib import Path
import shutil
import signal
import time
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.task import Future
from std_msgs.msg import Float64MultiArray
import yaml

from .table import PAPER_SCENARIOS
from ..bags import bag
from ..bags.analysis import analyze_bag, BagRun, RunRecord
from ..bags.bag import bag_info, BagError
from ..bags.figures import write_figures
from ..boundary import conversions as conv
from ..boundary.scenario_file import find_scenario, load_scenario
from ..core.laws import Law, LAW_LABELS, PAPER_LAWS
from ..core.metrics import TrackingMetrics
from ..core.scenario import Scenario
from ..nodes.controller import Controller, ESTIMATOR_TUNING, PEER_GAINS
from ..nodes.node_main import end_context, init_context, make_executor
from ..nodes.parameters import overrides
from ..nodes.recorder import RECORDED_BY, Recorder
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
    c = scenario.controller
    controller = {
        'law': c.law.value, 'gain_source': 'gains',
        'k1': c.gains.k1, 'k2': c.gains.k2, 'k3': c.gains.k3, 'k4': c.gains.k4,
        'min_speed': c.min_speed, 'max_linear_speed': c.max_linear_speed,
        'max_angular_speed': c.max_angular_speed,
        'max_linear_acceleration': c.max_linear_acceleration,
        'integral_time': c.integral_time, 'integral_limit': c.integral_limit,
        'integral_band': c.integral_band,
        'saturation': c.saturation, 'turn_gain': c.turn_gain, 'direction': c.direction,
        **{name: getattr(c, name) for name in PEER_GAINS},
        'wheel_radius': c.geometry.wheel_radius, 'track_width': c.geometry.track_width,
        'max_wheel_speed': (0.0 if c.geometry.max_wheel_speed == float('inf')
                            else c.geometry.max_wheel_speed),
        'speed_source': c.estimator.speed_source, 'pose_source': c.estimator.pose_source,
        'latency_compensation': c.estimator.latency_compensation,
        'actuator_dead_time': c.estimator.actuator_dead_time,
        'actuator_time_constant': c.estimator.actuator_time_constant,
        **{f'estimator.{name}': getattr(c.estimator, name) for name in ESTIMATOR_TUNING},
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


QUIET_PERIOD = 0.2   # [s] a finished run is over once the recorder got nothing for this long
IN_PROCESS_SETTLE = 0.1   # [s] the simulator's lockstep_settle when all nodes share a process
ACK_TIMEOUT = 5.0   # [s] bound on waiting for a publisher's samples to be acknowledged
CHECK_PERIOD = 0.02   # [s, wall time] how often a run checks whether it is over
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
               progress: Callable[[], str]) -> None:
    """
    Spin ``executor`` until ``condition()``; RunInterrupted on a stop, TimeoutError after timeout.

    The executor spins in C++ until a future completes: a wall-clock timer on ``host``, not a
    Python loop around every event, checks for the end, a stop request or the timeout.

    :param what: the run, for the messages; ``progress()`` says how far it got
    """
    start = time.monotonic()
    finished = Future()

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
        for publisher in node.publishers:
            publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT))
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
        SingleThreadedExecutor (about 3x faster here, same messages; used by the
        experiment)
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
    context = init_context(log_level, domain_id)
    nodes = []
    recorder = collector = None
    try:
        if collecting:
            collector = RunCollector(context=context)
            nodes.append(collector)
        publisher = TrajectoryPublisher(
            context=context, parameter_overrides=overrides(parameters['trajectory_publisher']))
        controller = Controller(context=context,
                                parameter_overrides=overrides(parameters['controller']))
        nodes += [publisher, controller]
        simulator = Simulator(context=context,
                              parameter_overrides=overrides(parameters['simulator']))
        nodes.append(simulator)
        if recording:
            recorder = Recorder(context=context, parameter_overrides=overrides(
                recorder_parameters(bag_path, path, scenario, lockstep=lockstep)))
            nodes.append(recorder)
        executor = make_executor(context, events_executor)
        for node in nodes:
            executor.add_node(node)
        expected = int(round(scenario.duration * scenario.control_rate)) + 1
        record = collector.record if collector is not None else None
        heard = (lambda: (len(record.truth), len(record.references))) if collecting else \
            recorded_steps(recorder)

        def done():
            if lockstep:
                # a controller following the Path does not wait for the stream, so the
                # stream (kept for the metrics) may lag /clock and miss samples
                truth, references = heard()
                return (simulator.finished and truth >= expected and
                        (references >= expected or controller.follows_path))
            return publisher.finished and record.truth and record.references and \
                max(record.truth) / conv.NANOSECONDS >= max(record.references.values(),
                                                            key=lambda r: r.t).t

        start = time.monotonic()
        spin_until(executor, nodes[0], done, timeout=timeout, should_stop=should_stop,
                   what=f'run of {scenario.name!r}',
                   progress=lambda: f'{heard()[0]} of {expected} steps')
        wall = time.monotonic() - start
        if recorder is not None:
            wait_until_heard(executor, nodes[0], recorded_total([recorder]), nodes, timeout)
        elif lockstep:
            wait_until_heard(executor, nodes[0], heard_total([record]), nodes, timeout)
        if collector is not None:
            counts = recorder.counts if recorder is not None else None
            return NodeRun(scenario, collector.metrics(), len(record.truth), wall,
                           collector.last_error(), recorder.output if recorder else None,
                           counts, record)
        recorder.stop()
        analysed = analyze_bag(recorder.output)
        return NodeRun(scenario, analysed.metrics, len(analysed.record.truth), wall,
                       analysed.record.last_error(), recorder.output, analysed.counts,
                       analysed.record, analysed)
    finally:
        if recorder is not None:
            recorder.stop()
        for node in nodes:
            node.destroy_node()
        end_context(context)


# --- the paper's experiment -------------------------------------------------------------

EXPERIMENT_RUNS = tuple((name, law) for name in PAPER_SCENARIOS for law in PAPER_LAWS)
STEP_TOPICS = ('/clock', '/odom', '/ground_truth', '/reference/odom', '/reference/accel',
               '/cmd_vel', '/tracking_error')   # one message a lockstep step each


def run_name(scenario: str, law: Law) -> str:
    """Return the bag name of one run of the experiment, e.g. ``paper_circle_ff_fb``."""
    return f'{scenario}_{law.value}'


@dataclass(frozen=True)
class Experiment:
    """The paper's six runs: live metrics, the analysed bags, the figures."""

    output: Path
    live: Dict[Tuple[str, Law], NodeRun]
    bags: Dict[Tuple[str, Law], BagRun]
    figures: List[Path]
    wall_time: float          # [s]

    def missing_messages(self) -> int:
        """Return the step messages the bags lack: each step topic once per step of a run."""
        missing = 0
        for key, run in self.live.items():
            steps = int(round(run.scenario.duration * run.scenario.control_rate)) + 1
            counts = self.bags[key].counts
            missing += sum(max(0, steps - counts.get(topic, 0)) for topic in STEP_TOPICS)
        return missing


def _clear_previous_run(path: Path) -> None:
    """Remove a bag of an earlier experiment at ``path``; refuse anything else."""
    if not path.exists():
        return
    mcaps = list(path.glob('*.mcap')) if path.is_dir() else []
    ours = False
    if path.is_dir() and mcaps:
        try:
            ours = bag_info(path).custom_data.get('recorded_by') == RECORDED_BY
        except BagError:
            # an unclosed bag of an interrupted experiment holds only its MCAP file
            ours = sorted(p.name for p in path.iterdir()) == [f'{path.name}.mcap']
    if not ours:
        msg = (f'{str(path)!r} exists and is not a bag of an earlier experiment; '
               'move it away or choose another --output')
        raise BagError(msg)
    shutil.rmtree(path)


def _experiment_run(name: str, law: Law, path: Path, *,
                    should_stop: Optional[Callable[[], bool]] = None,
                    domain_id: Optional[int] = None) -> Tuple[NodeRun, BagRun]:
    """Run, record and analyse one run of the experiment."""
    scenario = load_scenario(name)
    run = run_in_process(name, law=law, bag_path=path, events_executor=True,
                         should_stop=should_stop, timeout=10.0 * scenario.duration + 60.0,
                         log_level='warn', domain_id=domain_id)
    return run, run.analysis or analyze_bag(path)


MAX_DOMAIN_ID = 101   # the highest ROS domain whose ports are valid on Linux

# A worker process of a parallel experiment keeps its ROS domain and the stop request.
_WORKER: Dict[str, Any] = {}


def _worker_start(domains, stop) -> None:
    # the parent handles SIGINT/SIGTERM and passes the request on through ``stop``
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    _WORKER['domain'] = domains.get()
    _WORKER['stop'] = stop


def _worker_run(name: str, law: Law, path: str) -> Tuple[NodeRun, BagRun]:
    return _experiment_run(name, law, Path(path), should_stop=_WORKER['stop'].is_set,
                           domain_id=_WORKER['domain'])


def _worker_domains(jobs: int) -> List[int]:
    """Return one ROS domain per worker: this one and the next ones (0..101 on Linux)."""
    base = int(os.environ.get('ROS_DOMAIN_ID') or 0)
    return [(base + k) % (MAX_DOMAIN_ID + 1) for k in range(jobs)]


def _in_parallel(tasks, jobs: int, should_stop: Optional[Callable[[], bool]]):
    """Yield ((name, law), (NodeRun, BagRun)) as worker processes finish the runs."""
    context = multiprocessing.get_context('spawn')
    stop = context.Event()
    domains = context.Queue()
    for domain in _worker_domains(jobs):
        domains.put(domain)
    with ProcessPoolExecutor(jobs, mp_context=context, initializer=_worker_start,
                             initargs=(domains, stop)) as pool:
        futures = {pool.submit(_worker_run, name, law, str(path)): (name, law)
                   for name, law, path in tasks}
        pending = set(futures)
        try:
            while pending:
                if should_stop is not None and should_stop():
                    stop.set()
                done, pending = wait(pending, timeout=0.1, return_when=FIRST_COMPLETED)
                for future in done:
                    yield futures[future], future.result()
        finally:
            stop.set()
            for future in pending:
                future.cancel()


def run_experiment(output: Union[str, Path], *, progress: Callable[[str], None] = print,
                   should_stop: Optional[Callable[[], bool]] = None, jobs: int = 1,
                   runs: Sequence[Tuple[str, Law]] = EXPERIMENT_RUNS) -> Experiment:
    """
    Run FF, FB and FF+FB on both paper scenarios through the nodes, record and analyse.

    Each run goes through trajectory publisher, controller, simulator and recorder in
    lockstep into ``output/<scenario>_<law>/``; its bag is then read back and analysed,
    and the figures are written to ``output/figures/``. Bags of an earlier experiment in
    ``output`` are replaced.

    :param progress: called with one line per finished run
    :param should_stop: polled during the runs; True ends the experiment (RunInterrupted)
    :param jobs: runs at a time; above 1 each runs in a worker process of its own on a ROS
        domain of its own (lockstep runs are deterministic, so the results do not change)
    :param runs: the (scenario, law) pairs to run, by default the paper's six
    """
    output = Path(output)
    start = time.monotonic()
    tasks = [(name, law, output / run_name(name, law)) for name, law in runs]
    for _, _, path in tasks:
        _clear_previous_run(path)
    if jobs > 1:
        outcomes = _in_parallel(tasks, min(jobs, len(tasks)), should_stop)
    else:
        outcomes = (((name, law), _experiment_run(name, law, path, should_stop=should_stop))
                    for name, law, path in tasks)
    live, bags = {}, {}
    for k, (key, (run, analysed)) in enumerate(outcomes, start=1):
        live[key], bags[key] = run, analysed
        progress(f'[{k}/{len(tasks)}] {key[0]:<15}{LAW_LABELS[key[1]]:<6} '
                 f'{run.scenario.duration:g} s in {run.wall_time:.1f} s, '
                 f'{sum(run.bag_counts.values())} messages -> {analysed.path}')
    order = [(name, law) for name, law, _ in tasks]
    live = {key: live[key] for key in order}
    bags = {key: bags[key] for key in order}
    figures = write_figures(list(bags.values()), output / 'figures')
    progress(f'{len(figures)} figures -> {output / "figures"}')
    return Experiment(output, live, bags, figures, time.monotonic() - start)
