"""
Offline: how much better than the laws an ideal plan starts each member of the robust suite.

``bench_family_bound.py`` bounds every law's error from below, but loosely: it lets the
robot turn at full yaw rate while it drives at full speed, which the wheels do not allow.
This script comes at the same question from above. For each member of the held-out
family it plans the start, up to the first kick or push, with everything a law lacks:
the whole reference known in advance, no lag, dead time or noise, the real wheels and
track known. The plan is the speed and yaw rate of every control period that minimize
the sum of squared position errors, under the limits of the member's controller (speed,
acceleration and yaw rate, scaled by the real wheels and track) and the real wheels'
speed limit, found by L-BFGS-B from each of Kanayama's, FF+FB's and the MPC's commands
of the same run in turn; the best of the three counts. So it is a local optimum near
what the laws do, not a bound: a manoeuvre unlike all three could do better.

What a member's timed RMSE would be with the ideal start is the ideal plan's squared
error up to the first disturbance plus a law's after it (the shares add up in the mean
square). The table gives the medians over the members, each over Kanayama's:

- FF+FB as it is, and the least of the three laws member by member;
- the ideal start, with FF+FB's error after the first disturbance, and with the least
  of the three laws' after it;
- the ideal start alone (nothing after the first disturbance), beside the lower bound.

With ``--kicks`` it plans instead the recovery from one kick, the part it cannot plan
within a member (where the laws' states at a kick differ): a straight line from rest on
the family's base and limits, at 0.1 or 0.2 m/s, kicked at 8 s by 0.1 or 0.25 m at 0 to
180 degrees from the direction of travel, with almost no noise. The ideal plan starts
from the kicked pose of a robot that was on the reference at its speed and heading, and
the table gives the integral of the squared error over the 6 s after the kick for each
law and the plan (the plan searched from each law's commands after the kick).

    .venv/bin/python test/bench_family_ideal.py [--members N] [--seed S] [--jobs J]
    .venv/bin/python test/bench_family_ideal.py --kicks
"""

from concurrent.futures import ProcessPoolExecutor
import math

from bench_family_bound import family_parser, first_disturbance, lower_bound, over_members
from diff_drive_tracking.core.laws import Law
from diff_drive_tracking.core.scenario import scenario_from_dict
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.studies.benchmark import load_suite, with_gains
from diff_drive_tracking.studies.family import (CONTROL_RATE, LIMITS, member, PHYSICS_RATE,
                                                ROBOT)
import numpy as np
from scipy.optimize import minimize

LAWS = (Law.KANAYAMA, Law.FF_FB, Law.MPC)
PENALTY = 1e5          # [s^2] the weight of a squared speed over a limit, against errors
ITERATIONS = 3000      # of L-BFGS-B per start
KICK_TIME = 8.0        # [s] the kick of --kicks, at cruise speed
KICKS = [(speed, bearing, size) for speed in (0.1, 0.2) for bearing in (0, 45, 90, 135, 180)
         for size in (0.1, 0.25)]    # [m/s], [degrees from the direction of travel], [m]


def rollout(pose, v, omega, dt):
    """Return x, y, theta at each period's start of the unicycle (eq. 1), Euler steps."""
    theta = pose[2] + dt * np.concatenate([[0.0], np.cumsum(omega)[:-1]])
    x = pose[0] + dt * np.concatenate([[0.0], np.cumsum(v * np.cos(theta))[:-1]])
    y = pose[1] + dt * np.concatenate([[0.0], np.cumsum(v * np.sin(theta))[:-1]])
    return x, y, theta


def later(values):
    """Return for each index the sum of the values after it."""
    return np.concatenate([np.cumsum(values[::-1])[::-1][1:], [0.0]])


