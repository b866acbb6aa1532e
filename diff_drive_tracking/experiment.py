"""
Launch-free runs of the three nodes, the way a user scripts an integration test.

- :func:`node_parameters` turns a scenario into the parameters of the three nodes, and
  :func:`write_parameter_file` into the ROS parameter YAML that ``--params-file`` reads.
- :class:`RunCollector` is a node that listens to a run (ground truth, reference, tracking
  error) and computes the run's metrics with the core's functions.
- :func:`run_in_process` runs trajectory publisher, controller, simulator and collector on
  one SingleThreadedExecutor, in lockstep, in a context of its own.
"""

from dataclasses import dataclass
from pathlib import Path
import time
from typing import Any, Dict, List, Optional, Union

from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray
import yaml

from . import conversions as conv
from .controller import Controller
from .core.control import Law
from .core.metrics import tracking_metrics, TrackingMetrics
from .core.scenario import Scenario
from .core.supervision import reference_at
from .core.trajectory import ReferenceSample
from .scenario_file import find_scenario, load_scenario
from .simulator import Simulator
from .trajectory_publisher import TrajectoryPublisher


LOCKSTEP_CLOCK_START = 1.0    # [s] first /clock of a lockstep run (0 means "no clock")
REAL_TIME_START_DELAY = 1.0   # [s] real time: the reference starts once the loop is up
REAL_TIME_REFERENCE_FACTOR = 4  # real time: reference samples per control period


def node_parameters(scenario_path: Union[str, Path], scenario: Scenario, *,
                    lockstep: bool = True, listeners: int = 0) -> Dict[str, Dict[str, Any]]:
    """
    Return the parameters of the three nodes that run ``scenario``.

    :param scenario_path: the scenario file (given to simulator and trajectory publisher)
    :param scenario: the same scenario, loaded (its controller section is used)
    :param lockstep: simulator owns the clock, controller runs per odometry message
    :param listeners: lockstep: odometry subscribers besides the controller (collectors,
        recorders) that the simulator waits for before the first step
    :return: {node name: {parameter: value}}
    """
    c = scenario.controller
    controller = {
        'law': c.law.value, 'gain_source': 'gains',
        'k1': c.gains.k1, 'k2': c.gains.k2, 'k3': c.gains.k3, 'k4': c.gains.k4,
        'min_speed': c.min_speed, 'max_linear_speed': c.max_linear_speed,
        'max_angular_speed': c.max_angular_speed,
        'max_linear_acceleration': c.max_linear_acceleration,
        'control_rate': scenario.control_rate,
        'trigger': 'odometry',
        'cmd_vel_stamped': lockstep,
    }
    simulator = {'scenario': str(scenario_path), 'lockstep': lockstep,
                 'cmd_vel_stamped': lockstep, 'lockstep_subscribers': 1 + listeners}
    publisher = {'scenario': str(scenario_path), 'publish_rate': scenario.control_rate}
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


def write_parameter_file(path: Union[str, Path], parameters: Dict[str, Dict[str, Any]]) -> Path:
    """Write node parameters as a ROS 2 parameter file (``--params-file``); return its path."""
    path = Path(path)
    document = {node: {'ros__parameters': values} for node, values in parameters.items()}
    with path.open('w', encoding='utf-8') as stream:
        yaml.safe_dump(document, stream, sort_keys=False)
    return path


def node_metrics(truth_stamps: np.ndarray, truth_poses: np.ndarray,
                 references: List[ReferenceSample]) -> TrackingMetrics:
    """
    Compute a node run's metrics from ground truth and the received reference.

    The reference is taken at every ground-truth stamp inside the reference's time span
    (exactly, in lockstep, where the stamps coincide); times are counted from the first
    reference sample.

    :param truth_stamps: ground-truth stamps [s], shape (n,)
    :param truth_poses: ground-truth poses (x, y, theta), shape (n, 3)
    :param references: the received reference samples, oldest first
    """
    start, end = references[0].t, references[-1].t
    keep = (truth_stamps >= start) & (truth_stamps <= end)
    stamps, poses = truth_stamps[keep], truth_poses[keep]
    refs = [reference_at(references, t) for t in stamps]
    return tracking_metrics(stamps - start, poses[:, 0], poses[:, 1], poses[:, 2],
                            np.array([r.x for r in refs]), np.array([r.y for r in refs]),
                            np.array([r.heading for r in refs]))


QUEUE = 5000   # subscription depth: a listener that falls behind a lockstep run loses nothing


