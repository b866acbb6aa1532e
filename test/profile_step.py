"""
Where a Tracker.step with the real-base defaults goes: each part's time per cycle.

Runs the bench's ``Tracker.step`` figure (the controller node's defaults on paper_circle,
:func:`diff_drive_tracking.studies.bench.real_base`) with a timer around each part of the
step (the filter's odometry, the identifier's odometry and its periodic update, the law's
state and prediction, the law) and prints each part's mean per cycle, then the update's
own parts per call. The timers add about 0.3 us a call, so the parts are the order of the
costs; the plain step's mean and median are printed beside, with the paper's law alone and
the filter's arithmetic alone (its two written-out steps on floats, timeit).

    .venv/bin/python test/profile_step.py [--cycles N]
"""

import argparse
import collections
import statistics
import time
import timeit
from typing import Tuple

from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.core import estimation, online_identification, tracker
from diff_drive_tracking.studies.bench import real_base
from diff_drive_tracking.studies.benchmark import step_times

STEP_PARTS = ((tracker.Tracker, ('observe_odometry', '_identify', '_law_state', '_law_step',
                                 '_status', '_remember')),
              (estimation.SpeedScaleFilter, ('_predict', '_correct')),
              (online_identification.OnlineIdentifier, ('odometry', 'update')))
UPDATE_PARTS = (online_identification.OnlineIdentifier,
                ('_take_commands', '_integral_at', '_add', '_estimate'))


def timed(owner, name: str, seconds: collections.Counter, calls: collections.Counter) -> None:
    """Replace ``owner.name`` by the same function timed into ``seconds`` and ``calls``."""
    function = getattr(owner, name)
    label = f'{owner.__name__}.{name}'

    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return function(*args, **kwargs)
        finally:
            seconds[label] += time.perf_counter() - start
            calls[label] += 1

    setattr(owner, name, wrapper)


def filter_arithmetic(number: int = 20000) -> Tuple[float, float]:
    """Return the seconds of the filter's two written-out steps alone (timeit, floats)."""
    state = [0.1, 0.2, 0.3, 1.0, 1.0]
    cov = [[1e-4 if i == j else 1e-6 for j in range(5)] for i in range(5)]
    jacobian, noise = estimation.motion_terms(1.0, 1.0, 0.3, 0.2, 0.02, 0.9, 0.1)
    move = timeit.timeit(lambda: estimation.moved_covariance(
        cov, jacobian, noise, (1e-4, 1e-4), 1e-6, 1e-6), number=number)
    correct = timeit.timeit(lambda: estimation.pose_update(
        state, cov, (0.01, 0.02, 0.003), (1e-4, 1e-4, 1e-4)), number=number)
    return move / number, correct / number


def main() -> None:
    """Time the parts of the real-base Tracker.step; print them per cycle and per call."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--cycles', type=int, default=3000, help='cycles timed (default 3000)')
    args = parser.parse_args()
    scenario = real_base(load_scenario('paper_circle'))
    plain = step_times(scenario, args.cycles)
    paper = step_times(load_scenario('paper_circle'), args.cycles)
    seconds, calls = collections.Counter(), collections.Counter()
    for owner, names in (*STEP_PARTS, UPDATE_PARTS):
        for name in names:
            timed(owner, name, seconds, calls)
    step_times(scenario, args.cycles)
    print(f'Tracker.step, real-base defaults: {1e6 * statistics.fmean(plain):.1f} us a cycle, '
          f'median {1e6 * statistics.median(plain):.1f} us (untimed)')
    print(f"Tracker.step, the paper's law alone: {1e6 * statistics.fmean(paper):.2f} us a cycle")
    move, correct = filter_arithmetic()
    print(f"the filter's arithmetic alone, on floats: moved_covariance {1e6 * move:.2f} us, "
          f'pose_update {1e6 * correct:.2f} us')
    for owner, names in STEP_PARTS:
        for name in names:
            label = f'{owner.__name__}.{name}'
            print(f'{label:<40} {1e6 * seconds[label] / args.cycles:7.2f} us a cycle')
    owner, names = UPDATE_PARTS
    for name in names:
        label = f'{owner.__name__}.{name}'
        print(f'{label:<40} {1e6 * seconds[label] / max(calls[label], 1):7.1f} us a call '
              f'({calls[label]} calls)')


if __name__ == '__main__':
    main()
