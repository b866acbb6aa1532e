"""
The mutation score per module, from the results of ``mutmut run`` (``make mutants``).

Reads ``mutmut results --all true`` and prints per mutated module the mutants, how many
the tests killed (a failing test, or a timeout: the mutant never finished), how many
survived (the tests passed) and how many no selected test ran, and the score, killed over
all. Exit status 1 when a module is below its goal (90 % for the laws and the tracker,
80 % for the rest), so that ``make mutants`` says it.

    .venv/bin/python test/mutation_scores.py [--survivors] [--document PATH]

``--document`` writes every survivor with its change and a kind (:func:`kind_of`): the
changes that can only differ in a warning, at an exact float equality, at an exact zero
divisor of a sign test, in a dtype that the arithmetic after it makes float anyway, in
falsiness or in a message's text; those shown equivalent by reading (``EQUIVALENT``, each
with its reason); and the rest, which no unit test tells apart from the code (the gaps).
"""

import argparse
from collections import Counter, defaultdict
import re
import subprocess
import sys
from typing import List, Tuple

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


COMPARISON = re.compile(r'<=|>=|<|>')
KINDS = {
    'warning': 'numpy error state: only whether a warning is raised (equivalent)',
    'boundary': 'a comparison moved across equality: differs only where two floats are '
                'exactly equal',
    'dtype': 'dtype dropped: the values are the same in the float arithmetic that follows '
             '(equivalent)',
    'falsy': 'None for False (or 0): falsy alike where it is tested (equivalent)',
    'path': 'a type test that sends plain floats the numpy way: the same values, under '
            'numpy error state (equivalent)',
    'text': "an error message's text",
    'sign': 'a sign test of a product made one of a quotient: the same sign unless the '
            'divisor is exactly 0.0',
    'equivalent': 'shown equivalent by reading: the reason is in the row',
    'gap': 'not shown equivalent: no unit test tells it apart (a gap)',
}


