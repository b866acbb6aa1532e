"""
What one control cycle costs: odometry in, command out, against a bare relay node.

In one process, on one EventsExecutor, a driver node publishes the reference halves and
then the odometry of one instant and spins until the command answering it arrives. The
node under test is the controller (odometry trigger, sim time, the paper's law or the
real-base defaults), or, as the floor measured in the same run, a relay node that
subscribes to nav_msgs/Odometry and publishes a geometry_msgs/TwistStamped for each. Each
figure is the process CPU time per cycle (driver, node under test, executor and DDS
threads: less noisy than the wall time on a shared machine, which is printed too), after a
tenth of the cycles to warm up; min, median and max over the repeats. The difference of
the medians is what the controller adds: its subscriptions (clock, odometry, reference),
supervision, the law, the command and the tracking_error message. First, the core's part
alone: Tracker.step on the paper law (paper_circle) and on the real-base defaults
(slipping_base), without ROS.

    .venv/bin/python test/bench_cycle.py [--cycles 3000] [--repeats 3]
"""

import argparse
import os
import statistics
import time

from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.core.model import Pose2D, Twist2D
from diff_drive_tracking.core.trajectories import Circle
from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
from nav_msgs.msg import Odometry, Path
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

CIRCLE = Circle(radius=1.0, period=20.0)
PERIOD = 0.02
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


class Relay(Node):
    """The floor: one TwistStamped out for each Odometry in, nothing computed."""

    def __init__(self, **kwargs):
        super().__init__('relay', **kwargs)
        self._pub = self.create_publisher(TwistStamped, 'cmd_vel', 10)
        self.create_subscription(Odometry, 'odom', self._on_odometry, 10)

    def _on_odometry(self, msg):
        out = TwistStamped()
        out.header.stamp = msg.header.stamp
        out.twist.linear.x = msg.twist.twist.linear.x
        self._pub.publish(out)


class Driver(Node):
    """Publishes clock, reference and odometry; counts the commands."""

    def __init__(self, **kwargs):
        super().__init__('driver', **kwargs)
        self.clock = self.create_publisher(Clock, '/clock', 10)
        self.odom = self.create_publisher(Odometry, 'odom', 10)
        self.ref_odom = self.create_publisher(Odometry, 'reference/odom', 10)
        self.ref_accel = self.create_publisher(AccelStamped, 'reference/accel', 10)
        self.path = self.create_publisher(Path, 'reference/path', LATCHED)
        self.received = 0
        self.create_subscription(TwistStamped, 'cmd_vel', self._on_command, 10)

    def _on_command(self, msg):
        self.received += 1

    def publish_path(self, end):
        path = Path()
        for t in (0.0, end):
            pose = PoseStamped()
            conv.fill_stamp(pose.header.stamp, conv.seconds_to_nanoseconds(t))
            path.poses.append(pose)
        self.path.publish(path)

    def publish_step(self, t):
        stamp = conv.seconds_to_nanoseconds(t)
        clock = Clock()
        conv.fill_clock(clock, stamp)
        self.clock.publish(clock)
        ref = CIRCLE.sample(t)
        odom, accel = Odometry(), AccelStamped()
        conv.fill_reference(odom, accel, ref, stamp_ns=stamp, frame_id='odom',
                            child_frame_id='base_link')
        self.ref_odom.publish(odom)
        self.ref_accel.publish(accel)
        robot = Odometry()
        conv.fill_odometry(robot, stamp_ns=stamp, frame_id='odom', child_frame_id='base_link',
                           pose=Pose2D(float(ref.x) + 0.01, float(ref.y), float(ref.heading)),
                           twist=Twist2D(float(ref.speed), 0.0))
        self.odom.publish(robot)


