"""
Through the nodes: ``ddt identify`` on recorded identification runs, against the true values.

For each lag and dead time of a grid, one lockstep run of the trajectory publisher's
``identification`` reference (33 s, a 2 m square, TurtleBot3 limits) through the nodes on
the kinematic simulator, recorded by the recorder node: the base of
``test/test_identify_bag.py`` (wheel-encoder odometry of 4096 ticks, 1 mm and 1 mrad of
noise on the reported pose, wheels 4 % small), the controller's defaults. Prints, per
run, the true values and what ``ddt identify`` found for each axis (with its
uncertainty), and what it writes for the controller; then the largest errors of the
written values.

    .venv/bin/python test/bench_identify_bag.py [--lags S ...] [--dead-times S ...]
"""

import argparse
from pathlib import Path
import tempfile

from diff_drive_tracking.bags.identification import controller_overrides, identify_bag
from diff_drive_tracking.studies.harness import run_in_process
from test_identify_bag import scenario

LAGS = (0.02, 0.05, 0.1, 0.15, 0.2)             # [s]
DEAD_TIMES = (0.0, 0.02, 0.04, 0.06, 0.08)      # [s]


def main():
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--lags', type=float, nargs='+', default=LAGS)
    parser.add_argument('--dead-times', type=float, nargs='+', default=DEAD_TIMES)
    args = parser.parse_args()
    print('| lag [ms] | dead time [ms] | linear: dead time, lag [ms] | angular: dead time, lag '
          '[ms] | written: dead time, lag [ms] | error [ms] |')
    print('|---|---|---|---|---|---|')
    worst_dead = worst_lag = worst_share = 0.0
    with tempfile.TemporaryDirectory() as directory:
        for tau in args.lags:
            for dead in args.dead_times:
                path = scenario(Path(directory), tau, dead)
                bag_path = Path(directory) / f'bag_{tau:g}_{dead:g}'
                run_in_process(path, bag_path=bag_path, timeout=600.0, log_level='error')
                run = identify_bag(bag_path)
                cells = []
                for fit in run.result.fits:
                    cells.append(f'{1e3 * fit.dead_time:.1f} +- {1e3 * fit.dead_time_std:.1f}, '
                                 f'{1e3 * fit.time_constant:.1f} +- '
                                 f'{1e3 * fit.time_constant_std:.1f}' if fit.excited else
                                 'not excited')
                written = controller_overrides(run)
                d, t = written['actuator_dead_time'], written['actuator_time_constant']
                worst_dead = max(worst_dead, abs(d - dead))
                worst_lag = max(worst_lag, abs(t - tau))
                worst_share = max(worst_share, abs(t - tau) / tau)
                print(f'| {1e3 * tau:.0f} | {1e3 * dead:.0f} | {cells[0]} | {cells[1]} | '
                      f'{1e3 * d:.1f}, {1e3 * t:.1f} | {1e3 * (d - dead):+.1f}, '
                      f'{1e3 * (t - tau):+.1f} |', flush=True)
    print(f'largest error of the written values: dead time {1e3 * worst_dead:.1f} ms, lag '
          f'{1e3 * worst_lag:.1f} ms ({100 * worst_share:.1f} % of it)')


if __name__ == '__main__':
    main()
