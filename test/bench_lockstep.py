"""
How fast a lockstep run goes through the nodes, against a bare ping-pong in the same run.

The run: ``paper_circle`` at ``--rate`` Hz (100: 3001 steps for its 30 s; the physics at
four times that), the trajectory publisher, controller, simulator, a listener and, with
``--record``, the recorder, all in this process on one EventsExecutor
(:func:`~diff_drive_tracking.studies.experiment.run_in_process`). The floor: two bare
nodes on one EventsExecutor in this process, one publishing a nav_msgs/Odometry and the
other answering with a geometry_msgs/TwistStamped, as many round trips as the run has
steps. Prints steps per second (min, median, max over ``--repeats``), the ratio to the
floor, and the load average.

    .venv/bin/python test/bench_lockstep.py [--rate 100] [--record] [--repeats 3]
"""

import argparse
import os
from pathlib import Path
import statistics
import tempfile
import time

from diff_drive_tracking.boundary.scenario_file import write_variant
from diff_drive_tracking.studies.experiment import run_in_process
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
import yaml


def ping_pong(steps: int) -> float:
    """Return round trips per second of two bare nodes on one EventsExecutor."""
    context = rclpy.Context()
    rclpy.init(context=context)
    ping, pong = Node('ping', context=context), Node('pong', context=context)
    answers = []
    ping_pub = ping.create_publisher(Odometry, 'ping', 10)
    pong_pub = pong.create_publisher(TwistStamped, 'pong', 10)
    pong.create_subscription(Odometry, 'ping', lambda msg: pong_pub.publish(TwistStamped()),
                             10)
    ping.create_subscription(TwistStamped, 'pong', answers.append, 10)
    executor = EventsExecutor(context=context)
    executor.add_node(ping)
    executor.add_node(pong)
    while ping_pub.get_subscription_count() < 1 or pong_pub.get_subscription_count() < 1:
        executor.spin_once(timeout_sec=0.01)
    start = time.perf_counter()
    for k in range(steps):
        ping_pub.publish(Odometry())
        while len(answers) <= k:
            executor.spin_once(timeout_sec=1.0)
    rate = steps / (time.perf_counter() - start)
    executor.shutdown()
    ping.destroy_node()
    pong.destroy_node()
    rclpy.try_shutdown(context=context)
    return rate


def main(argv=None) -> int:
    """Run the lockstep run and the floor ``--repeats`` times; print both and the ratio."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--rate', type=float, default=100.0, help='control rate [Hz]')
    parser.add_argument('--record', action='store_true', help='record the run to a bag')
    parser.add_argument('--repeats', type=int, default=3)
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(60 + os.getpid() % 40))
    runs, floors = [], []
    with tempfile.TemporaryDirectory() as directory:
        path = write_variant('paper_circle', directory, file_name='lockstep.yaml')
        data = yaml.safe_load(path.read_text())
        data.update(control_rate=args.rate, physics_rate=4 * args.rate)
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        steps = int(round(data['duration'] * args.rate)) + 1
        for k in range(args.repeats):
            bag = Path(directory) / f'run{k}' if args.record else None
            run = run_in_process(path, log_level='error', bag_path=bag)
            runs.append(run.steps / run.wall_time)
            floors.append(ping_pong(steps))
    run, floor = statistics.median(runs), statistics.median(floors)
    print(f'lockstep paper_circle at {args.rate:g} Hz ({steps} steps'
          f'{", recorded" if args.record else ""}): {run:.0f} steps/s (min {min(runs):.0f}, '
          f'max {max(runs):.0f}), {steps / run:.2f} s, {data["duration"] * run / steps:.1f}x '
          'real time')
    print(f'floor, bare ping-pong on the EventsExecutor: {floor:.0f} round trips/s (min '
          f'{min(floors):.0f}, max {max(floors):.0f}); ratio {run / floor:.2f}; load '
          f'{os.getloadavg()[0]:.1f}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
