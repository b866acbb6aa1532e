"""
A fleet in one graph: one robot per scenario, each in its own namespace, under one /clock.

:func:`run_fleet` starts, for robot k (namespace ``robot<k>``), a trajectory publisher, a
controller and a listener (a :class:`~.harness.RunCollector`, or a recorder writing the
robot's own bag), and one simulator hosting every robot's base (its ``robots`` parameter),
all in this process, in lockstep: step k goes out to every robot and the clock moves on
once every controller has answered. Nothing of one robot reaches another: each listens on
its own namespace only, so each robot's run equals the run it has alone.
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Union

from .harness import (Graph, IN_PROCESS_SETTLE, node_parameters, NodeRun,
                      RECORDER_CLOCK_SUBSCRIPTIONS)
from ..bags.bag import BagError
from ..boundary.scenario_file import find_scenario, load_scenario
from ..core.scenario import ScenarioError
from ..nodes.simulator import Simulator


def robot_namespace(k: int) -> str:
    """Return the namespace of the fleet's k-th robot (from 0): robot1, robot2, ..."""
    return f'robot{k + 1}'


@dataclass(frozen=True)
class FleetRun:
    """The outcome of a fleet run: one NodeRun per robot, in order, and the loop's time."""

    namespaces: List[str]
    runs: List[NodeRun]
    wall_time: float    # [s] the lockstep loop, all robots together


def _fleet_scenarios(scenarios: Sequence[Union[str, Path]]):
    """Return the robots' scenario paths and scenarios (ScenarioError: rates differ)."""
    if not scenarios:
        raise ScenarioError('a fleet needs at least one scenario')
    paths = [find_scenario(name) for name in scenarios]
    loaded = [load_scenario(path) for path in paths]
    rates = sorted({s.control_rate for s in loaded})
    if len(rates) > 1:
        msg = ('a fleet steps together under one clock: its scenarios need one control '
               f'rate, got {", ".join(f"{r:g}" for r in rates)} Hz')
        raise ScenarioError(msg)
    return paths, loaded


def _check_bags_free(directory: Path, namespaces: Sequence[str]) -> None:
    """Raise BagError if a robot's bag exists already."""
    for namespace in namespaces:
        if (directory / namespace).exists():
            msg = (f'bag {str(directory / namespace)!r} exists already; '
                   'choose another directory or remove it')
            raise BagError(msg)


def run_fleet(scenarios: Sequence[Union[str, Path]], *, timeout: float = 600.0,
              bag_directory: Optional[Union[str, Path]] = None, events_executor: bool = True,
              should_stop: Optional[Callable[[], bool]] = None, log_level: str = 'warn',
              domain_id: Optional[int] = None) -> FleetRun:
    """
    Run one robot per scenario in lockstep under one clock, in this process.

    :param scenarios: scenario files or names, one per robot (the same one may repeat);
        they must share a control rate, since the robots step together
    :param bag_directory: record each robot into ``<bag_directory>/<namespace>`` (its own
        topics, namespaced, and /clock); the robot's metrics then come from its bag
    :return: each robot's metrics (ground truth against its reference, eq. 17)
    :raises ScenarioError: if a scenario cannot be loaded or the rates differ
    :raises BagError: if a robot's bag exists already
    """
    paths, loaded = _fleet_scenarios(scenarios)
    namespaces = [robot_namespace(k) for k in range(len(paths))]
    recording = bag_directory is not None
    if recording:
        _check_bags_free(Path(bag_directory), namespaces)
    with Graph(log_level=log_level, domain_id=domain_id,
               events_executor=events_executor) as graph:
        loops = [graph.add_loop(path, scenario, node_parameters(path, scenario, lockstep=True),
                                collect=not recording, namespace=namespace,
                                bag_path=Path(bag_directory) / namespace if recording else None)
                 for namespace, path, scenario in zip(namespaces, paths, loaded)]
        simulator_values = node_parameters(paths[0], loaded[0], lockstep=True,
                                           listeners=1,
                                           clock_listeners=RECORDER_CLOCK_SUBSCRIPTIONS
                                           if recording else 0)['simulator']
        simulator_values.update(
            robots=namespaces, robot_scenarios=[str(p) for p in paths],
            lockstep_settle=IN_PROCESS_SETTLE,
            # every robot's trajectory publisher and controller (and recorder) on /clock
            lockstep_clock_subscribers=len(paths) * simulator_values[
                'lockstep_clock_subscribers'])
        simulator = graph.add(Simulator, simulator_values)
        expected = [int(round(s.duration * s.control_rate)) + 1 for s in loaded]

        def done() -> bool:
            return simulator.finished and all(
                truth >= n and references >= n for (truth, references), n in
                zip((loop.heard() for loop in loops), expected))

        def progress() -> str:
            return ', '.join(f'{ns} {loop.heard()[0]} of {n}' for ns, loop, n in
                             zip(namespaces, loops, expected))

        wall = graph.run(done, timeout=timeout, should_stop=should_stop, what='fleet run',
                         progress=progress)
        return FleetRun(namespaces, [loop.outcome(wall) for loop in loops], wall)


def format_fleet(rows: Sequence[Dict[str, object]], wall_time: float) -> str:
    """Return the fleet's rows (robot, scenario, law, steps, RMSE, bag) as ``ddt fleet`` prints."""
    lines = [f'{len(rows)} robots in lockstep under one /clock, {wall_time:.1f} s',
             f'{"robot":<8}{"scenario":<20}{"law":<7}{"steps":>6}{"rmse x [m]":>12}'
             f'{"rmse y [m]":>12}  bag']
    for row in rows:
        lines.append(f'{row["robot"]:<8}{row["scenario"]:<20}{row["law"]:<7}'
                     f'{row["steps"]:>6}{row["rmse_x"]:>12.5f}{row["rmse_y"]:>12.5f}  '
                     f'{row["bag"] or "-"}')
    return '\n'.join(lines)
