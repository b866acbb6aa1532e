"""
How fast bags are analysed, and whether the cost grows linearly with the bag.

Writes two bags shaped like an experiment's (50 Hz: /clock, reference/odom, reference/accel,
odom, ground_truth, cmd_vel as TwistStamped, tracking_error: 7 messages per step), one of
``--short`` seconds (30: 10.5 k messages) and one of ``--long`` (600: 210 k), then times
:func:`~diff_drive_tracking.bags.analysis.analyze_bag` on each (best of ``--repeats``) and,
as the floor measured in the same run, the ``mcap`` reader iterating the same file's
messages without decoding them.

    .venv/bin/python test/bench_analysis.py [--short 30] [--long 600] [--repeats 3]
"""

import argparse
import os
from pathlib import Path
import tempfile
import time

from diff_drive_tracking.bags import bag
from diff_drive_tracking.bags.analysis import analyze_bag
from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.core.model import Pose2D, Twist2D
from diff_drive_tracking.core.trajectories import Circle
from geometry_msgs.msg import AccelStamped, TwistStamped
from mcap.reader import make_reader
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

RATE = 50.0   # [Hz]
TOPICS = {'/clock': 'rosgraph_msgs/msg/Clock', '/reference/odom': 'nav_msgs/msg/Odometry',
          '/reference/accel': 'geometry_msgs/msg/AccelStamped',
          '/odom': 'nav_msgs/msg/Odometry', '/ground_truth': 'nav_msgs/msg/Odometry',
          '/cmd_vel': 'geometry_msgs/msg/TwistStamped',
          '/tracking_error': 'std_msgs/msg/Float64MultiArray'}


def write_run(path: Path, seconds: float) -> int:
    """Write a run of ``seconds`` at 50 Hz (the robot 1 cm off a circle); return messages."""
    circle = Circle(radius=1.0, period=20.0)
    with bag.BagWriter(path) as writer:
        for topic, msgtype in TOPICS.items():
            writer.add_topic(topic, msgtype)
        for k in range(int(seconds * RATE) + 1):
            stamp = int(round(k * conv.NANOSECONDS / RATE))
            ref = circle.sample(k / RATE)
            clock, odom, accel = Clock(), Odometry(), AccelStamped()
            conv.fill_clock(clock, stamp)
            conv.fill_reference(odom, accel, ref, stamp_ns=stamp, frame_id='odom',
                                child_frame_id='base_link')
            robot = Odometry()
            conv.fill_odometry(robot, stamp_ns=stamp, frame_id='odom',
                               child_frame_id='base_link',
                               pose=Pose2D(ref.x + 0.01, ref.y, float(ref.heading)),
                               twist=Twist2D(float(ref.speed), float(ref.angular_rate)))
            command = TwistStamped()
            conv.fill_command(command, Twist2D(float(ref.speed), float(ref.angular_rate)),
                              stamp_ns=stamp)
            error = Float64MultiArray()
            conv.fill_tracking_error(error, MultiArrayDimension(), {
                'stamp': stamp / conv.NANOSECONDS, 'error_x': 0.01, 'error_y': 0.0,
                'error_heading': 0.0, 'error_along': 0.0, 'error_cross': 0.01,
                'rmse_x': 0.01, 'rmse_y': 0.0, 'samples': k + 1})
            for topic, msg in (('/clock', clock), ('/reference/odom', odom),
                               ('/reference/accel', accel), ('/odom', robot),
                               ('/ground_truth', robot), ('/cmd_vel', command),
                               ('/tracking_error', error)):
                writer.write(topic, stamp, serialize_message(msg))
        return sum(writer.counts.values())


def best(repeats: int, work) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return min(times)


def mcap_floor(path: Path) -> None:
    with next(path.glob('*.mcap')).open('rb') as stream:
        for _ in make_reader(stream).iter_messages():
            pass


def main(argv=None) -> int:
    """Write the two bags, time their analysis; print msg/s, the floor and the growth."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--short', type=float, default=30.0, help='short run [s]')
    parser.add_argument('--long', type=float, default=600.0, help='long run [s]')
    parser.add_argument('--repeats', type=int, default=3)
    args = parser.parse_args(argv)
    results = {}
    with tempfile.TemporaryDirectory() as directory:
        for name, seconds in (('short', args.short), ('long', args.long)):
            path = Path(directory) / name
            count = write_run(path, seconds)
            analysis = best(args.repeats, lambda: analyze_bag(path))
            floor = best(args.repeats, lambda: mcap_floor(path))
            results[name] = analysis
            print(f'{seconds:5g} s run, {count:7d} messages: analysis {analysis:6.2f} s '
                  f'({count / analysis / 1e3:6.1f} k msg/s); mcap reader alone '
                  f'{count / floor / 1e3:6.1f} k msg/s (ratio {floor / analysis:.2f}); '
                  f'load {os.getloadavg()[0]:.1f}', flush=True)
    growth = results['long'] / results['short']
    print(f'{args.long / args.short:g}x the run took {growth:.1f}x the time')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
