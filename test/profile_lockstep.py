"""
Where a lockstep step goes: a profile of ``ddt bench``'s lockstep run in one process.

Runs the bench's lockstep scenario (paper_circle at 100 Hz, 3001 steps; the simulator, the
trajectory publisher, the controller and the run's collector on one EventsExecutor) once
to warm up and once under cProfile, and prints the share of the profiled time of each
part: the executor and the middleware (rclpy's spin, its own time), the simulator's
answer to a command (the plant and its messages), the controller's callbacks, the
trajectory publisher's timer, and the collector that hears the run (it decodes every
message, as a recorder or a test does). cProfile slows the Python parts more than the
C++ ones, so the shares are the order, not the measure; the rates are printed beside.

With ``--across``, the same run with each node in a process of its own (as ``ddt bench``'s
cross-process figure runs it): each process's CPU time per step (``/proc``, user and
system), against the wall time of a step, over ``--repeats`` runs (the median of each).

    .venv/bin/python test/profile_lockstep.py [--top N] [--across [--repeats N]]
"""

import argparse
import cProfile
import os
from pathlib import Path
import pstats
import statistics
import tempfile

from diff_drive_tracking.studies.bench import lockstep_across_processes, lockstep_scenario
from diff_drive_tracking.studies.harness import run_in_process

# the parts, by the function whose cumulative time is the part's
PARTS = (
    ('executor and middleware (spin, own time)', 'spin_until_future_complete', 'tottime'),
    ("simulator: a command's answer (plant, messages)", 'simulator.py:_on_command', 'cumtime'),
    ('collector: decoding what it hears', 'harness.py:<lambda>', 'cumtime'),
    ('controller: reference callbacks (the cycle)', 'controller_inputs.py:_on_reference_half',
     'cumtime'),
    ('controller: odometry callback', 'controller_inputs.py:_on_odometry', 'cumtime'),
    ('trajectory publisher: its timer', 'trajectory_publisher.py:_on_timer', 'cumtime'),
)


def _share(stats: pstats.Stats, where: str, column: str) -> float:
    """Return the seconds of the profiled function named ``file:function`` (or a name)."""
    file_part, _, name = where.rpartition(':')
    total = 0.0
    for (path, _, function), (_, _, tottime, cumtime, _) in stats.stats.items():
        named = function == name or (not file_part and where in function)   # a built-in
        if named and (not file_part or path.endswith(file_part)):
            total += tottime if column == 'tottime' else cumtime
    return total


def across(repeats: int) -> None:
    """Print each process's CPU per step of lockstep runs across processes."""
    directory = Path(tempfile.mkdtemp())
    scenario = lockstep_scenario(str(directory), 100.0, None)
    rates, runs = [], []
    for _ in range(repeats):
        cpu = {}
        rates.append(lockstep_across_processes(scenario, directory, cpu))
        runs.append(cpu)
    rate = statistics.median(rates)
    print(f'across processes: {rate:.0f} steps/s (median of {repeats}), a step '
          f'{1e6 / rate:.0f} us of wall time')
    for name in runs[0]:
        per_step = statistics.median(run[name] for run in runs)
        print(f'{name:<22} {1e6 * per_step:6.0f} us of CPU per step')


def main() -> None:
    """Profile one lockstep run; print each part's share and the rates."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--top', type=int, default=0, help='also print the N costliest '
                        'functions by their own time')
    parser.add_argument('--across', action='store_true', help='each node in its own '
                        'process: CPU per step of each')
    parser.add_argument('--repeats', type=int, default=3, help='--across: runs (default 3)')
    args = parser.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    if args.across:
        across(args.repeats)
        return
    scenario = lockstep_scenario(tempfile.mkdtemp(), 100.0, None)
    plain = run_in_process(scenario, log_level='error')
    profile = cProfile.Profile()
    profile.enable()
    profiled = run_in_process(scenario, log_level='error')
    profile.disable()
    stats = pstats.Stats(profile)
    print(f'{plain.steps} steps: {plain.steps / plain.wall_time:.0f} steps/s, under the '
          f'profiler {profiled.steps / profiled.wall_time:.0f} steps/s '
          f'({stats.total_tt:.2f} s profiled)')
    for label, where, column in PARTS:
        seconds = _share(stats, where, column)
        print(f'{label:<52} {100 * seconds / stats.total_tt:5.1f} %  '
              f'{1e6 * seconds / profiled.steps:6.0f} us/step')
    if args.top:
        stats.sort_stats('tottime').print_stats(args.top)


if __name__ == '__main__':
    main()
