"""
``ddt bench --soak SECONDS``: the four nodes as a robot runs them, for as long as asked.

The simulator, the trajectory publisher, the controller and the recorder each run in a
process of their own, in real time, from the shipped parameter files (config/*.yaml, as
``ddt parameters`` writes them: the real-base defaults of the controller, a 1 m circle
that repeats for ``SECONDS``). Four things are measured:

- **memory**: each process's resident set (``VmRSS`` of ``/proc/PID/status``) every
  ``SAMPLE_PERIOD``; its value once the run has warmed up (``WARM_UP``) and at the end, and
  its growth per hour, the least-squares slope of the samples after the warm-up;
- **missed control periods**: the controller's own count (its closing line), the timer
  periods whose cycle came a period or more late;
- **messages**: what each node says it published (:class:`~..nodes.node_main.Publications`)
  against what the closed bag holds, per topic; the messages sent before any subscriber
  had matched (the controller's first zero commands, before the recorder heard of it)
  are counted apart, since no recorder can hold them;
- **tracking**: the RMSE (eq. 17) of the ground truth against the reference, per lap of
  the circle, from the bag.

Ctrl-C ends the soak early: the nodes are stopped as a user stops them, and the figures
cover what ran.

The recorder is started first and the simulator last, holding still until the recorder
hears its odometry (``start_wait_for``; the recorder subscribes to ``odom`` last,
``subscribe_last``), so the bag holds the run from its first message.
"""

from dataclasses import dataclass, field
import math
import os
from pathlib import Path
import subprocess
import sys
import time
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np
import yaml

from .bench import NODE, start_process, stop_processes
from ..bags import bag
from ..bags.analysis import analyze_bag
from ..boundary.parameter_files import parameter_file
from ..core.metrics import rmse
from ..core.parameters.recorder import RUN_TOPICS
from ..core.supervision import Overruns
from ..nodes.node_main import end_context, init_context, Publications

NODES = ('recorder', 'trajectory_publisher', 'controller', 'simulator')   # start order
SAMPLE_PERIOD = 5.0     # [s] between memory samples
WARM_UP = 60.0          # [s] from the start: memory "at the start" is taken after this
START_TIMEOUT = 60.0    # [s] bound on each process appearing and on the run starting
END_MARGIN = 5.0        # [s] after the reference's end, before the nodes are stopped
SOAK_TOPICS = tuple(t for t in RUN_TOPICS if t != '/clock')   # real time: no /clock


@dataclass
class Memory:
    """One process's resident set [MB] over the run."""

    name: str
    samples: List[Tuple[float, float]] = field(default_factory=list)   # (s, MB)

    def after(self, warm_up: float) -> List[Tuple[float, float]]:
        """Return the samples from ``warm_up`` [s] on (all of them if none is that late)."""
        late = [s for s in self.samples if s[0] >= warm_up]
        return late if len(late) >= 2 else self.samples

    def figures(self, warm_up: float) -> Dict[str, float]:
        """Return start and end [MB] and the growth [MB/h] after ``warm_up``."""
        kept = self.after(warm_up)
        if not kept:
            return {'start_mb': math.nan, 'end_mb': math.nan, 'growth_mb_per_h': math.nan}
        t, mb = np.array(kept).T
        slope = float(np.polyfit(t, mb, 1)[0]) if len(kept) >= 2 and np.ptp(t) > 0 else 0.0
        return {'start_mb': float(mb[0]), 'end_mb': float(mb[-1]),
                'growth_mb_per_h': 3600.0 * slope}


@dataclass
class SoakResult:
    """What a soak measured."""

    seconds: float
    lap_period: float
    memory: List[Memory]
    warm_up: float
    missed: Optional[Tuple[int, int]]          # (missed, periods), None if not said
    published: Dict[str, List[int]]            # topic: [messages, before any subscriber]
    in_bag: Dict[str, int]
    laps: List[Tuple[int, float, float, int]]  # (lap, RMSE x [m], RMSE y [m], samples)
    exit_codes: Dict[str, Optional[int]]
    bag_path: str = ''
    lost_messages: str = ''

    def as_dict(self) -> Dict[str, object]:
        """Return the result as JSON-ready values."""
        return {
            'seconds': self.seconds, 'lap_period': self.lap_period, 'warm_up': self.warm_up,
            'memory': {m.name: m.figures(self.warm_up) for m in self.memory},
            'missed_periods': None if self.missed is None else
            {'missed': self.missed[0], 'periods': self.missed[1],
             'share': self.missed[0] / self.missed[1] if self.missed[1] else 0.0},
            'messages': {topic: messages(counts, self.in_bag.get(topic, 0))
                         for topic, counts in sorted(self.published.items())
                         if topic.lstrip('/') in SOAK_TOPICS},
            'laps': [{'lap': lap, 'rmse_x': x, 'rmse_y': y, 'samples': n}
                     for lap, x, y, n in self.laps],
            'exit_codes': self.exit_codes, 'bag': self.bag_path,
            'lost_messages': self.lost_messages,
        }


