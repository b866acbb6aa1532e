"""
Print one hash of every offline log, to show that a refactoring changed no number.

The logs: the shipped scenarios and ten robust-suite members under each of the laws named
(default all seven, 210 runs).

    .venv/bin/python test/hash_offline_logs.py [LAW ...]   # same hash, same logs
    .venv/bin/python test/hash_offline_logs.py --save before.npz
    .venv/bin/python test/hash_offline_logs.py --against before.npz

Run it on the commit before a change and on the change: the same hash is the same logs.
A change that reorders arithmetic on purpose (the same mathematics in another form) keeps
the logs equal to rounding only: ``--save`` keeps the logs of one commit, and
``--against`` prints the largest difference of any log value from them, per field.
"""

import argparse
import hashlib
from pathlib import Path

from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.core.laws import Law
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.studies.benchmark import load_suite, suite_scenario
import numpy as np

ROBUST_MEMBERS = 10


def logs(laws):
    """Yield (run name, field name, values) of every run's log."""
    scenarios = [load_scenario(str(path)) for path in
                 sorted(Path('config/scenarios').glob('*.yaml')) if 'training' not in path.name]
    scenarios += [suite_scenario(name)
                  for name in list(load_suite('robust').scenarios)[:ROBUST_MEMBERS]]
    for scenario in scenarios:
        for law in laws:
            log = simulate(scenario.with_law(law)).log
            for name, field in zip(log._fields, log):
                yield f'{scenario.name}/{law}', name, np.asarray(field, dtype=float)


def main() -> None:
    """Print the number of runs and the SHA-256 of all their log arrays (or save, compare)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('laws', nargs='*')
    parser.add_argument('--save', metavar='FILE')
    parser.add_argument('--against', metavar='FILE')
    args = parser.parse_args()
    laws = [Law(name) for name in args.laws] or list(Law)
    digest, runs, kept, worst = hashlib.sha256(), set(), {}, {}
    before = np.load(args.against) if args.against else None
    for run, name, values in logs(laws):
        digest.update(np.ascontiguousarray(values).tobytes())
        runs.add(run)
        key = f'{run}/{name}'
        if args.save:
            kept[key] = values
        if before is not None:
            old = before[key]
            both = np.isfinite(old) & np.isfinite(values)
            if not np.array_equal(np.isfinite(old), np.isfinite(values)):
                worst[name] = np.inf
            elif both.any():
                worst[name] = max(worst.get(name, 0.0),
                                  float(np.max(np.abs(old[both] - values[both]))))
    print(len(runs), digest.hexdigest())
    if args.save:
        np.savez_compressed(args.save, **kept)
    for name, difference in sorted(worst.items()):
        print(f'{name}: largest difference {difference:.3g}')


if __name__ == '__main__':
    main()
