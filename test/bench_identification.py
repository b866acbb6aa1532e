"""
Offline: identification while tracking on bases whose lag and dead time nobody told.

Runs the members of the lagging family (``ddt benchmark --suite lagging``: lags of 0.02 to
0.2 s, dead times of 0 to 80 ms, wheels up to 5 % off, nothing else), or with ``--kind
physics`` of the physics family (``--suite physics``: bases with mass on MuJoCo, where
"told the true values" is the dead time and the setpoint lag of the scenario's
``actuators``; the servo's own lag, which the torque limit and the mass set, is nobody's
number and is not told), with every law at the
gains of ``config/benchmark.yaml`` and prints, per controller, the median and 90th
percentile over the members of the timed position RMSE and the steady RMSE (as ``ddt
benchmark`` measures them); the median ratio of identification to the same law told the
true values; and how far the identified values ended from the true ones (the median and
the largest absolute error of the values in force at the end).

The controllers: the paper's law (ff_fb) with its defaults as they were (lag and dead time
unknown: 0), with identification while tracking (``actuator_identification``), and told
the true values; the MPC and Kanayama, each without and with identification.

    .venv/bin/python test/bench_identification.py [--kind physics] [--members N] [--seed S]
        [--jobs J]
"""

from concurrent.futures import ProcessPoolExecutor

from bench_family_bound import family_parser
from diff_drive_tracking.core.laws import Law
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.studies.benchmark import load_suite, row, with_gains
from diff_drive_tracking.studies.family import LAGGING_SEED, member, PHYSICS_SEED
import numpy as np

CONTROLLERS = (
    ('ff_fb, lag and dead time 0', Law.FF_FB, 'none'),
    ('ff_fb, identification while tracking', Law.FF_FB, 'identify'),
    ('ff_fb, told the true values', Law.FF_FB, 'told'),
    ('mpc, lag and dead time 0', Law.MPC, 'none'),
    ('mpc, identification while tracking', Law.MPC, 'identify'),
    ('kanayama, lag and dead time 0', Law.KANAYAMA, 'none'),
    ('kanayama, identification while tracking', Law.KANAYAMA, 'identify'),
)


SEEDS = {'lagging': LAGGING_SEED, 'physics': PHYSICS_SEED}   # the suites' families


def measure(job):
    """Return per controller (RMSE, steady RMSE, dead time error, lag error) of a member."""
    seed, index, kind = job
    suite = load_suite(kind)
    scenario = member(seed, index, kind)
    true = (scenario.actuators.dead_time, scenario.actuators.time_constant)
    out = {}
    for name, law, how in CONTROLLERS:
        run = with_gains(scenario, law, suite.parameters[law])
        if how == 'identify':
            run = run.with_settings(actuator_identification=True)
        elif how == 'told':
            run = run.with_settings(actuator_dead_time=true[0], actuator_time_constant=true[1],
                                    actuator_identification=False)
        else:
            run = run.with_settings(actuator_identification=False)
        end = {}
        result = simulate(run, on_cycle=lambda t, tracker: end.update(values=tracker.actuators))
        log = result.log
        r = row(run, law, log.t, log.x - log.x_ref, log.y - log.y_ref, log.v_cmd,
                log.omega_cmd)
        errors = (np.nan, np.nan)
        if how == 'identify':
            errors = tuple(abs(a - b) for a, b in zip(end['values'], true))
        out[name] = (float(np.hypot(r['rmse_x'], r['rmse_y'])), r['steady_rmse'], *errors)
    return out


def main():
    """Print the table."""
    parser = family_parser(__doc__)
    parser.add_argument('--kind', choices=tuple(SEEDS), default='lagging',
                        help='the family (default lagging)')
    parser.set_defaults(members=30, seed=None)
    args = parser.parse_args()
    seed = SEEDS[args.kind] if args.seed is None else args.seed
    with ProcessPoolExecutor(args.jobs) as pool:
        results = list(pool.map(measure, [(seed, i, args.kind)
                                          for i in range(args.members)]))
    print(f'{args.members} members of the {args.kind} family of seed {seed}, offline')
    print('| controller | RMSE p50 [mm] | p90 | steady p50 [mm] | p90 | dead time error at '
          'the end, p50 / max [ms] | lag error, p50 / max [ms] |')
    print('|---|---|---|---|---|---|---|')
    for name, _, how in CONTROLLERS:
        values = np.array([r[name] for r in results])
        rmse, steady = 1e3 * values[:, 0], 1e3 * values[:, 1]
        errors = ''
        if how == 'identify':
            dead, lag = 1e3 * values[:, 2], 1e3 * values[:, 3]
            errors = (f' {np.median(dead):.1f} / {np.max(dead):.1f} | {np.median(lag):.1f} / '
                      f'{np.max(lag):.1f} |')
        else:
            errors = ' - | - |'
        print(f'| {name} | {np.median(rmse):.2f} | {np.percentile(rmse, 90):.2f} | '
              f'{np.median(steady):.2f} | {np.percentile(steady, 90):.2f} |{errors}')

    def median(name, column=0):
        return float(np.median([r[name][column] for r in results]))

    identified = 'ff_fb, identification while tracking'
    for against in ('ff_fb, told the true values', 'mpc, lag and dead time 0',
                    'mpc, identification while tracking'):
        print(f'{identified} over {against}: RMSE p50 {median(identified) / median(against):.3f}x,'
              f' steady p50 {median(identified, 1) / median(against, 1):.3f}x')
    ratios = [r[identified][0] / r['ff_fb, told the true values'][0] for r in results]
    print(f'member by member, identification over told: median {np.median(ratios):.3f}x, '
          f'largest {np.max(ratios):.3f}x')


if __name__ == '__main__':
    main()
