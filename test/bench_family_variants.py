"""
Offline: which of the paper law's real-base guards cost total RMSE on the robust suite.

Runs Kanayama and variants of FF+FB, each with the gains of ``config/benchmark.yaml``, on
the members of the held-out family (the ``robust`` suite) and prints per variant the
median position RMSE and steady RMSE (as ``ddt benchmark`` measures them) over the
members, each over Kanayama's (with a 90 % bootstrap interval of the ratio of the RMSE
medians, the members resampled), the members on which the variant has the lower RMSE, and
the members on which the robot ends driving the reference backwards (more than half of
the commands of the last third against the sense of the reference, both moving); then the
median, over Kanayama's, of the lesser of the defaults' and Kanayama's RMSE member by
member (what a law as good as the better of the two on every member would reach). The
variants switch the guards of ``core/defaults.REAL_BASE`` back to the paper's (``saturation``,
``turn_gain``, ``direction``) and lower the divisor floor ``min_speed`` of eq. (16).

    .venv/bin/python test/bench_family_variants.py [--members N] [--seed S] [--jobs J]
"""

from dataclasses import replace

from bench_family_bound import family_parser, over_members
from diff_drive_tracking.core.laws import Law
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.studies.benchmark import load_suite, row, with_gains
from diff_drive_tracking.studies.family import member
import numpy as np

RESAMPLES = 2000   # of the bootstrap interval of the ratio of medians
MOVING = 0.01   # [m/s] slower than this, neither the robot nor the reference has a sense
PAPER_GUARDS = {'saturation': 'independent', 'turn_gain': 0.0, 'direction': 'free'}
VARIANTS = {
    'defaults': {},
    'saturation independent': {'saturation': 'independent'},
    'turn_gain 0': {'turn_gain': 0.0},
    'direction free': {'direction': 'free'},
    'the three as the paper': PAPER_GUARDS,
    'the paper + min_speed 0.01': {**PAPER_GUARDS, 'min_speed': 0.01},
    'independent + min_speed 0.01': {'saturation': 'independent', 'min_speed': 0.01},
}


def backwards(log) -> bool:
    """Return whether most commands of the run's last third go against the reference."""
    last = slice(2 * len(log.t) // 3, None)
    v, v_ref = log.v_cmd[last], log.v_ref[last]
    moving = (np.abs(v_ref) > MOVING) & (np.abs(v) > MOVING)
    return bool(np.mean(moving & (v * v_ref < 0.0)) > 0.5)


def measure(job):
    """Return per law or variant (RMSE, steady RMSE, backwards) of one member [m]."""
    seed, index = job
    suite = load_suite('robust')
    scenario = member(seed, index)
    out = {}
    runs = [('kanayama', with_gains(scenario, Law.KANAYAMA, suite.parameters[Law.KANAYAMA]))]
    base = with_gains(scenario, Law.FF_FB, suite.parameters[Law.FF_FB])
    runs += [(name, replace(base, controller=replace(base.controller, **settings)))
             for name, settings in VARIANTS.items()]
    for name, run in runs:
        log = simulate(run).log
        r = row(run, run.controller.law, log.t, log.x - log.x_ref, log.y - log.y_ref,
                log.v_cmd, log.omega_cmd)
        out[name] = (float(np.hypot(r['rmse_x'], r['rmse_y'])), r['steady_rmse'],
                     backwards(log))
    return out


def main():
    """Print the table."""
    args = family_parser(__doc__).parse_args()
    results = over_members(measure, args)
    kanayama = np.array([r['kanayama'][:2] for r in results])
    k_rmse, k_steady = np.median(kanayama, axis=0)
    print(f'{args.members} members of the family of seed {args.seed}; '
          f'Kanayama: RMSE p50 {1e3 * k_rmse:.2f} mm, steady p50 {1e3 * k_steady:.2f} mm')
    print('| FF+FB variant | RMSE p50 [mm] | / Kanayama | 90 % interval | steady p50 [mm] '
          '| / Kanayama | lower RMSE than Kanayama | ends driving backwards |')
    print('|---|---|---|---|---|---|---|---|')
    draws = np.random.default_rng(0).integers(0, args.members, (RESAMPLES, args.members))
    for name in VARIANTS:
        values = np.array([r[name][:2] for r in results])
        rmse, steady = np.median(values, axis=0)
        lower = int(np.sum(values[:, 0] < kanayama[:, 0]))
        back = sum(r[name][2] for r in results)
        # the ratio of the medians over members drawn with replacement (paired bootstrap)
        ratios = np.median(values[draws, 0], axis=1) / np.median(kanayama[draws, 0], axis=1)
        low, high = np.percentile(ratios, [5.0, 95.0])
        print(f'| {name} | {1e3 * rmse:.2f} | {rmse / k_rmse:.3f}x | {low:.2f} to {high:.2f} '
              f'| {1e3 * steady:.2f} | '
              f'{steady / k_steady:.3f}x | {lower} | {back} |')
    # what a law as good as the better of the two on every member would reach
    defaults = np.array([r['defaults'][0] for r in results])
    better = np.minimum(defaults, kanayama[:, 0])
    print(f'the lesser of the defaults and Kanayama, member by member: RMSE p50 '
          f'{1e3 * np.median(better):.2f} mm, {np.median(better) / k_rmse:.3f}x Kanayama')


if __name__ == '__main__':
    main()