def messages(counts: List[int], in_bag: int) -> Dict[str, int]:
    """
    Return one topic's row: published, before any subscriber, in the bag, and lost.

    ``counts`` is what its node said: [messages, those sent while no subscriber had
    matched]. A message sent as the first subscriber matches can reach it before the
    publisher's count of subscribers says so: counted as unheard, and yet in the bag. The
    bag has the last word: what it holds was heard. (A message lost in the very same
    moment would then go unseen.)
    """
    published, unheard = counts
    before = min(unheard, max(published - in_bag, 0))
    return {'published': published, 'before_any_subscriber': before, 'in_bag': in_bag,
            'lost': published - before - in_bag}


def shipped(node: str) -> Dict[str, object]:
    """Return the parameters of a node's shipped file (config/<node>.yaml)."""
    data = yaml.safe_load(parameter_file(node))
    return data[f'/**/{node}']['ros__parameters']


def commands(seconds: float, directory: Path) -> Dict[str, List[str]]:
    """Return each node's command line: its shipped file, and what a soak changes."""
    ros = ['--ros-args']
    changes = {
        'recorder': ['-p', f'output:={directory / "bag"}',
                     '-p', f'topics:=[{", ".join(SOAK_TOPICS)}]', '-p', 'subscribe_last:=[odom]'],
        'trajectory_publisher': ['-p', f'duration:={seconds}'],
        'controller': [],
        'simulator': ['-p', 'start_wait_for:=[recorder]'],
    }
    lines = {}
    for node in NODES:
        params = directory / f'{node}.yaml'
        params.write_text(parameter_file(node))
        lines[node] = [sys.executable, '-c', NODE.format(module=node), *ros,
                       '--params-file', str(params), *changes[node]]
    return lines


def resident_mb(pid: int) -> Optional[float]:
    """Return a process's resident set [MB] (VmRSS), None once it has gone."""
    try:
        text = Path(f'/proc/{pid}/status').read_text()
    except OSError:
        return None
    for line in text.splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024.0
    return None


