"""
Benchmark: how many messages per second the recorder process keeps, without loss.

Starts the ``recorder`` console script, publishes nav_msgs/Odometry from this process at a
series of rates for a few seconds each (one bag per rate), stops the recorder with SIGINT
and counts what the bag holds, and how many of the messages lost the recorder says the
middleware reported (its ``lost_messages``; the rest were lost in its own queue). Prints
one row per rate; asserts nothing.

    .venv/bin/python test/bench_recorder.py [--seconds 3] [--rates 1000 2000 5000 ...]
        [--single-threaded] [--queue-depth N]

``--single-threaded`` runs the same recorder node on rclpy's SingleThreadedExecutor instead
of the EventsExecutor its console script uses, for comparison.
"""

import argparse
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time
from typing import Optional

from diff_drive_tracking.bags import bag
from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.core.model import Pose2D, Twist2D
from nav_msgs.msg import Odometry
import rclpy
from rclpy.node import Node

BIN = Path(sys.executable).parent
# the recorder's main, but on the SingleThreadedExecutor
SINGLE_THREADED = ('import sys; from diff_drive_tracking.nodes.node_main import run; '
                   'from diff_drive_tracking.nodes.recorder import Recorder; '
                   "sys.exit(run('recorder', Recorder, sys.argv, events=False))")


def measure(node: Node, directory: Path, rate: float, seconds: float,
            single_threaded: bool, queue_depth: Optional[int]) -> tuple:
    """Record ``rate`` odometry messages per second for ``seconds``; return the counts."""
    output = directory / f'rate_{int(rate)}'
    command = ([sys.executable, '-c', SINGLE_THREADED] if single_threaded
               else [str(BIN / 'recorder')])
    recorder = subprocess.Popen([*command, '--ros-args', '-p', f'output:={output}',
                                 '-p', 'topics:=[bench_odom]',
                                 *(['-p', f'queue_depth:={queue_depth}'] if queue_depth else [])],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    publisher = node.create_publisher(Odometry, 'bench_odom', 10)
    deadline = time.monotonic() + 30.0
    while publisher.get_subscription_count() < 1:
        if time.monotonic() > deadline:
            raise RuntimeError('the recorder never subscribed')
        time.sleep(0.05)
    msg = Odometry()
    count = int(rate * seconds)
    start = next_time = time.perf_counter()
    for k in range(count):
        conv.fill_odometry(msg, stamp_ns=k, frame_id='odom', child_frame_id='base_link',
                           pose=Pose2D(float(k), 0.0, 0.0), twist=Twist2D(0.0, 0.0))
        publisher.publish(msg)
        next_time += 1.0 / rate
        delay = next_time - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
    achieved = count / (time.perf_counter() - start)
    time.sleep(1.0)
    recorder.send_signal(signal.SIGINT)
    recorder.wait(timeout=30)
    node.destroy_publisher(publisher)
    info = bag.bag_info(output)
    recorded = info.topics.get('/bench_odom')
    # 'N on /bench_odom', the recorder's custom data when the middleware reported losses
    reported = int(info.custom_data.get('lost_messages', '0').split()[0])
    return count, achieved, recorded.count if recorded else 0, reported


def main() -> int:
    """Run the benchmark and print its table."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--seconds', type=float, default=3.0, help='per rate [s]')
    parser.add_argument('--rates', type=float, nargs='+', default=[1000, 2000, 5000, 10000, 20000],
                        help='publishing rates [messages/s]')
    parser.add_argument('--single-threaded', action='store_true',
                        help='run the recorder on the SingleThreadedExecutor')
    parser.add_argument('--queue-depth', type=int,
                        help="the recorder's queue_depth (default: the recorder's default)")
    args = parser.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    rclpy.init()
    node = Node('bench_publisher')
    print(f'{"asked [msg/s]":>14}{"achieved":>10}{"published":>11}{"recorded":>10}{"lost":>7}'
          f'{"reported":>10}')
    with tempfile.TemporaryDirectory() as directory:
        for rate in args.rates:
            count, achieved, recorded, reported = measure(
                node, Path(directory), rate, args.seconds, args.single_threaded,
                args.queue_depth)
            print(f'{rate:>14.0f}{achieved:>10.0f}{count:>11}{recorded:>10}'
                  f'{count - recorded:>7}{reported:>10}')
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
