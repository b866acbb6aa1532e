"""
Which control rate holds on this machine: the three nodes in real time, separate processes.

For each rate, the simulator (odometry and integration at that rate), the trajectory
publisher (reference at that rate) and the controller (timer trigger at that rate) run for
``--seconds`` of wall time, each in its own process, the controller spinning with rclpy's
SingleThreadedExecutor or its EventsExecutor. A listener in this process counts the
commands; the controller's log gives the control periods its timer missed over the run.

    .venv/bin/python test/bench_control_rate.py [--rates 50 200 500 1000] [--seconds 10]
                                                [--executor single|events|both]
                                                [--inputs-rate HZ]

``--inputs-rate`` keeps odometry and reference at that rate whatever the control rate (a
base whose odometry comes at 50 or 100 Hz), so that only the controller runs fast.
``--trigger odometry`` answers every odometry message instead (the missed share is then
the odometry messages not answered).

Prints per rate and executor: commands received per second, the share of control periods
the controller missed (from its warnings), and the machine's load.
"""

import argparse
import os
from pathlib import Path
import re
import sys
import tempfile
import time

from process_harness import Processes

CONTROLLER = ('import sys; from diff_drive_tracking.nodes.controller import Controller; '
              'from diff_drive_tracking.nodes.node_main import run; '
              'raise SystemExit(run("controller", Controller, sys.argv, events={events}))')
SETTLE = 6.0   # [s] start-up before counting (the nodes take about 4 s here)


def one_rate(rate: float, seconds: float, events: bool, log_dir: Path,
             inputs_rate: float = 0.0, trigger: str = 'timer',
             reference: str = 'stream') -> tuple:
    """Run the three nodes; return commands/s, share missed, load, odometry/s heard."""
    import rclpy
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node

    rclpy.init()
    listener = Node('rate_listener')
    stamps, odometry = [], []
    listener.create_subscription(Twist, 'cmd_vel', lambda msg: stamps.append(time.monotonic()),
                                 100)
    listener.create_subscription(Odometry, 'odom',
                                 lambda msg: odometry.append(time.monotonic()), 100)
    executor = EventsExecutor()
    executor.add_node(listener)
    inputs = inputs_rate or rate
    processes = Processes(log_dir)
    processes.start('simulator', '-p', f'physics_rate:={inputs}', '-p', f'odom_rate:={inputs}')
    processes.start('trajectory_publisher', '-p', f'publish_rate:={inputs}',
                    '-p', f'duration:={seconds + 2 * SETTLE}')
    controller = processes.start_command('controller', [
        sys.executable, '-c', CONTROLLER.format(events=events), '--ros-args',
        '-p', f'control_rate:={rate}', '-p', f'trigger:={trigger}',
        '-p', f'reference_source:={reference}'])
    try:
        begin = time.monotonic() + SETTLE
        while time.monotonic() < begin + seconds:
            executor.spin_once(timeout_sec=0.05)
        counted = [t for t in stamps if begin <= t < begin + seconds]
        heard = [t for t in odometry if begin <= t < begin + seconds]
        load = os.getloadavg()[0]
    finally:
        processes.stop_all()
        listener.destroy_node()
        rclpy.shutdown()
    total = re.search(r'missed (\d+) of (\d+) control periods in all',
                      Processes.log(controller))
    missed = int(total.group(1)) / int(total.group(2)) if total else 0.0
    return len(counted) / seconds, missed, load, len(heard) / seconds


def main(argv=None) -> int:
    """Run the benchmark; print one line per rate and executor."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--rates', type=float, nargs='+', default=[50.0, 200.0, 500.0, 1000.0])
    parser.add_argument('--seconds', type=float, default=10.0)
    parser.add_argument('--executor', choices=('single', 'events', 'both'), default='both')
    parser.add_argument('--inputs-rate', type=float, default=0.0,
                        help='odometry and reference rate [Hz] (default: the control rate)')
    parser.add_argument('--trigger', choices=('timer', 'odometry'), default='timer',
                        help='odometry: one cycle per odometry message (then the commands '
                        'per second are the answered share of the odometry)')
    parser.add_argument('--reference-source', choices=('stream', 'path'), default='stream',
                        help="path: the controller follows the publisher's stamped Path "
                        'and needs no reference stream')
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(60 + os.getpid() % 40))
    os.environ.setdefault('ROS_LOG_DIR', '/tmp/ddt_bench_logs')
    kinds = {'single': [False], 'events': [True], 'both': [False, True]}[args.executor]
    with tempfile.TemporaryDirectory() as directory:
        for rate in args.rates:
            for events in kinds:
                received, missed, load, heard = one_rate(
                    rate, args.seconds, events, Path(directory), args.inputs_rate,
                    args.trigger, args.reference_source)
                name = 'EventsExecutor' if events else 'SingleThreadedExecutor'
                share = received / heard if args.trigger == 'odometry' and heard else \
                    received / rate
                print(f'{rate:6g} Hz  {name:<23} commands {received:7.1f}/s '
                      f'({100.0 * share:5.1f} % of '
                      f'{"the odometry" if args.trigger == "odometry" else "the periods"}), '
                      f'odometry {heard:7.1f}/s, missed periods {100.0 * missed:5.1f} %  '
                      f'(load {load:.1f})', flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
