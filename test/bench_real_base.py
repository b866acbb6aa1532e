"""
Real time, separate processes, shipped parameter files: the controller on a slipping base.

Starts the simulator as a base whose ground moves 0.9x the linear and 1.1x the angular
speed its wheels report (the odometry twist), with a 50 ms wheel lag and 3 mm / 3 mrad
noise on the odometry pose, in real time at 50 Hz; the trajectory publisher and the
controller run with the shipped config files (the default 1 m circle at 0.16 m/s, timer
trigger, real-base defaults), each in its own process. A listener in this process computes
the RMSE of eq. (17) of the ground truth against the reference after a 10 s transient.

    .venv/bin/python test/bench_real_base.py [--runs N] [--paper] [--law LAW]
        [--late SECONDS] [--steady-from SECONDS] [--at X Y THETA]

``--paper`` runs the controller with the paper's plain law instead, for comparison;
``--law`` runs another law (``mpc``, ``rpp``, ...) with its default parameters. Each run
also reports how long the controller's cycles took to compute, from its /diagnostics (the
median over the run of its 10 s windows' median and 99th percentile), and the control
periods its 50 Hz timer missed.
``--late`` starts the base only once the reference has run that long (a late start: slow
discovery, a late driver), so the controller first hears odometry at least that late.
Prints one line per run and the median; real-time runs on a shared machine vary from run
to run.
"""

import argparse
import math
import os
from pathlib import Path
import statistics
import subprocess
import sys
import time

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent
STEADY_FROM = 10.0   # [s]
BASE = ['-p', 'odometry_twist:=encoders', '-p', 'wheel_radius_scale:=0.9',
        '-p', 'track_width_scale:=0.8182', '-p', 'actuator_time_constant:=0.05',
        '-p', 'position_noise_std:=0.003', '-p', 'heading_noise_std:=0.003',
        '-p', 'physics_rate:=200.0', '-p', 'odom_rate:=50.0', '-p', 'seed:=3']
PAPER = ['-p', 'speed_source:=odometry', '-p', 'latency_compensation:=false',
         '-p', 'integral_time:=0.0', '-p', 'saturation:=independent',
         '-p', 'turn_gain:=0.0', '-p', 'direction:=free']