class RunCollector(Node):
    """
    Listens to a run and keeps what its metrics need.

    It subscribes to ``odom`` only once its reference and ground-truth subscriptions have
    publishers: a lockstep simulator waiting for its odometry subscribers then also waits
    for this listener to be matched to the trajectory publisher, which it cannot see
    itself (discovery between processes can take seconds).
    """

    def __init__(self, **kwargs):
        super().__init__('run_collector', **kwargs)
        self.truth: Dict[int, tuple] = {}
        self.odometry: Dict[int, tuple] = {}
        self.references: Dict[int, ReferenceSample] = {}
        self.errors: Dict[float, Dict[str, float]] = {}
        self._assembler = conv.ReferenceAssembler()
        self._needed = [
            self.create_subscription(Odometry, 'ground_truth', self._on_truth, QUEUE),
            self.create_subscription(Odometry, 'reference/odom',
                                     lambda m: self._on_reference('odom', m), QUEUE),
            self.create_subscription(AccelStamped, 'reference/accel',
                                     lambda m: self._on_reference('accel', m), QUEUE),
        ]
        self.create_subscription(Float64MultiArray, 'tracking_error', self._on_error, QUEUE)
        self._gate = self.create_timer(0.02, self._subscribe_odometry_when_matched)

    def _subscribe_odometry_when_matched(self) -> None:
        if all(s.get_publisher_count() >= 1 for s in self._needed):
            self.destroy_timer(self._gate)
            self.create_subscription(Odometry, 'odom', self._on_odometry, QUEUE)

    def _on_truth(self, msg: Odometry) -> None:
        self.truth[conv.header_stamp_nanoseconds(msg)] = conv.pose_from_odometry(msg)

    def _on_odometry(self, msg: Odometry) -> None:
        self.odometry[conv.header_stamp_nanoseconds(msg)] = conv.pose_from_odometry(msg)

    def _on_reference(self, kind: str, msg) -> None:
        sample = self._assembler.add(kind, msg)
        if sample is not None:
            self.references[conv.seconds_to_nanoseconds(sample.t)] = sample

    def _on_error(self, msg: Float64MultiArray) -> None:
        values = conv.tracking_error_from_message(msg)
        self.errors[values['stamp']] = values

    def metrics(self) -> TrackingMetrics:
        """Compute the run's metrics: ground truth against the reference (eq. 17)."""
        stamps = sorted(self.truth)
        truth_t = np.array(stamps, dtype=float) / conv.NANOSECONDS
        poses = np.array([self.truth[s] for s in stamps])
        references = [self.references[s] for s in sorted(self.references)]
        return node_metrics(truth_t, poses, references)

    def last_error(self) -> Optional[Dict[str, float]]:
        """Return the controller's last published tracking error, if any."""
        return self.errors[max(self.errors)] if self.errors else None


@dataclass(frozen=True)
class NodeRun:
    """The outcome of a run through the nodes."""

    scenario: Scenario
    metrics: TrackingMetrics
    steps: int                  # ground-truth samples received
    wall_time: float            # [s]
    last_error: Optional[Dict[str, float]]


def _overrides(values: Dict[str, Any]) -> List[Parameter]:
    return [Parameter(name, value=value) for name, value in values.items()]


def run_in_process(scenario_name: Union[str, Path], *, law: Optional[Law] = None,
                   lockstep: bool = True, timeout: float = 300.0) -> NodeRun:
    """
    Run a scenario through the three nodes in this process.

    :param scenario_name: scenario file or name
    :param law: run this variant instead of the scenario's
    :param lockstep: simulator owns the clock (deterministic, faster than real time);
        False runs everything on the wall clock at the scenario's rates
    :param timeout: wall-clock limit [s]; a run that does not finish raises TimeoutError
    :return: metrics from ground truth and reference, computed by the core
    """
    path = find_scenario(scenario_name)
    scenario = load_scenario(path)
    if law is not None:
        scenario = scenario.with_law(law)
    parameters = node_parameters(path, scenario, lockstep=lockstep, listeners=1)
    context = rclpy.Context()
    rclpy.init(context=context)
    nodes = []
    try:
        collector = RunCollector(context=context)
        nodes.append(collector)
        publisher = TrajectoryPublisher(
            context=context, parameter_overrides=_overrides(parameters['trajectory_publisher']))
        controller = Controller(context=context,
                                parameter_overrides=_overrides(parameters['controller']))
        nodes += [publisher, controller]
        simulator = Simulator(context=context,
                              parameter_overrides=_overrides(parameters['simulator']))
        nodes.append(simulator)
        executor = SingleThreadedExecutor(context=context)
        for node in nodes:
            executor.add_node(node)
        expected = int(round(scenario.duration * scenario.control_rate)) + 1

        def done():
            if lockstep:
                return (simulator.finished and len(collector.truth) >= expected and
                        len(collector.references) >= expected)
            return publisher.finished and collector.truth and collector.references and \
                max(collector.truth) / conv.NANOSECONDS >= max(collector.references.values(),
                                                               key=lambda r: r.t).t

        start = time.monotonic()
        while not done():
            if time.monotonic() - start > timeout:
                msg = (f'run of {scenario.name!r} did not finish within {timeout:g} s '
                       f'({len(collector.truth)} of {expected} steps)')
                raise TimeoutError(msg)
            executor.spin_once(timeout_sec=0.1)
        wall = time.monotonic() - start
        return NodeRun(scenario, collector.metrics(), len(collector.truth), wall,
                       collector.last_error())
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
