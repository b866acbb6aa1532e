"""
The mutation score per module, from the results of ``mutmut run`` (``make mutants``).

Reads ``mutmut results --all true`` and prints per mutated module the mutants, how many
the tests killed (a failing test, or a timeout: the mutant never finished), how many
survived (the tests passed) and how many no selected test ran, and the score, killed over
all. Exit status 1 when a module is below its goal (90 % for the laws and the tracker,
80 % for the rest), so that ``make mutants`` says it.

    .venv/bin/python test/mutation_scores.py [--survivors]
"""

import argparse
from collections import Counter, defaultdict
import re
import subprocess
import sys

KILLED = ('killed', 'timeout')
STRICT = ('diff_drive_tracking.core.laws.', 'diff_drive_tracking.core.tracker')
LINE = re.compile(r'^\s*(?P<name>\S+?)__mutmut_\d+: (?P<status>.+)$')


def module_of(name: str) -> str:
    """Return the module of a mangled mutant name: the part before the function's x."""
    head, _, _ = name.partition('.xǁ')
    if head != name:
        return head
    return name.rsplit('.x_', 1)[0]


def goal_of(module: str) -> float:
    """Return the score [share] the module must reach."""
    return 0.9 if module.startswith(STRICT) else 0.8


def main() -> int:
    """Print the table; return 1 if a module misses its goal."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--survivors', action='store_true',
                        help='also list every mutant not killed')
    args = parser.parse_args()
    out = subprocess.run([sys.executable, '-m', 'mutmut', 'results', '--all', 'true'],
                         capture_output=True, text=True, check=True).stdout
    counts = defaultdict(Counter)
    left = []
    for line in out.splitlines():
        match = LINE.match(line)
        if match is None:
            continue
        status = match['status'].strip()
        counts[module_of(match['name'])][status] += 1
        if status not in KILLED:
            left.append(line.strip())
    if not counts:
        print('no mutants: run `make mutants` first', file=sys.stderr)
        return 1
    missed = False
    print('| module | mutants | killed | survived | no test | score | goal |')
    print('|---|---|---|---|---|---|---|')
    for module in sorted(counts):
        c = counts[module]
        total = sum(c.values())
        killed = sum(c[s] for s in KILLED)
        score, goal = killed / total, goal_of(module)
        missed = missed or score < goal
        print(f'| {module.removeprefix("diff_drive_tracking.")} | {total} | {killed} | '
              f'{c["survived"]} | {c["no tests"]} | {100 * score:.1f} % | {100 * goal:.0f} % |')
    if args.survivors:
        print('\n'.join(left))
    return 1 if missed else 0


if __name__ == '__main__':
    sys.exit(main())
