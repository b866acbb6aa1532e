"""
One simulated base on the graph: its topics and what it publishes of a reading.

A part of :mod:`.simulator`: the node hosts one :class:`Base` per robot (one, or a fleet
in namespaces), and each reading of the core's :class:`~..core.robot.SimulatedRobot` goes
out through :meth:`Base.messages` (odometry, ground truth, joint states, localization).
"""

from typing import Dict, Optional

from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import JointState

from ..boundary import conversions as conv
from ..core.model import Twist2D
from ..core.parameters.simulator import Settings
from ..core.robot import PoseFix, SimulatedRobot, VARIANCE_FLOOR

# a listener that falls behind a fast lockstep run (a loaded machine) loses nothing
QUEUE = 100


class Base:
    """One simulated robot on the graph: its robot, its topics and its lockstep step."""

    def __init__(self, node: Node, namespace: str, settings: Settings, cmd_type):
        self.namespace = namespace
        self.settings = settings
        prefix = f'{namespace}/' if namespace else ''
        self.cmd_sub = node.create_subscription(
            cmd_type, prefix + 'cmd_vel', lambda msg: node._on_command(self, msg), 10)
        self.odom_pub = node.create_publisher(Odometry, prefix + 'odom', QUEUE)
        self.truth_pub = node.create_publisher(Odometry, prefix + 'ground_truth', QUEUE)
        self.joints_pub = node.create_publisher(JointState, prefix + 'joint_states', QUEUE)
        physics = settings.robot.physics
        self.joint_names = (physics.left_joint, physics.right_joint)
        self.fix_pub = (node.create_publisher(PoseWithCovarianceStamped,
                                              prefix + 'localization', 10)
                        if settings.robot.localization.enabled else None)
        # filled anew for every step (publish copies them out; a resend sends them again)
        self.odom_msg, self.truth_msg, self.joints_msg = Odometry(), Odometry(), JointState()
        self.steps = (int(round(settings.duration * settings.odom_rate))
                      if settings.duration > 0.0 else None)
        self.command_ns: Optional[int] = None   # real time: receive time of the last command
        self.timed_out = True
        self.robot: Optional[SimulatedRobot] = None
        self.sent: list = []                 # lockstep: this step's messages
        self.expected_ns: Optional[int] = None   # lockstep: stamp the answer must carry
        self.answer: Optional[Twist2D] = None    # lockstep: the command for this step

    def messages(self, reading, origin_ns: int, frames: Dict[str, str]):
        """
        Return (publisher, message) pairs for a reading this base delivers.

        :param origin_ns: the node clock at the robot's time 0 [ns]
        :param frames: ``frame_id`` and ``child_frame_id`` of the odometry (REP 105)
        """
        if isinstance(reading, PoseFix):
            fix = PoseWithCovarianceStamped()
            conv.fill_pose_with_covariance(
                fix, stamp_ns=origin_ns + conv.seconds_to_nanoseconds(reading.stamp),
                frame_id=frames['frame_id'], pose=reading.pose, variance=reading.variance)
            return [(self.fix_pub, fix)]
        odom, truth, joints = self.odom_msg, self.truth_msg, self.joints_msg
        sample_ns = origin_ns + conv.seconds_to_nanoseconds(reading.sample_time)
        offset_ns = conv.seconds_to_nanoseconds(reading.stamp - reading.sample_time)
        conv.fill_odometry(odom, stamp_ns=sample_ns + offset_ns, pose=reading.pose,
                           twist=reading.twist, pose_variance=reading.pose_variance,
                           twist_variance=reading.twist_variance, **frames)
        conv.fill_odometry(truth, stamp_ns=sample_ns, pose=reading.truth.pose,
                           twist=reading.truth.twist, pose_variance=(VARIANCE_FLOOR,) * 3,
                           twist_variance=(VARIANCE_FLOOR,) * 2, **frames)
        conv.fill_joint_state(joints, stamp_ns=sample_ns, names=self.joint_names,
                              positions=reading.truth.angles, velocities=reading.truth.wheels,
                              efforts=reading.truth.efforts)
        return [(self.odom_pub, odom), (self.truth_pub, truth), (self.joints_pub, joints)]
