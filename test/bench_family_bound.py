"""
Offline: how far the robust suite's laws are from what any law could reach.

For each member of the held-out family (the ``robust`` suite) this prints a lower bound on
its timed RMSE that holds for every law, beside Kanayama's and FF+FB's RMSE (the gains of
``config/benchmark.yaml``). The bound counts only the start, up to the member's first
disturbance (a kick or a push), and only what the limits allow there: starting at rest,
the robot's speed is at most the real wheel radius's share of ``max_linear_speed``, and of
what ``max_linear_acceleration`` allows period by period, after the dead time; its heading
turns at most at ``max_angular_speed`` (scaled by the real wheels and track); the base's
lag and the rest of the run are left out, which only lowers the bound. At each sample the
progress towards the reference, along the line from the start to it, is at most the
integral of that speed times the cosine of how far the heading can still be from that
line (either sense of travel), so the distance left is at least the rest. A run of
either law below the bound at any sample would mean the bound is wrong: the script then
stops with that member's number.

With ``--rows FILE``, the rows of ``ddt benchmark --suite robust --json``, it prints instead
what an oracle would reach that picked, member by member, the law of least timed RMSE
(the median of that least RMSE over Kanayama's median), and on how many members each law
is that law.

    .venv/bin/python test/bench_family_bound.py [--members N] [--seed S] [--jobs J]
    .venv/bin/ddt benchmark --suite robust --json > rows.json
    .venv/bin/python test/bench_family_bound.py --rows rows.json
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
import json
import math

from diff_drive_tracking.core.disturbance import PoseKick, VelocityDisturbance
from diff_drive_tracking.core.laws import Law
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.studies.benchmark import load_suite, with_gains
from diff_drive_tracking.studies.family import HELD_OUT_SEED, member, TRAINING_SEED
import numpy as np

FINE = 1e-3   # [s] the step of the speed and heading bounds' integrals


def first_disturbance(scenario) -> float:
    """Return the time of the first kick or push [s], inf without one."""
    times = [e.time if isinstance(e, PoseKick) else e.start
             for e in scenario.disturbances.events
             if isinstance(e, (PoseKick, VelocityDisturbance))]
    return min(times, default=math.inf)


def lower_bound(scenario, t: np.ndarray, x_ref: np.ndarray, y_ref: np.ndarray) -> np.ndarray:
    """Return per sample a distance [m] below the error of any law (module doc)."""
    c, g = scenario.controller, scenario.robot
    real = scenario.disturbances.geometry(0.0, g)                # the base's own wheels
    radius, track = real.wheel_radius / g.wheel_radius, real.track_width / g.track_width
    period, dead = scenario.control_period, scenario.actuators.dead_time
    wheels = real.max_wheel_speed * real.wheel_radius            # [m/s] either wheel
    fine = np.arange(0.0, t[-1] - t[0] + 2.0 * FINE, FINE)
    acting = np.maximum(0.0, fine - dead)
    # the command of period k is at most max_linear_acceleration (k + 1) periods fast
    commanded = np.minimum(c.max_linear_speed,
                           c.max_linear_acceleration * period * (np.floor(acting / period)
                                                                 + 1.0))
    speed = np.where(fine >= dead, np.minimum(commanded * radius, wheels), 0.0)
    yaw_rate = min(c.max_angular_speed * radius / track, 2.0 * wheels / real.track_width)
    turned = yaw_rate * np.maximum(0.0, fine - dead)               # [rad] at most by then
    start = scenario.initial_pose()
    bound = np.zeros_like(t)
    for k in np.nonzero(t - t[0] < first_disturbance(scenario))[0]:
        dx, dy = x_ref[k] - start.x, y_ref[k] - start.y
        distance = math.hypot(dx, dy)
        if distance == 0.0:
            continue
        off = math.atan2(dy, dx) - start.theta           # the line against the heading
        off = abs((off + 0.5 * math.pi) % math.pi - 0.5 * math.pi)     # either sense
        n = min(int(round((t[k] - t[0]) / FINE)), len(fine) - 2)
        # the upper sum: both bounds grow, so each step takes its end's values
        progress = FINE * np.sum(speed[1:n + 1] *
                                 np.cos(np.maximum(0.0, off - turned[1:n + 1])))
        bound[k] = max(0.0, distance - progress)
    return bound


def measure(job):
    """Return (Kanayama's, FF+FB's, the bound's) timed RMSE of one member [m]."""
    seed, index = job
    suite = load_suite('robust')
    scenario = member(seed, index)
    rmse, bound = [], None
    for law in (Law.KANAYAMA, Law.FF_FB):
        log = simulate(with_gains(scenario, law, suite.parameters[law])).log
        error = np.hypot(log.x - log.x_ref, log.y - log.y_ref)
        rmse.append(float(np.sqrt(np.mean(error ** 2))))
        if bound is None:
            bound = lower_bound(scenario, log.t, log.x_ref, log.y_ref)
        if np.any(error < bound - 1e-9):
            raise SystemExit(f'member {index}: {law.value} beats the bound; it is wrong')
    return (*rmse, float(np.sqrt(np.mean(bound ** 2))))


def oracle(path: str) -> None:
    """Print the median of the least timed RMSE of the laws, member by member."""
    members = {}
    try:
        with open(path) as f:
            rows = json.load(f)
        for r in rows:
            distance = math.hypot(r['rmse_x'], r['rmse_y'])
            members.setdefault(r['scenario'], {})[r['law']] = distance
    except (OSError, ValueError, TypeError, KeyError) as error:
        raise SystemExit(f'{path}: not the rows of ddt benchmark --json ({error!r})')
    if not members or not all('kanayama' in m for m in members.values()):
        raise SystemExit(f'{path}: no rows, or a member without a kanayama row')
    laws = sorted(next(iter(members.values())))
    least = np.median([min(m.values()) for m in members.values()])
    kanayama = np.median([m['kanayama'] for m in members.values()])
    print(f'{len(members)} members, laws {", ".join(laws)}: the least timed RMSE member by '
          f'member, p50 {1e3 * least:.2f} mm, {least / kanayama:.3f}x Kanayama '
          f'({1e3 * kanayama:.2f} mm)')
    lowest = [min(m, key=m.get) for m in members.values()]
    print('members on which each law has the least timed RMSE: ' +
          ', '.join(f'{law} {lowest.count(law)}' for law in laws if law in lowest))


def family_parser(doc: str) -> argparse.ArgumentParser:
    """Return the options of the family benchmarks: --members, --seed, --jobs."""
    parser = argparse.ArgumentParser(description=doc.split('\n\n')[0])
    parser.add_argument('--members', type=int, default=60)
    parser.add_argument('--seed', type=int, default=HELD_OUT_SEED,
                        help=f'the family (default {HELD_OUT_SEED}, the held-out one; '
                             f'{TRAINING_SEED} is the training family)')
    parser.add_argument('--jobs', type=int, default=2)
    return parser


def over_members(measure, args) -> list:
    """Return measure((seed, index)) of each member of the family, in ``--jobs`` processes."""
    with ProcessPoolExecutor(args.jobs) as pool:
        return list(pool.map(measure, [(args.seed, i) for i in range(args.members)]))


def main():
    """Print the table."""
    parser = family_parser(__doc__)
    parser.add_argument('--rows', metavar='FILE',
                        help='rows of ddt benchmark --json: print the oracle instead')
    args = parser.parse_args()
    if args.rows:
        oracle(args.rows)
        return
    results = np.array(over_members(measure, args))
    kanayama, paper, bound = np.median(results, axis=0)
    near = int(np.sum(results[:, 1] <= 1.1 * results[:, 2]))
    print(f'{args.members} members of the family of seed {args.seed}, timed RMSE p50 [mm]:')
    print('| Kanayama | FF+FB | lower bound of any law | FF+FB / Kanayama | bound / Kanayama '
          '| FF+FB within 10 % of the bound |')
    print('|---|---|---|---|---|---|')
    print(f'| {1e3 * kanayama:.2f} | {1e3 * paper:.2f} | {1e3 * bound:.2f} '
          f'| {paper / kanayama:.3f}x | {bound / kanayama:.3f}x | {near} of {args.members} |')


if __name__ == '__main__':
    main()