def measure(context, make_node, cycles):
    """Return the seconds per cycle, from publishing the odometry to its command's arrival."""
    driver = Driver(context=context)
    node = make_node(context)
    executor = EventsExecutor(context=context)
    executor.add_node(driver)
    executor.add_node(node)
    driver.publish_path(PERIOD * (cycles + 100))
    deadline = time.monotonic() + 10.0
    while driver.odom.get_subscription_count() < 1 and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.01)
    for _ in range(50):
        executor.spin_once(timeout_sec=0.01)
    warm_up = cycles // 10
    for k in range(1, cycles + 1):
        if k == warm_up:
            cpu, wall = time.process_time(), time.perf_counter()
        expected = driver.received + 1
        driver.publish_step(k * PERIOD)
        while driver.received < expected:
            executor.spin_once(timeout_sec=1.0)
    counted = cycles - warm_up + 1
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    executor.shutdown()
    node.destroy_node()
    driver.destroy_node()
    return cpu / counted, wall / counted


def controller(extra):
    def make(context):
        from diff_drive_tracking.nodes.controller import Controller
        return Controller(context=context, parameter_overrides=[
            Parameter('use_sim_time', value=True), Parameter('trigger', value='odometry'),
            Parameter('cmd_vel_stamped', value=True)] + extra)
    return make


PAPER = [Parameter('speed_source', value='odometry'),
         Parameter('latency_compensation', value=False), Parameter('integral_time', value=0.0),
         Parameter('saturation', value='independent')]


def core_cycle(scenario: str, cycles: int = 750) -> float:
    """Return the seconds of one Tracker.step (supervision and law, no ROS) on a scenario."""
    from diff_drive_tracking.boundary.scenario_file import load_scenario
    from diff_drive_tracking.core.laws import MeasuredState
    from diff_drive_tracking.core.tracker import Odometry as Measured, Tracker
    loaded = load_scenario(scenario)
    refs = [loaded.trajectory.sample(k * PERIOD) for k in range(cycles + 1)]
    odometry = [Measured(r.t, MeasuredState(Pose2D(float(r.x) + 0.01, float(r.y),
                                                   float(r.heading)), float(r.speed)), 0.1)
                for r in refs]
    tracker = Tracker(loaded.controller, PERIOD, 0.5)
    start = time.perf_counter()
    for k in range(1, cycles + 1):
        tracker.step(refs[k].t, odometry[k], refs[max(0, k - 50):k + 1], None)
    return (time.perf_counter() - start) / cycles


def main(argv=None) -> int:
    """Print the median cycle of the relay, of the controller, and what the controller adds."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--cycles', type=int, default=3000)
    parser.add_argument('--repeats', type=int, default=3)
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(60 + os.getpid() % 40))
    for scenario in ('paper_circle', 'slipping_base'):
        values = [core_cycle(scenario) for _ in range(args.repeats)]
        print(f'Tracker.step alone, {scenario:<14} {statistics.median(values) * 1e6:6.1f} us '
              f'(min {min(values) * 1e6:.1f}, max {max(values) * 1e6:.1f})', flush=True)
    context = rclpy.Context()
    rclpy.init(context=context, args=['--ros-args', '--log-level', 'error'])
    try:
        rows = {'relay (floor)': lambda c: Relay(context=c),
                'controller, paper law': controller(PAPER),
                'controller, real-base defaults': controller([])}
        results = {name: [] for name in rows}
        for _ in range(args.repeats):
            for name, make in rows.items():
                results[name].append(measure(context, make, args.cycles))
        floor = statistics.median(cpu for cpu, _ in results['relay (floor)'])
        for name, values in results.items():
            cpus = [cpu for cpu, _ in values]
            low, mid, high = min(cpus), statistics.median(cpus), max(cpus)
            wall = statistics.median(w for _, w in values)
            added = '' if name.startswith('relay') else \
                f'; adds {(mid - floor) * 1e6:5.1f} us'
            print(f'{name:<31} CPU {mid * 1e6:6.1f} us per cycle (min {low * 1e6:.1f}, max '
                  f'{high * 1e6:.1f}), wall {wall * 1e6:6.1f} us{added}; load '
                  f'{os.getloadavg()[0]:.1f}', flush=True)
    finally:
        rclpy.try_shutdown(context=context)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
