"""
Real time, separate processes: a planner that republishes and replans, as planners do.

Starts the simulator as the slipping base of ``bench_real_base.py`` (the ground 0.9x the
wheels' speed and 1.1x their yaw rate, 50 ms lag, 3 mm / 3 mrad pose noise, 50 Hz) and the
controller with ``reference_source: path`` and otherwise its defaults, each in its own
process (the controller's log in a file). This process is the planner, on a 3 m rounded L
of poses 5 cm apart, all stamps zero (the controller times it):

1. ``single``: the L once; the reference run;
2. ``replan``: every second (``--rate``) a fresh Path (new header stamp) from the pose of
   the L nearest the robot to the end, as Nav2's planner server does while navigating, and
   on for 20 s after the robot came to rest;
3. ``repeat``: the L once, then, after the robot came to rest, the same Path every second
   for 30 s;
4. ``timed``: the L timed (stamped poses), then after its end the same Path every second
   for 10 s.

Per case: the average speed from the first motion to rest, the largest distance of the
ground truth from the L, where the robot stops, how far it moves after it first came to
rest, the commands it is sent after that with |v| or |omega| above 1e-3, and the
controller's log lines about plans. Each case restarts both processes.

    .venv/bin/python test/bench_replan.py [--cases single replan repeat timed] [--rate HZ]
"""

import argparse
import math
import os
from pathlib import Path as FilePath
import subprocess
import sys
import tempfile
import time

from bench_follow_path import distance_to_polyline, path_message
from bench_real_base import BASE, controller_hears_odometry
from diff_drive_tracking.studies.bench import stop_processes

BIN = FilePath(sys.executable).parent
SPACING = 0.05       # [m] between the planner's poses
REST = 1e-4          # [m] a robot that moved less than this in a period is at rest
PLAN_WORDS = ('plan', 'goal', 'stopped')
START = ['-p', 'initial_x:=0.0', '-p', 'initial_y:=0.0', '-p', 'initial_theta:=0.0',
         '-p', 'initial_speed:=0.0']


def rounded_l():
    """Return the 3 m rounded L: 2 m along x, a quarter circle of 0.3 m, 0.7 m up."""
    points = [(x, 0.0) for x in [k * SPACING for k in range(int(1.7 / SPACING))]]
    for k in range(1, 10):
        a = -math.pi / 2 + k * (math.pi / 2) / 10
        points.append((1.7 + 0.3 * math.cos(a), 0.3 + 0.3 * math.sin(a)))
    points += [(2.0, 0.3 + k * SPACING) for k in range(int(0.7 / SPACING) + 1)]
    return points


def start(executable, extra, log):
    """Start a console script with its output in ``log``."""
    return subprocess.Popen([str(BIN / executable), '--ros-args', *extra],
                            stdout=log, stderr=subprocess.STDOUT)


def run_case(case: str, directory: FilePath, rate: float = 1.0) -> str:
    import numpy as np
    import rclpy
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry, Path
    from rclpy.executors import SingleThreadedExecutor

    from diff_drive_tracking.boundary import conversions as conv
    from diff_drive_tracking.core.trajectories import timed_reference, TimedPoint

    route = rounded_l()
    rclpy.init()
    node = rclpy.create_node('planner')
    truth, commands = [], []
    node.create_subscription(Odometry, 'ground_truth',
                             lambda m: truth.append((time.monotonic(),
                                                     conv.pose_from_odometry(m))), 1000)
    node.create_subscription(Twist, 'cmd_vel', lambda m: commands.append(
        (time.monotonic(), m.linear.x, m.angular.z)), 1000)
    plan_pub = node.create_publisher(Path, 'plan', 10)
    heard = controller_hears_odometry(node)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    log_path = directory / f'controller_{case}.log'
    with open(directory / f'simulator_{case}.log', 'w') as sim_log, \
            open(log_path, 'w') as controller_log:
        processes = [start('simulator', [*BASE, *START], sim_log),
                     start('controller', ['-p', 'reference_source:=path'], controller_log)]
        try:
            return measure(case, node, executor, plan_pub, heard, truth, commands, route,
                           log_path, np, conv, timed_reference, TimedPoint, rate)
        finally:
            stop_processes(processes)
            node.destroy_node()
            rclpy.shutdown()