def laps(bag_path: Path, period: float) -> List[Tuple[int, float, float, int]]:
    """Return the RMSE per axis of each lap of ``period`` [s] in the bag (complete laps)."""
    t, actual, reference = analyze_bag(bag_path).record.positions_over_time()
    rows = []
    for lap in range(int(t[-1] // period) if len(t) else 0):
        inside = (t >= lap * period) & (t < (lap + 1) * period)
        if inside.any():
            rows.append((lap + 1, rmse(actual[inside, 0], reference[inside, 0]),
                         rmse(actual[inside, 1], reference[inside, 1]), int(inside.sum())))
    return rows


class Run:
    """The four processes, their logs, and the memory samples."""

    def __init__(self, seconds: float, directory: Path):
        self.directory = directory
        self.lines = commands(seconds, directory)
        self.processes: Dict[str, subprocess.Popen] = {}
        self.memory = {node: Memory(node) for node in NODES}
        self.began = time.monotonic()

    def start(self, node: str) -> None:
        self.processes[node] = start_process(self.directory / f'{node}.log', self.lines[node])

    def sample(self) -> None:
        now = time.monotonic() - self.began
        for node, process in self.processes.items():
            mb = resident_mb(process.pid)
            if mb is not None and process.poll() is None:
                self.memory[node].samples.append((now, mb))

    def log(self, node: str) -> str:
        return (self.directory / f'{node}.log').read_text(errors='replace')

    def stop(self, nodes: Sequence[str]) -> None:
        """Stop the nodes as a user does (SIGINT; killed if one does not end)."""
        stop_processes([self.processes[n] for n in nodes if n in self.processes])

    def failed(self) -> Optional[str]:
        ended = [n for n, p in self.processes.items() if p.poll() is not None]
        return ended[0] if ended else None


class SoakError(RuntimeError):
    """A soak that could not run (a node that did not start, or ended early)."""


def _wait(predicate: Callable[[], bool], run: Run, what: str, until: float, context,
          pause: float = 0.1) -> None:
    while not predicate():
        if not context.ok():
            raise SoakError(f'interrupted {what}: the nodes were stopped')
        if run.failed() is not None:
            raise SoakError(f'{run.failed()} ended {what}: see {run.directory}/'
                            f'{run.failed()}.log')
        if time.monotonic() > until:
            raise SoakError(f'timed out {what}: see the logs in {run.directory}')
        time.sleep(pause)


def _subscribed(graph, topic: str, node: str) -> bool:
    return any(info.node_name == node for info in graph.get_subscriptions_info_by_topic(topic))


def run_soak(seconds: float, directory: Path,
             progress: Optional[Callable[[str], None]] = None) -> SoakResult:
    """Run the four nodes for ``seconds`` of reference in real time; return the figures."""
    from rclpy.node import Node
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    say = progress or (lambda line: None)
    directory.mkdir(parents=True, exist_ok=True)
    run = Run(seconds, directory)
    warm_up = min(WARM_UP, 0.1 * seconds)
    context = init_context('error')
    graph = Node('soak_graph', context=context)
    try:
        run.start('recorder')
        _wait(lambda: 'recorder' in graph.get_node_names(), run, 'before it was up',
              time.monotonic() + START_TIMEOUT, context)
        run.start('trajectory_publisher')
        run.start('controller')
        # the controller's first commands go to the recorder, not to a simulator alone
        _wait(lambda: _subscribed(graph, '/cmd_vel', 'recorder'), run,
              'before the recorder heard the controller', time.monotonic() + START_TIMEOUT,
              context)
        run.start('simulator')
        run.began = time.monotonic()
        say(f'soak: the four nodes run for {seconds:g} s of reference; logs and bag in '
            f'{directory}')
        delay = float(shipped('trajectory_publisher')['start_delay'])
        ran = _watch(run, run.began + delay + seconds + END_MARGIN, context, say) - delay
    except KeyboardInterrupt:
        raise SoakError('interrupted before the run began: the nodes were stopped') from None
    finally:
        run.stop(['simulator', 'controller', 'trajectory_publisher'])
        run.stop(['recorder'])
        graph.destroy_node()
        end_context(context)
    return _result(run, max(0.0, min(seconds, ran)), warm_up)


def _watch(run: Run, end: float, context, say: Callable[[str], None]) -> float:
    """Sample the memory until ``end`` (or Ctrl-C); return the seconds the run ran."""
    next_sample, next_said = run.began, run.began + 600.0
    try:
        while time.monotonic() < end and context.ok():
            if run.failed() is not None:
                raise SoakError(f'{run.failed()} ended during the run: see '
                                f'{run.directory}/{run.failed()}.log')
            if time.monotonic() >= next_sample:
                run.sample()
                next_sample += SAMPLE_PERIOD
            if time.monotonic() >= next_said:
                say(f'soak: {time.monotonic() - run.began:.0f} s')
                next_said += 600.0
            time.sleep(min(0.5, max(0.0, next_sample - time.monotonic())))
    except KeyboardInterrupt:
        say('soak: interrupted; the figures cover what ran')
    run.sample()
    return time.monotonic() - run.began


def _result(run: Run, seconds: float, warm_up: float) -> SoakResult:
    published: Dict[str, List[int]] = {}
    for node in ('simulator', 'trajectory_publisher', 'controller'):
        for topic, counts in (Publications.read(run.log(node)) or {}).items():
            published[topic] = [a + b for a, b in zip(published.get(topic, [0, 0]), counts)]
    missed = Overruns.read_total(run.log('controller'))
    bag_path = run.directory / 'bag'
    try:
        info = bag.bag_info(bag_path)
        in_bag = {name: topic.count for name, topic in info.topics.items()}
        lost = info.custom_data.get('lost_messages', '')
        period = float(shipped('trajectory_publisher')['trajectory.period'])
        lap_rows = laps(bag_path, period)
    except bag.BagError as error:
        raise SoakError(f'the bag: {error}') from None
    return SoakResult(seconds, period, [run.memory[n] for n in NODES], warm_up, missed,
                      published, in_bag, lap_rows,
                      {n: p.returncode for n, p in run.processes.items()}, str(bag_path), lost)


def format_soak(result: SoakResult) -> str:
    """Return the soak's figures as the tables of docs/performance.md."""
    d = result.as_dict()
    lines = [f'soak: {result.seconds:g} s of reference, laps of {result.lap_period:g} s; '
             f'memory after a {result.warm_up:g} s warm-up', '',
             '| process | RSS at the start [MB] | at the end [MB] | growth [MB/h] |',
             '|---|---:|---:|---:|']
    for name, m in d['memory'].items():
        lines.append(f'| {name} | {m["start_mb"]:.1f} | {m["end_mb"]:.1f} | '
                     f'{m["growth_mb_per_h"]:+.2f} |')
    missed = d['missed_periods']
    lines += ['', 'missed control periods: ' + (
        'not said (see controller.log)' if missed is None else
        f'{missed["missed"]} of {missed["periods"]} ({100 * missed["share"]:.3f} %)'), '',
        '| topic | published | before any subscriber | in the bag | lost |',
        '|---|---:|---:|---:|---:|']
    for topic, m in d['messages'].items():
        lines.append(f'| {topic} | {m["published"]} | {m["before_any_subscriber"]} | '
                     f'{m["in_bag"]} | {m["lost"]} |')
    if result.lost_messages:
        lines.append(f'the recorder says the middleware lost: {result.lost_messages}')
    lines += ['', '| lap | RMSE x [mm] | RMSE y [mm] | samples |', '|---:|---:|---:|---:|']
    shown = result.laps if len(result.laps) <= 4 else [*result.laps[:2], *result.laps[-2:]]
    for lap, x, y, n in shown:
        lines.append(f'| {lap} | {1e3 * x:.2f} | {1e3 * y:.2f} | {n} |')
    if not result.laps:
        lines.append('| (no complete lap) | | | |')
    codes = ', '.join(f'{n} {c}' for n, c in result.exit_codes.items())
    lines += ['', f'exit codes: {codes}; bag {result.bag_path}']
    return '\n'.join(lines)