# Survivors shown equivalent by reading: (module, line removed, line added, why). The
# texts survive an edit elsewhere in the function (which renumbers its mutants); a row
# that no longer survives is reported by --document.
EQUIVALENT_ROWS = (
    ('core.trajectories.sampled',
     'dx, dy = (xy[i + 1] - xy[i]) * piece.direction',
     'dx, dy = (xy[i + 1] - xy[i]) / piece.direction',
     'the direction is +1.0 or -1.0, and x / d is x * d exactly for those'),
    ('core.trajectories.sampled',
     'yaw = math.remainder(heading + yaw_offset, 2.0 * math.pi)',
     'yaw = math.remainder(heading - yaw_offset, 2.0 * math.pi)',
     'the offset is 0 or pi: heading + pi and heading - pi are one angle, and the '
     'remainder maps both to it (to the rounding of the sum, below 1e-15 rad)'),
    ('core.trajectories.sampled',
     'tangent = None if p.yaw is None else p.yaw + (math.pi if reverse else 0.0)',
     'tangent = None if p.yaw is None else p.yaw - (math.pi if reverse else 0.0)',
     'the tangent enters only cos and sin, for which yaw + pi and yaw - pi are one '
     'angle (to the rounding of the sum)'),
    ('core.plan',
     'self._blend: Optional[_Blend] = None',
     'self._blend: Optional[_Blend] = ""',
     'the blend is read only by sample(), which is called while a plan is followed, '
     'and receive() sets it (to None or a blend) before that'),
    ('core.plan',
     'self._identity: Optional[Tuple] = None   # (frame, poses) of the plan followed',
     'self._identity: Optional[Tuple] = ""   # (frame, poses) of the plan followed',
     'the identity is only compared with a (frame, poses) tuple, which "" is not equal '
     'to any more than None is'),
    ('core.plan',
     'self._finished: Optional[Tuple] = None   # and of the last one finished or refused',
     'self._finished: Optional[Tuple] = ""   # and of the last one finished or refused',
     'the same: only compared with a (frame, poses) tuple'),
    ('core.plan',
     'out = tracker.step(now, odometry, [], -math.inf, dt=dt)   # finished: no reference',
     'out = tracker.step(now, odometry, None, -math.inf, dt=dt)   # finished: no reference',
     'the references are only tested for emptiness there, and an end at -inf finishes '
     'the cycle before any is read'),
    ('core.plan',
     'out = tracker.step(now, odometry, [], end + GOAL_SETTLE, dt=dt, start_time=start,',
     'out = tracker.step(now, odometry, None, end + GOAL_SETTLE, dt=dt, start_time=start,',
     'with a reference function given, the tracker never reads the references'),
    ('core.estimation',
     'index = next((i for i in range(len(entries) - 1, -1, -1) if entries[i].t <= t), None)',
     'index = next((i for i in range(len(entries) - 1, -2, -1) if entries[i].t <= t), None)',
     'the extra i = -1 is the newest entry, reached only when every entry is later '
     'than t, and then it is later too'),
    ('core.laws.mpc',
     'per_step = np.stack([np.stack((-limit - offset, limit - offset), axis=-1)',
     'per_step = np.stack([np.stack((-limit - offset, limit - offset), axis=+1)',
     'the arrays stacked are 1-D: axis 1 of the 2-D stack is its last axis'),
    ('core.laws.mpc',
     'speed_change = np.stack((-change - (v_r - previous), change - (v_r - previous)), axis=-1)',
     'speed_change = np.stack((-change - (v_r - previous), change - (v_r - previous)), axis=+1)',
     'the same: a stack of two 1-D arrays, axis 1 is axis -1'),
    ('core.laws.mpc',
     'hessian = sparse.csc_matrix((np.ones(len(r)), r, pointers), shape=(2 * n, 2 * n))',
     'hessian = sparse.csc_matrix((np.ones(len(r)), r, pointers), shape=None)',
     'scipy infers the shape from the pointers and the largest row, 2N - 1 in the full '
     'upper triangle: (2N, 2N)'),
    ('core.laws.mpc',
     'hessian = sparse.csc_matrix((np.ones(len(r)), r, pointers), shape=(2 * n, 2 * n))',
     'hessian = sparse.csc_matrix((np.ones(len(r)), r, pointers), )',
     'the same shape, inferred'),
    ('core.laws.mpc',
     'solver.setup(hessian, np.zeros(2 * n), sparse.csc_matrix(rows), lower, upper,',
     'solver.setup(hessian, None, sparse.csc_matrix(rows), lower, upper,',
     'every solve first updates q (plan()), so the q given at the setup is never used'),
    ('core.laws.mpc',
     'solver.setup(hessian, np.zeros(2 * n), sparse.csc_matrix(rows), lower, upper,',
     'solver.setup(hessian, np.zeros(2 * n), sparse.csc_matrix(rows), None, upper,',
     'every solve first updates l, so the l given at the setup is never used'),
    ('core.laws.mpc',
     'solver.setup(hessian, np.zeros(2 * n), sparse.csc_matrix(rows), lower, upper,',
     'solver.setup(hessian, np.zeros(2 * n), sparse.csc_matrix(rows), lower, None,',
     'every solve first updates u, so the u given at the setup is never used'),
    ('core.laws.mpc',
     'verbose=False, warm_starting=True, polishing=False,',
     'warm_starting=True, polishing=False,',
     "verbosity only prints the solver's progress; the solution is the same"),
    ('core.laws.mpc',
     'verbose=False, warm_starting=True, polishing=False,',
     'verbose=True, warm_starting=True, polishing=False,',
     "verbosity only prints the solver's progress; the solution is the same"),
    ('core.laws.mpc',
     'verbose=False, warm_starting=True, polishing=False,',
     'verbose=False, polishing=False,',
     'warm_starting is on by default in OSQP 1.1.3 (its settings read back 1)'),
    ('core.laws.mpc',
     'verbose=False, warm_starting=True, polishing=False, rho=RHO, adaptive_rho=True, '
     'adaptive_rho_interval=RHO_INTERVAL,',
     'verbose=False, warm_starting=True, rho=RHO, adaptive_rho=True, '
     'adaptive_rho_interval=RHO_INTERVAL,',
     'polishing is off by default in OSQP 1.1.3'),
    ('core.laws.mpc',
     'rho=RHO, adaptive_rho=True, adaptive_rho_interval=RHO_INTERVAL,',
     'adaptive_rho=True, adaptive_rho_interval=RHO_INTERVAL,',
     "RHO is OSQP's default rho, 0.1, and every solve sets it again (update_settings)"),
    ('core.laws.mpc',
     'rho=RHO, adaptive_rho=True, adaptive_rho_interval=RHO_INTERVAL,',
     'rho=RHO, adaptive_rho_interval=RHO_INTERVAL,',
     'adaptive_rho is on by default in OSQP 1.1.3'),
    ('core.laws.mpc',
     'scaling=0, eps_abs=EPSILON, eps_rel=EPSILON, max_iter=MAX_ITER)',
     'scaling=0, eps_abs=EPSILON, eps_rel=EPSILON, )',
     "MAX_ITER is OSQP's default iteration cap, 4000"),
)
EQUIVALENT = {(m, removed, added): why for m, removed, added, why in EQUIVALENT_ROWS}