def plan(pose, x_ref, y_ref, dt, limits, starts, speed0=0.0):
    """
    Return the least sum of squared position errors [m^2] of a plan from ``pose``.

    :param limits: (speed [m/s], yaw rate [rad/s], wheel speed [m/s], half the track [m],
        acceleration [m/s^2]) of the real base
    :param starts: (v, omega) series to start the search from, one per law
    :param speed0: the speed [m/s] at ``pose``
    """
    speed, yaw_rate, wheel, half, acceleration = limits
    n = len(x_ref)

    def cost(z):
        """Return the cost and its gradient; z: the speed's changes, then the yaw rates."""
        v, omega = speed0 + np.cumsum(z[:n]), z[n:]
        x, y, theta = rollout(pose, v, omega, dt)
        ex, ey = x - x_ref, y - y_ref
        fast = np.maximum(0.0, np.abs(v) - speed)
        wheels = np.maximum(0.0, np.abs(v) + half * np.abs(omega) - wheel)
        value = np.sum(ex ** 2 + ey ** 2) + PENALTY * np.sum(fast ** 2 + wheels ** 2)
        # the gradient backwards through the Euler steps
        gx, gy = later(2.0 * ex), later(2.0 * ey)
        d_v = dt * (gx * np.cos(theta) + gy * np.sin(theta))
        d_v += 2.0 * PENALTY * (fast + wheels) * np.sign(v)
        d_omega = dt * later(dt * v * (gy * np.cos(theta) - gx * np.sin(theta)))
        d_omega += 2.0 * PENALTY * half * wheels * np.sign(omega)
        return value, np.concatenate([np.cumsum(d_v[::-1])[::-1], d_omega])

    step = acceleration * dt
    bounds = [(-step, step)] * n + [(-yaw_rate, yaw_rate)] * n
    best = math.inf
    for v, omega in starts:
        z = np.concatenate([np.clip(np.diff(v, prepend=speed0), -step, step),
                            np.clip(omega, -yaw_rate, yaw_rate)])
        found = minimize(cost, z, jac=True, method='L-BFGS-B', bounds=bounds,
                         options={'maxiter': ITERATIONS}).x
        # within the limits exactly: the speed clamped, both scaled to the wheels' limit
        v, omega = np.clip(speed0 + np.cumsum(found[:n]), -speed, speed), found[n:]
        scale = np.minimum(1.0, wheel / np.maximum(1e-12, np.abs(v) + half * np.abs(omega)))
        x, y, _ = rollout(pose, v * scale, omega * scale, dt)
        best = min(best, float(np.sum((x - x_ref) ** 2 + (y - y_ref) ** 2)))
    return best


def measure(job):
    """Return per law (squared error sum before, after the first disturbance), ideal, bound."""
    seed, index = job
    suite = load_suite('robust')
    scenario = member(seed, index)
    nominal, c = scenario.robot, scenario.controller
    real = scenario.disturbances.geometry(0.0, nominal)          # the base's own wheels
    radius = real.wheel_radius / nominal.wheel_radius
    turn = radius * nominal.track_width / real.track_width      # commanded to real yaw rate
    limits = (radius * c.max_linear_speed, turn * c.max_angular_speed,
              real.max_wheel_speed * real.wheel_radius, 0.5 * real.track_width,
              radius * c.max_linear_acceleration)
    logs = [simulate(with_gains(scenario, law, suite.parameters[law])).log for law in LAWS]
    t = logs[0].t - logs[0].t[0]
    before = t < first_disturbance(scenario)
    shares = []
    for log in logs:
        error = (log.x - log.x_ref) ** 2 + (log.y - log.y_ref) ** 2
        shares.append((float(np.sum(error[before])), float(np.sum(error[~before]))))
    start, m = scenario.initial_pose(), int(np.sum(before))
    x_ref, y_ref = logs[0].x_ref[:m], logs[0].y_ref[:m]
    ideal = plan((start.x, start.y, start.theta), x_ref, y_ref, float(t[1] - t[0]), limits,
                 [(radius * log.v_cmd[:m], turn * log.omega_cmd[:m]) for log in logs])
    bound = lower_bound(scenario, logs[0].t, logs[0].x_ref, logs[0].y_ref)
    return shares, ideal, float(np.sum(bound ** 2)), len(t)


def kicked(speed: float, bearing: float, size: float):
    """Return the line of ``--kicks`` at ``speed``, kicked at KICK_TIME (module doc)."""
    angle = math.radians(bearing)
    return scenario_from_dict({
        'name': 'kicked', 'duration': KICK_TIME + 6.0, 'control_rate': CONTROL_RATE,
        'physics_rate': PHYSICS_RATE, 'initial': {'speed': 0.0}, 'robot': dict(ROBOT),
        'trajectory': {'type': 'line', 'profile': 'trapezoid', 'speed': speed,
                       'length': KICK_TIME * speed + 3.0, 'max_acceleration': 0.5},
        'controller': {'law': 'ff_fb', **LIMITS},
        'disturbances': [{'type': 'pose_kick', 'time': KICK_TIME, 'theta': 0.0,
                          'x': size * math.cos(angle), 'y': size * math.sin(angle)}],
        'noise': {'position_std': 1e-6, 'heading_std': 1e-6}, 'seed': 1}, source='kicked')