def start(executable, config, extra):
    """Start a console script, with a shipped parameter file when ``config`` names one."""
    files = ['--params-file', str(ROOT / 'config' / config)] if config else []
    args = [str(BIN / executable), '--ros-args', *files, *extra]
    return subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def controller_diagnostics(node):
    """
    Subscribe ``node`` to /diagnostics; return the controller's reports (dicts) as they come.

    Its own word on hearing odometry (its odometry age), since discovery here can take 3 s:
    a reference that starts before would start with the robot behind it; and on how long
    its cycles take.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    reports = []
    node.create_subscription(DiagnosticArray, '/diagnostics', lambda msg: reports.extend(
        {kv.key: kv.value for kv in status.values} for status in msg.status
        if status.hardware_id == 'controller'), 10)
    return reports


def hears_odometry(reports) -> bool:
    """Return whether the controller has said it hears odometry."""
    return any(float(r['odometry_age']) < 1.0 for r in reports)


def cycle_times(reports) -> tuple:
    """Return the medians of the p50 and p99 cycle times while tracking [ms], and missed."""
    tracking = [r for r in reports if r['status'] == 'TRACKING']
    if not tracking:
        return math.nan, math.nan, 0
    return (statistics.median(float(r['cycle_time_p50_ms']) for r in tracking),
            statistics.median(float(r['cycle_time_p99_ms']) for r in tracking),
            int(reports[-1]['missed_cycles']))


def one_run(seconds: float, paper: bool, late: float = 0.0,
            steady_from: float = STEADY_FROM, at=None, law: str = '') -> tuple:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from diff_drive_tracking.studies.bench import stop_processes
    from diff_drive_tracking.studies.harness import RunCollector

    rclpy.init()
    collector = RunCollector()
    executor = SingleThreadedExecutor()
    executor.add_node(collector)
    reports = controller_diagnostics(collector)
    extra = (PAPER if paper else []) + (['-p', f'law:={law}'] if law else [])
    processes = [start('controller', 'controller.yaml', extra)]
    try:
        if late > 0.0:
            # the reference first; the base once the reference has run ``late`` seconds (the
            # trajectory as given: anchored at the robot it would wait for its odometry)
            processes.append(start('trajectory_publisher', 'trajectory_publisher.yaml',
                                   ['-p', f'duration:={seconds}', '-p', 'start_delay:=4.0',
                                    '-p', 'anchor:=fixed']))
            waited = time.monotonic()
            while not collector.record.references or max(
                    r.t for r in collector.record.references.values()) - min(
                    r.t for r in collector.record.references.values()) < late:
                if time.monotonic() - waited > 60.0:
                    raise RuntimeError('no reference within 60 s')
                executor.spin_once(timeout_sec=0.05)
        placed = [] if at is None else [
            '-p', f'initial_x:={at[0]}', '-p', f'initial_y:={at[1]}',
            '-p', f'initial_theta:={at[2]}']
        processes.append(start('simulator', 'simulator.yaml', BASE + placed))
        waited = time.monotonic()
        while not hears_odometry(reports):
            if time.monotonic() - waited > 30.0:
                raise RuntimeError('the controller did not hear the simulator within 30 s')
            executor.spin_once(timeout_sec=0.1)
        if late == 0.0:
            # the reference starts once the controller can have heard it (discovery: 3 s)
            processes.append(start('trajectory_publisher', 'trajectory_publisher.yaml',
                                   ['-p', f'duration:={seconds}', '-p', 'start_delay:=4.0']))
        deadline = time.monotonic() + seconds + 30.0
        record = collector.record
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
            refs = record.references
            if refs and record.truth and max(record.truth) > max(refs) and \
                    max(refs.values(), key=lambda r: r.t).t - min(
                        refs.values(), key=lambda r: r.t).t >= seconds - 0.05:
                break
        steady = record.metrics(steady_from)
        # how long the reference had run at the first pose of the base [s]
        first_reference = min(r.t for r in record.references.values())
        lateness = min(record.truth) / 1e9 - first_reference
        return steady.rmse_x, steady.rmse_y, lateness, cycle_times(reports)
    finally:
        stop_processes(processes)
        collector.destroy_node()
        rclpy.shutdown()


def main(argv=None) -> int:
    """Run the benchmark; print the RMSE after the transient per run and the median."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--runs', type=int, default=3, help='runs (default 3)')
    parser.add_argument('--seconds', type=float, default=40.0,
                        help='trajectory duration [s] (default 40)')
    parser.add_argument('--paper', action='store_true', help="the paper's plain law")
    parser.add_argument('--law', default='', help='run this law (default: the shipped one)')
    parser.add_argument('--steady-from', type=float, default=STEADY_FROM, metavar='SECONDS',
                        help='the steady state starts at this trajectory time [s] (default '
                        '%(default)s; a late start needs longer to catch up)')
    parser.add_argument('--at', type=float, nargs=3, metavar=('X', 'Y', 'THETA'),
                        help='start the base at this pose [m, m, rad] instead of at the '
                        'start of the circle (anchor: robot moves the circle there)')
    parser.add_argument('--late', type=float, default=0.0, metavar='SECONDS',
                        help='start the base once the reference has run this long [s] '
                        '(default 0: the reference starts after the controller hears it)')
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(60 + os.getpid() % 40))
    os.environ.setdefault('ROS_LOG_DIR', '/tmp/ddt_bench_logs')
    label = 'paper law' if args.paper else 'defaults'
    if args.law:
        label += f', law {args.law}'
    results = []
    for k in range(args.runs):
        x, y, lateness, (p50, p99, missed) = one_run(args.seconds, args.paper, args.late,
                                                     args.steady_from, args.at, args.law)
        results.append((x, y, p50, p99))
        load = os.getloadavg()[0]
        when = (f'{lateness:.2f} s after' if lateness >= 0.0 else f'{-lateness:.2f} s before')
        print(f'run {k + 1} ({label}): RMSE after {args.steady_from:g} s x {x * 1e3:.2f} mm, '
              f'y {y * 1e3:.2f} mm; the base started {when} the reference; cycle p50 '
              f'{p50:.3f} ms, p99 {p99:.3f} ms, {missed} periods missed '
              f'(load {load:.1f})', flush=True)
    print(f'median: x {statistics.median(r[0] for r in results) * 1e3:.2f} mm, '
          f'y {statistics.median(r[1] for r in results) * 1e3:.2f} mm, cycle p50 '
          f'{statistics.median(r[2] for r in results):.3f} ms, p99 '
          f'{statistics.median(r[3] for r in results):.3f} ms')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