def measure(case, node, executor, plan_pub, heard, truth, commands, route, log_path, np,
            conv, timed_reference, TimedPoint, rate) -> str:
    """Run one case with the processes up; return its line of figures."""
    def spin(seconds, every=None, action=None):
        end = time.monotonic() + seconds
        due = time.monotonic()
        while time.monotonic() < end:
            if every is not None and time.monotonic() >= due:
                action()
                due += every
            executor.spin_once(timeout_sec=0.02)

    def untimed(points):
        msg = path_message([(x, y, None) for x, y in points], [0.0] * len(points))
        conv.fill_stamp(msg.header.stamp, node.get_clock().now().nanoseconds)
        return msg

    def rested_at():
        """Return the index of the first sample at rest after the last motion, or None."""
        moving = [i for i in range(1, len(truth))
                  if math.hypot(truth[i][1].x - truth[i - 1][1].x,
                                truth[i][1].y - truth[i - 1][1].y) > REST]
        return moving[-1] + 1 if moving and moving[-1] + 1 < len(truth) else None

    waited = time.monotonic()
    while plan_pub.get_subscription_count() < 1 or not truth or not heard():
        if time.monotonic() - waited > 30.0:
            return f'{case}: the controller did not hear the simulator within 30 s'
        spin(0.1)
    truth.clear()
    commands.clear()
    first = untimed(route)
    if case == 'timed':
        now = node.get_clock().now().nanoseconds / 1e9
        reference = timed_reference([TimedPoint(None, x, y) for x, y in route],
                                    max_speed=0.2, max_acceleration=0.5,
                                    max_lateral_acceleration=0.5, max_angular_speed=1.5,
                                    start_time=now + 1.0)
        stamps = np.arange(reference.start, reference.end + 1e-9, 0.1)
        s = reference.sample(stamps)
        first = path_message(list(zip(s.x, s.y, s.heading)), stamps)
    plan_pub.publish(first)

    def replan():
        if not truth:
            return      # the first plan is out; the next replan comes from the robot's pose
        robot = truth[-1][1]
        nearest = min(range(len(route)), key=lambda i: math.hypot(route[i][0] - robot.x,
                                                                  route[i][1] - robot.y))
        plan_pub.publish(untimed(route[nearest:] if nearest < len(route) - 1
                                 else route[-2:]))

    if case == 'replan':
        spin(25.0, 1.0 / rate, replan)
    else:
        spin(25.0)
    rest = rested_at()
    if rest is None:
        return f'{case}: the robot did not come to rest within 25 s'
    rest_time, rest_pose = truth[rest][0], truth[rest][1]
    if case == 'replan':
        spin(20.0, 1.0 / rate, replan)
    elif case == 'repeat':
        spin(30.0, 1.0, lambda: plan_pub.publish(first))
    elif case == 'timed':
        spin(10.0, 1.0, lambda: plan_pub.publish(first))
    moving = [i for i in range(1, rest + 1)
              if math.hypot(truth[i][1].x - truth[i - 1][1].x,
                            truth[i][1].y - truth[i - 1][1].y) > REST]
    begin = moving[0]
    travelled = sum(math.hypot(truth[i][1].x - truth[i - 1][1].x,
                               truth[i][1].y - truth[i - 1][1].y) for i in range(begin, rest))
    duration = truth[rest][0] - truth[begin - 1][0]
    cross = max(distance_to_polyline(p.x, p.y, route) for _, p in truth)
    end = truth[-1][1]
    after = max(math.hypot(p.x - rest_pose.x, p.y - rest_pose.y) for _, p in truth[rest:])
    later = [c for c in commands if c[0] > rest_time + 0.5 and
             (abs(c[1]) > 1e-3 or abs(c[2]) > 1e-3)]
    lines = [line.split(']: ', 1)[-1] for line in log_path.read_text().splitlines()
             if any(word in line for word in PLAN_WORDS)]
    goal = route[-1]
    after_rest = (f'{len(later)} moving commands after rest, the last '
                  f'{later[-1][0] - rest_time:.1f} s after it' if later else
                  'no moving command after rest')
    return (f'{case}: average speed {travelled / duration:.3f} m/s over {duration:.1f} s, '
            f'max cross-track {cross * 1e3:.1f} mm, at rest '
            f'{math.hypot(end.x - goal[0], end.y - goal[1]) * 1e3:.1f} mm from the end, '
            f'{after * 1e3:.1f} mm moved after rest, {after_rest}, {len(lines)} plan log '
            f'lines: {lines} (load {os.getloadavg()[0]:.1f})')


def main(argv=None) -> int:
    """Run the cases; print one line of figures each."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--cases', nargs='+', default=['single', 'replan', 'repeat', 'timed'],
                        choices=['single', 'replan', 'repeat', 'timed'])
    parser.add_argument('--rate', type=float, default=1.0,
                        help='replans per second in the replan case [Hz] (default 1)')
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(20 + os.getpid() % 40))
    os.environ.setdefault('ROS_LOG_DIR', '/tmp/ddt_bench_logs')
    with tempfile.TemporaryDirectory() as directory:
        for case in args.cases:
            print(run_case(case, FilePath(directory), args.rate), flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
