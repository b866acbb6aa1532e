"""
Offline: the tuning cost J of every law's tuned parameters, and of the family's settings.

``ddt tune --family 16 --law L --optimizer tpe --trials 48 --held-out 20`` found the
parameters of ``core/defaults.TUNED``; this prints what they cost now, without searching
again: J (mean RMS position error + the effort weight times the RMS wheel acceleration,
``studies/tune.py``) of the tuned point and of the family's own settings (the real-base
poles for the paper's law, each peer's node defaults: what ``ddt tune`` scores as its
baseline), on the first 16 members of the training family and on 20 members of the
held-out family.

    .venv/bin/python test/bench_tuned_costs.py [--jobs J] [LAW ...]
"""

import argparse

from diff_drive_tracking.core.defaults import TUNED
from diff_drive_tracking.core.laws import Law
from diff_drive_tracking.studies.family import HELD_OUT_SEED, member, TRAINING_SEED
from diff_drive_tracking.studies.pool import Pool
from diff_drive_tracking.studies.tune import evaluate, space_for

TRAINING, HELD_OUT = 16, 20     # members, as the tuning command has them


def costs(law: Law, seed: int, count: int, pool) -> tuple:
    """Return J [m] of the tuned point and of the family's own on ``count`` members."""
    values = TUNED[law.value]
    space = space_for(law, values.get('gain_source'))
    runs = [member(seed, i).with_law(law) for i in range(count)]
    tuned = tuple(float(values[name]) for name in space.names)
    best, guess = evaluate(runs, space, [tuned, space.own(runs[0].controller)], pool=pool)
    return best.cost, guess.cost


def main() -> None:
    """Print one row per law: J tuned / the family's own, on training and held-out members."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('laws', nargs='*', default=list(TUNED))
    parser.add_argument('--jobs', type=int, default=1)
    args = parser.parse_args()
    print(f'J [mm]: tuned / the family settings, on {TRAINING} training members (seed '
          f'{TRAINING_SEED}) and {HELD_OUT} held-out members (seed {HELD_OUT_SEED})')
    print(f'{"law":<14}{"training":>22}{"held-out":>22}')
    with Pool(jobs=args.jobs) as pool:
        for name in args.laws:
            law = Law(name)
            train = costs(law, TRAINING_SEED, TRAINING, pool if pool.elsewhere else None)
            held = costs(law, HELD_OUT_SEED, HELD_OUT, pool if pool.elsewhere else None)
            print(f'{name:<14}{1e3 * train[0]:>11.2f} / {1e3 * train[1]:<8.2f}'
                  f'{1e3 * held[0]:>11.2f} / {1e3 * held[1]:<8.2f}')


if __name__ == '__main__':
    main()
