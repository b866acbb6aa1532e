"""A test node that drives /clock and plays the inputs of the node under test."""

import time

from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.core.model import Pose2D, Twist2D
from geometry_msgs.msg import AccelStamped, PoseStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry, Path
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray

WAIT = 10.0   # [s] wall-clock bound on waiting for a message (a bound, not a measurement)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def heard_by(node, publisher, node_name):
    """
    Return whether a node called ``node_name`` subscribes to ``publisher``'s topic, matched.

    A count of matched subscribers alone may be met by another node on the topic (one of the
    test's own, another graph on the domain) before the awaited one is there: the count
    must reach every subscription the publisher can match, the awaited one among them.
    """
    offered = publisher.qos_profile
    matchable = [info for info in node.get_subscriptions_info_by_topic(publisher.topic_name)
                 if not (offered.reliability == ReliabilityPolicy.BEST_EFFORT and
                         info.qos_profile.reliability == ReliabilityPolicy.RELIABLE)
                 and not (offered.durability == DurabilityPolicy.VOLATILE and
                          info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL)]
    return (any(info.node_name == node_name for info in matchable) and
            publisher.get_subscription_count() >= len(matchable))


class Harness(Node):
    """Publishes clock, odometry and reference; records commands and errors."""

    def __init__(self, context, *, stamped_commands=False):
        super().__init__('harness', context=context)
        self.clock_pub = self.create_publisher(Clock, '/clock', 10)
        self.odom_pub = self.create_publisher(Odometry, 'odom', 10)
        self.ref_odom_pub = self.create_publisher(Odometry, 'reference/odom', 10)
        self.ref_accel_pub = self.create_publisher(AccelStamped, 'reference/accel', 10)
        self.path_pub = self.create_publisher(Path, 'reference/path', LATCHED)
        self.cmd_pub = self.create_publisher(Twist, 'cmd_vel', 10)
        self.commands, self.errors, self.odometry, self.truth = [], [], [], []
        cmd_type = TwistStamped if stamped_commands else Twist
        self.subscriptions_by_topic = {
            'cmd_vel': self.create_subscription(cmd_type, 'cmd_vel', self.commands.append, 100),
            'tracking_error': self.create_subscription(Float64MultiArray, 'tracking_error',
                                                       self.errors.append, 100),
            'odom': self.create_subscription(Odometry, 'odom', self.odometry.append, 100),
            'ground_truth': self.create_subscription(Odometry, 'ground_truth',
                                                     self.truth.append, 100),
        }
        self.spinner = SingleThreadedExecutor(context=context)
        self.spinner.add_node(self)

    def add(self, node):
        self.spinner.add_node(node)
        return node

    def spin_until(self, condition, what='condition'):
        start = time.monotonic()
        while not condition():
            if time.monotonic() - start > WAIT:
                raise AssertionError(f'timed out waiting for {what}')
            self.spinner.spin_once(timeout_sec=0.01)

    def spin_for(self, count=20):
        for _ in range(count):
            self.spinner.spin_once(timeout_sec=0.005)

    def set_clock(self, seconds):
        msg = Clock()
        conv.fill_clock(msg, conv.seconds_to_nanoseconds(seconds))
        self.clock_pub.publish(msg)

    def tick(self, seconds, node_clock):
        """Publish /clock and spin until the node under test sees that time."""
        target = conv.seconds_to_nanoseconds(seconds)
        self.set_clock(seconds)
        self.spin_until(lambda: node_clock.now().nanoseconds >= target, f'clock {seconds}')
        self.spin_for(5)

    def publish_odometry(self, t, pose, v, omega=0.0, frame_id='odom'):
        msg = Odometry()
        conv.fill_odometry(msg, stamp_ns=conv.seconds_to_nanoseconds(t), frame_id=frame_id,
                           child_frame_id='base_link', pose=Pose2D(*pose),
                           twist=Twist2D(v, omega))
        self.odom_pub.publish(msg)
        return msg

    def publish_reference(self, trajectory, t, t0=0.0):
        odom, accel = Odometry(), AccelStamped()
        sample = trajectory.sample(t - t0)
        conv.fill_reference(odom, accel, sample, stamp_ns=conv.seconds_to_nanoseconds(t),
                            frame_id='odom', child_frame_id='base_link')
        self.ref_odom_pub.publish(odom)
        self.ref_accel_pub.publish(accel)
        return sample

    def publish_path(self, start, end, frame_id=''):
        """Publish a Path that only marks the reference's first and last stamp (or none)."""
        path = Path()
        path.header.frame_id = frame_id
        for t in (start, end) if start is not None else ():
            pose = PoseStamped()
            conv.fill_stamp(pose.header.stamp, conv.seconds_to_nanoseconds(t))
            path.poses.append(pose)
        self.path_pub.publish(path)

    def announce(self, controller, start=0.0, end=1e5, frame_id=''):
        """Publish the reference's Path (a stream is not tracked without it); wait for it."""
        self.wait_matched(self.path_pub)
        self.publish_path(start, end, frame_id)
        self.spin_until(lambda: controller.span == (start, end), 'the Path')

    def wait_matched(self, publisher, node_name='controller'):
        """Wait until the node under test subscribes to ``publisher``'s topic, matched."""
        self.spin_until(lambda: heard_by(self, publisher, node_name),
                        f'{node_name} on {publisher.topic_name}')

    def wait_publishers(self, *topics):
        for topic in topics:
            subscription = self.subscriptions_by_topic[topic]
            self.spin_until(lambda: subscription.get_publisher_count() >= 1,
                            f'a publisher on {topic}')