def kind_of(removed: str, added: str, module: str = '') -> str:
    """Return the kind of a one-line mutation (a key of KINDS)."""
    if (module, removed, added) in EQUIVALENT:
        return 'equivalent'
    if 'errstate' in removed:
        return 'warning'
    if 'type(None) is float' in added:
        return 'path'
    if COMPARISON.sub('<', removed) == COMPARISON.sub('<', added) and removed != added:
        return 'boundary'
    if 'dtype' in removed and 'dtype=float' not in added:
        return 'dtype'
    if removed.replace('False', 'None') == added or removed.replace(' 0.0', ' None') == added:
        return 'falsy'
    if 'XX' in added or ("'" in removed and removed.lower() == added.lower()):
        return 'text'
    if '< 0.0' in removed and any(removed[:i] + ' / ' + removed[i + 3:] == added
                                  for i in range(len(removed))
                                  if removed.startswith(' * ', i)):
        return 'sign'
    return 'gap'


def change_of(name: str) -> Tuple[str, str]:
    """Return the removed and the added line of a mutant (``mutmut show``)."""
    diff = subprocess.run([sys.executable, '-m', 'mutmut', 'show', name],
                          capture_output=True, text=True, check=True).stdout.splitlines()
    removed = ' '.join(line[1:].strip() for line in diff
                       if line.startswith('-') and not line.startswith('---'))
    added = ' '.join(line[1:].strip() for line in diff
                     if line.startswith('+') and not line.startswith('+++'))
    return removed, added


def document(names: List[str], path: str) -> None:
    """Write every survivor, its change and its kind, as markdown, to ``path``."""
    rows = defaultdict(list)
    met = set()
    for name in names:
        removed, added = change_of(name)
        module = module_of(name).removeprefix('diff_drive_tracking.')
        kind = kind_of(removed, added, module)
        met.add((module, removed, added))
        rows[module].append((name.rsplit('.', 1)[-1], removed, added, kind,
                             EQUIVALENT.get((module, removed, added), '')))
    for key in set(EQUIVALENT) - met:
        print(f'EQUIVALENT names a mutant that did not survive: {key}', file=sys.stderr)
    lines = ['# The surviving mutants', '',
             'Generated by `.venv/bin/python test/mutation_scores.py --document '
             'docs/mutation_survivors.md` after `make mutants`; docs/mutation.md has the '
             'scores and what the kinds mean.', '']
    for module in sorted(rows):
        tally = Counter(kind for *_, kind, _ in rows[module])
        lines += [f'## {module}', '',
                  ', '.join(f'{k}: {n}' for k, n in sorted(tally.items())), '',
                  '| mutant | was | became | kind | why |', '|---|---|---|---|---|']
        for mutant, removed, added, kind, why in rows[module]:
            cells = [mutant.replace('ǁ', '.'), removed, added]
            lines.append('| ' + ' | '.join(f'`{c.replace("|", "/")}`' for c in cells) +
                         f' | {kind} | {why} |')
        lines.append('')
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write('\n'.join(lines))


def main() -> int:
    """Print the table; return 1 if a module misses its goal."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--survivors', action='store_true',
                        help='also list every mutant not killed')
    parser.add_argument('--document', metavar='PATH',
                        help='write every survivor, its change and its kind to PATH')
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
    if args.document:
        document([line.split(':')[0] for line in left], args.document)
    return 1 if missed else 0


if __name__ == '__main__':
    sys.exit(main())