def measure_kick(case):
    """Return each law's and the ideal plan's integral of squared error after the kick."""
    speed, bearing, size = case
    suite, scenario = load_suite('robust'), kicked(speed, bearing, size)
    logs = [simulate(with_gains(scenario, law, suite.parameters[law])).log for law in LAWS]
    log = logs[0]
    # the pose logged at the kick's instant is the one before it; the next has it
    dt, after = float(log.t[1] - log.t[0]), log.t - log.t[0] > KICK_TIME + 1e-9
    k = int(np.argmax(after))
    ise = [dt * float(np.sum(((g.x - g.x_ref) ** 2 + (g.y - g.y_ref) ** 2)[after]))
           for g in logs]
    angle = math.radians(bearing) + log.theta_ref[k]
    pose = (log.x_ref[k] + size * math.cos(angle), log.y_ref[k] + size * math.sin(angle),
            log.theta_ref[k])
    c, g = scenario.controller, scenario.robot
    limits = (c.max_linear_speed, c.max_angular_speed, g.max_wheel_speed * g.wheel_radius,
              0.5 * g.track_width, c.max_linear_acceleration)
    ideal = plan(pose, log.x_ref[after], log.y_ref[after], dt, limits,
                 [(g.v_cmd[after], g.omega_cmd[after]) for g in logs], float(log.v_ref[k]))
    return ise + [dt * ideal]


def kicks(jobs: int) -> None:
    """Print the table of ``--kicks``."""
    with ProcessPoolExecutor(jobs) as pool:
        results = np.array(list(pool.map(measure_kick, KICKS)))
    names = [law.value for law in LAWS] + ['ideal plan']
    print('integral of the squared position error over the 6 s after a kick [mm^2 s]:')
    print('| speed [m/s] | bearing [deg] | kick [m] | ' + ' | '.join(names) + ' |')
    print('|' + '---|' * (3 + len(names)))
    for case, row in zip(KICKS, results):
        print('| {} | {} | {} | '.format(*case) + ' | '.join(f'{1e6 * r:.0f}' for r in row) +
              ' |')
    total = results.sum(axis=0)
    print('| sum | | | ' + ' | '.join(f'{1e6 * r:.0f}' for r in total) + ' |')


def main():
    """Print the table."""
    parser = family_parser(__doc__)
    parser.add_argument('--kicks', action='store_true',
                        help='plan the recovery from one kick on a line instead (module doc)')
    args = parser.parse_args()
    if args.kicks:
        kicks(args.jobs)
        return
    results = over_members(measure, args)
    kanayama, paper = LAWS.index(Law.KANAYAMA), LAWS.index(Law.FF_FB)

    def rmse(before, after, samples):
        """Return the timed RMSE [m] of squared error sums over a run of samples."""
        return math.sqrt((before + after) / samples)
    columns = {
        'Kanayama': [rmse(*s[kanayama], n) for s, _, _, n in results],
        'FF+FB': [rmse(*s[paper], n) for s, _, _, n in results],
        'least of the three laws': [min(rmse(*law, n) for law in s) for s, _, _, n in results],
        'ideal start, FF+FB after': [rmse(ideal, s[paper][1], n)
                                     for s, ideal, _, n in results],
        'ideal start, the least after': [rmse(ideal, min(law[1] for law in s), n)
                                         for s, ideal, _, n in results],
        'ideal start alone': [rmse(ideal, 0.0, n) for _, ideal, _, n in results],
        'lower bound': [rmse(bound, 0.0, n) for _, _, bound, n in results],
    }
    reference = np.median(columns['Kanayama'])
    closer = sum(ideal >= 0.9 ** 2 * s[paper][0] for s, ideal, _, _ in results)
    print(f'{args.members} members of the family of seed {args.seed}, timed RMSE p50 [mm] '
          f"and over Kanayama's:")
    print('| ' + ' | '.join(columns) + ' |')
    print('|' + '---|' * len(columns))
    print('| ' + ' | '.join(f'{1e3 * np.median(v):.2f} ({np.median(v) / reference:.3f}x)'
                            for v in columns.values()) + ' |')
    print(f"the ideal start is within 10 % of FF+FB's start RMSE on {closer} of "
          f'{args.members} members')


if __name__ == '__main__':
    main()
