"""
Real time, separate processes: the controller alone follows Paths a planner publishes.

Starts the simulator (real time, 50 Hz odometry, 50 ms wheel lag, 1 mm / 2 mrad pose noise,
TurtleBot3 geometry) and the controller with ``reference_source: path`` and otherwise its
defaults, each in its own process. This process is the planner: it publishes, volatile,

1. a time-stamped three-point turn (forward arc, reverse arc, forward), and measures the
   RMSE of eq. (17) of the ground truth against the plan at the plan's stamps;
2. a rounded L with all stamps zero (the controller times it), and measures the largest
   distance of the ground truth from the path, the average speed from the first motion
   to rest, and where the robot stops.

    .venv/bin/python test/bench_follow_path.py
"""

import math
import os
import time

# run as a script, test/ is on the path: the benchmarks share one way to start processes
from bench_real_base import controller_hears_odometry, start
from diff_drive_tracking.studies.bench import stop_processes

BASE = ['-p', 'actuator_time_constant:=0.05', '-p', 'position_noise_std:=0.001',
        '-p', 'heading_noise_std:=0.002', '-p', 'physics_rate:=200.0', '-p', 'odom_rate:=50.0',
        '-p', 'wheel_radius:=0.033', '-p', 'track_width:=0.160', '-p', 'max_wheel_speed:=6.67',
        '-p', 'initial_x:=0.0', '-p', 'initial_y:=0.0', '-p', 'initial_theta:=0.0',
        '-p', 'initial_speed:=0.0', '-p', 'cmd_timeout:=0.5']
TURN = [(0.0, 0.0, 0.0), (0.5, 0.1, 0.4), (0.8, 0.45, 1.3), (0.85, 0.1, 2.3),
        (0.5, 0.2, 2.8), (0.0, 0.3, 3.1)]
ROUNDED_L = [(0.0, 0.0), (1.2, 0.0), (1.45, 0.07), (1.57, 0.2), (1.6, 0.45), (1.6, 1.5)]


def path_message(points, stamps, frame='odom'):
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path

    from diff_drive_tracking.boundary import conversions as conv
    msg = Path()
    msg.header.frame_id = frame
    for (x, y, yaw), t in zip(points, stamps):
        pose = PoseStamped()
        pose.header.frame_id = frame
        conv.fill_stamp(pose.header.stamp, conv.seconds_to_nanoseconds(t) if t else 0)
        pose.pose.position.x, pose.pose.position.y = float(x), float(y)
        if yaw is not None:
            conv.fill_quaternion(pose.pose.orientation, yaw)
        else:
            pose.pose.orientation.w = 0.0
        msg.poses.append(pose)
    return msg


def distance_to_polyline(x, y, points):
    best = math.inf
    for (ax, ay), (bx, by) in zip(points, points[1:]):
        dx, dy = bx - ax, by - ay
        u = max(0.0, min(1.0, ((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy)))
        best = min(best, math.hypot(x - ax - u * dx, y - ay - u * dy))
    return best


def main() -> int:
    """Run both manoeuvres once; print the figures."""
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(20 + os.getpid() % 40))
    os.environ.setdefault('ROS_LOG_DIR', '/tmp/ddt_bench_logs')
    import numpy as np
    import rclpy
    from nav_msgs.msg import Odometry, Path
    from rclpy.executors import SingleThreadedExecutor

    from diff_drive_tracking.boundary import conversions as conv
    from diff_drive_tracking.core.trajectories import timed_reference, TimedPoint

    rclpy.init()
    node = rclpy.create_node('planner')
    truth = []
    node.create_subscription(Odometry, 'ground_truth',
                             lambda m: truth.append((conv.header_stamp_nanoseconds(m) / 1e9,
                                                     conv.pose_from_odometry(m))), 1000)
    plan_pub = node.create_publisher(Path, 'plan', 10)
    heard = controller_hears_odometry(node)
    executor = SingleThreadedExecutor()
    executor.add_node(node)

    def spin(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.02)

    processes = [start('simulator', None, BASE), start('controller', None, [
        '-p', 'reference_source:=path', '-p', 'wheel_radius:=0.033', '-p', 'track_width:=0.160',
        '-p', 'max_wheel_speed:=6.67'])]
    try:
        waited = time.monotonic()
        while plan_pub.get_subscription_count() < 1 or not truth or not heard():
            if time.monotonic() - waited > 30.0:
                print('the controller did not hear the simulator within 30 s', flush=True)
                return 1
            spin(0.1)
        # 1. the stamped three-point turn, starting 1 s from now
        now = node.get_clock().now().nanoseconds / 1e9
        reference = timed_reference([TimedPoint(None, *p) for p in TURN], max_speed=0.2,
                                    max_acceleration=0.4, max_lateral_acceleration=0.3,
                                    max_angular_speed=1.5, start_time=now + 1.0)
        stamps = np.arange(reference.start, reference.end + 1e-9, 0.1)
        s = reference.sample(stamps)
        points = list(zip(s.x, s.y, s.heading))
        plan_pub.publish(path_message(points, stamps))
        truth.clear()
        spin(reference.end - now + 3.0)
        inside = [(t, p) for t, p in truth if reference.start <= t <= reference.end]
        ref = reference.sample(np.array([t for t, _ in inside]))
        ex = np.array([p.x for _, p in inside]) - ref.x
        ey = np.array([p.y for _, p in inside]) - ref.y
        print(f'three-point turn, stamped ({reference.duration:.1f} s, {len(inside)} samples): '
              f'RMSE x {np.sqrt(np.mean(ex ** 2)) * 1e3:.1f} mm, '
              f'y {np.sqrt(np.mean(ey ** 2)) * 1e3:.1f} mm, '
              f'max {np.max(np.hypot(ex, ey)) * 1e3:.1f} mm', flush=True)
        # 2. a rounded L from where the robot stands, all stamps zero
        x0, y0 = truth[-1][1].x, truth[-1][1].y
        theta0 = truth[-1][1].theta
        c, s_ = math.cos(theta0), math.sin(theta0)
        l_points = [(x0 + c * px - s_ * py, y0 + s_ * px + c * py) for px, py in ROUNDED_L]
        plan_pub.publish(path_message([(x, y, None) for x, y in l_points],
                                      [0.0] * len(l_points)))
        truth.clear()
        spin(25.0)
        moving = [i for i in range(1, len(truth))
                  if math.hypot(truth[i][1].x - truth[i - 1][1].x,
                                truth[i][1].y - truth[i - 1][1].y) > 1e-4]
        first, last = moving[0], moving[-1]
        travelled = sum(math.hypot(truth[i][1].x - truth[i - 1][1].x,
                                   truth[i][1].y - truth[i - 1][1].y)
                        for i in range(first, last + 1))
        duration = truth[last][0] - truth[first - 1][0]
        cross = max(distance_to_polyline(p.x, p.y, l_points) for _, p in truth)
        end = truth[-1][1]
        print(f'rounded L, untimed: max cross-track {cross * 1e3:.1f} mm, average speed '
              f'{travelled / duration:.3f} m/s over {duration:.1f} s, at rest '
              f'{math.hypot(end.x - l_points[-1][0], end.y - l_points[-1][1]) * 1e3:.1f} mm '
              f'from the end (load {os.getloadavg()[0]:.1f})')
    finally:
        stop_processes(processes)
        node.destroy_node()
        rclpy.shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
