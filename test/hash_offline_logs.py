"""
Print one hash of every offline log, to show that a refactoring changed no number.

The logs: the shipped scenarios and ten robust-suite members under each of the laws named
(default all seven, 196 runs).

    .venv/bin/python test/hash_offline_logs.py [LAW ...]   # same hash, same logs

Run it on the commit before a change and on the change: the same hash is the same logs.
"""

import hashlib
from pathlib import Path
import sys

from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.core.laws import Law
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.studies.benchmark import load_suite, suite_scenario
import numpy as np

ROBUST_MEMBERS = 10


def main() -> None:
    """Print the number of runs and the SHA-256 of all their log arrays."""
    laws = [Law(name) for name in sys.argv[1:]] or list(Law)
    digest, runs = hashlib.sha256(), 0
    scenarios = [load_scenario(str(path)) for path in
                 sorted(Path('config/scenarios').glob('*.yaml')) if 'training' not in path.name]
    scenarios += [suite_scenario(name)
                  for name in list(load_suite('robust').scenarios)[:ROBUST_MEMBERS]]
    for scenario in scenarios:
        for law in laws:
            for field in simulate(scenario.with_law(law)).log:
                digest.update(np.ascontiguousarray(np.asarray(field, dtype=float)).tobytes())
            runs += 1
    print(runs, digest.hexdigest())


if __name__ == '__main__':
    main()
