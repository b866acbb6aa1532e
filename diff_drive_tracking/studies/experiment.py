"""
The paper's experiment through the nodes: six recorded lockstep runs, their bags, the figures.

:func:`run_experiment` runs FF, FB and FF+FB on the paper's circle and figure-eight with
:func:`~.harness.run_in_process`, in worker processes on ROS domains of their own, records
each run to ``<output>/<scenario>_<law>/``, reads the bags back into Table 1 and writes the
figures. It is what ``make demo`` and ``ddt experiment`` run.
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

from .harness import NodeRun, run_in_process
from .table import PAPER_SCENARIOS
from ..bags.analysis import analyze_bag, BagRun
from ..bags.bag import bag_info, BagError
from ..bags.figures import write_figures
from ..boundary.scenario_file import load_scenario
from ..core.laws import Law, LAW_LABELS, PAPER_LAWS
from ..nodes.recorder import RECORDED_BY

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
