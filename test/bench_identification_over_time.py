"""
Through the nodes: what the controller identified of its base, over one recorded run.

Runs a scenario (default ``lagging_base``: the shipped circle from rest on a base with a
100 ms lag and a 40 ms dead time that the controller is not told of) through the nodes in
lockstep, recorded by the recorder node, and prints from the bag's ``tracking_error`` the
dead time and lag the controller's latency compensation used at the given instants of the
trajectory, beside the base's true values; then the run's RMSE against the same run with
identification off.

    .venv/bin/python test/bench_identification_over_time.py [SCENARIO] [--at S ...]
"""

import argparse
from pathlib import Path
import tempfile

from diff_drive_tracking.bags.analysis import analyze_bag
from diff_drive_tracking.boundary.scenario_file import find_scenario, load_scenario, write_variant
from diff_drive_tracking.studies.harness import run_in_process
import numpy as np

INSTANTS = (0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 20.0, 40.0, 59.0)   # [s] of the trajectory


def main():
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('scenario', nargs='?', default='lagging_base')
    parser.add_argument('--at', type=float, nargs='+', default=INSTANTS)
    args = parser.parse_args()
    path = find_scenario(args.scenario)
    scenario = load_scenario(path)
    with tempfile.TemporaryDirectory() as directory:
        run = run_in_process(path, bag_path=Path(directory) / 'bag', timeout=600.0,
                             log_level='error')
        record = analyze_bag(run.bag).record
        off = write_variant(path, directory, controller={'actuator_identification': False},
                            file_name='off.yaml')
        without = run_in_process(off, timeout=600.0, log_level='error').metrics
    start = min(record.references) / 1e9
    stamps = np.array(sorted(record.errors)) - start
    values = [record.errors[s] for s in sorted(record.errors)]
    true = scenario.actuators
    print(f'{scenario.name}: the base {1e3 * true.dead_time:.0f} ms dead time, '
          f'{1e3 * true.time_constant:.0f} ms lag; lockstep through the nodes, recorded')
    print('| t [s] | dead time in force [ms] | lag in force [ms] |')
    print('|---|---|---|')
    for t in args.at:
        k = min(int(np.searchsorted(stamps, t)), len(stamps) - 1)
        print(f'| {stamps[k]:.2f} | {1e3 * values[k]["actuator_dead_time"]:.1f} | '
              f'{1e3 * values[k]["actuator_time_constant"]:.1f} |')
    m = run.metrics
    print(f'RMSE x / y: {1e3 * m.rmse_x:.2f} / {1e3 * m.rmse_y:.2f} mm; identification off: '
          f'{1e3 * without.rmse_x:.2f} / {1e3 * without.rmse_y:.2f} mm')


if __name__ == '__main__':
    main()
