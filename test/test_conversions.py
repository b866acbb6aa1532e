"""Message conversions: round trips, NaN refusal, and bag-read messages read the same."""

import math

from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.core.model import Pose2D, Twist2D
from diff_drive_tracking.core.trajectories import FigureEight
from geometry_msgs.msg import AccelStamped, PoseStamped, Quaternion, Twist, TwistStamped
from nav_msgs.msg import Odometry, Path
import numpy as np
import pytest
from rclpy.serialization import serialize_message
from rosbags.typesys import get_typestore, Stores
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

pytestmark = pytest.mark.ros
EXACT = 1e-12


@pytest.mark.parametrize('yaw', [0.0, 0.3, -2.0, math.pi - 1e-9, -math.pi + 1e-9])
def test_yaw_quaternion_round_trip(yaw):
    q = Quaternion()
    conv.fill_quaternion(q, yaw)
    assert conv.yaw_from_quaternion(q) == pytest.approx(yaw, abs=1e-9)
    assert q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2 == pytest.approx(1.0)


def filled_odometry(pose=Pose2D(1.0, -2.0, 0.7), twist=Twist2D(0.3, -0.2)):
    msg = Odometry()
    conv.fill_odometry(msg, stamp_ns=12_345_678_901, frame_id='odom', child_frame_id='base_link',
                       pose=pose, twist=twist, pose_variance=(1e-6, 2e-6, 3e-6),
                       twist_variance=(4e-6, 5e-6))
    return msg


def test_odometry_round_trip_and_frames():
    msg = filled_odometry()
    assert conv.pose_from_odometry(msg) == pytest.approx((1.0, -2.0, 0.7))
    assert conv.twist_from_odometry(msg) == pytest.approx((0.3, -0.2))
    assert (msg.header.frame_id, msg.child_frame_id) == ('odom', 'base_link')
    assert conv.stamp_to_nanoseconds(msg.header.stamp) == 12_345_678_901
    cov = np.array(msg.pose.covariance).reshape(6, 6)
    assert (cov[0, 0], cov[1, 1], cov[5, 5]) == (1e-6, 2e-6, 3e-6)


@pytest.mark.parametrize('field', ['x', 'w'])
def test_nan_in_odometry_is_a_message_error(field):
    msg = filled_odometry()
    if field == 'x':
        msg.pose.pose.position.x = float('nan')
    else:
        msg.pose.pose.orientation.w = float('inf')
    with pytest.raises(conv.MessageError, match='NaN or Inf'):
        conv.pose_from_odometry(msg)


def test_reference_pair_carries_the_exact_feedforward():
    sample = FigureEight().sample(3.7)
    odom, accel = Odometry(), AccelStamped()
    conv.fill_reference(odom, accel, sample, stamp_ns=5_000_000_000, frame_id='odom',
                        child_frame_id='base_link')
    back = conv.reference_from_messages(odom, accel)
    np.testing.assert_allclose(back[1:7], sample[1:7], atol=EXACT)   # x, y, v, a
    assert back.t == 5.0 and back.jx == 0.0
    assert accel.accel.angular.z == pytest.approx(sample.angular_acceleration)
    assert odom.twist.twist.angular.z == pytest.approx(sample.angular_rate)


def test_assembler_pairs_halves_in_either_order_by_stamp():
    eight, assembler = FigureEight(), conv.ReferenceAssembler(limit=4)
    halves = []
    for k in range(3):
        odom, accel = Odometry(), AccelStamped()
        conv.fill_reference(odom, accel, eight.sample(k * 0.1), stamp_ns=k * 100_000_000,
                            frame_id='odom', child_frame_id='base_link')
        halves.append((odom, accel))
    assert assembler.add('accel', halves[0][1]) is None
    assert assembler.add('odom', halves[1][0]) is None
    assert assembler.add('odom', halves[0][0]).t == 0.0
    assert assembler.add('accel', halves[1][1]).t == pytest.approx(0.1)
    assert assembler.add('accel', halves[2][1]) is None


def test_mismatched_stamps_are_refused():
    odom, accel = Odometry(), AccelStamped()
    conv.fill_reference(odom, accel, FigureEight().sample(0.0), stamp_ns=1, frame_id='odom',
                        child_frame_id='base_link')
    conv.fill_stamp(accel.header.stamp, 2)
    with pytest.raises(conv.MessageError, match='different stamps'):
        conv.reference_from_messages(odom, accel)


@pytest.mark.parametrize('cls', [Twist, TwistStamped])
def test_command_round_trip_plain_and_stamped(cls):
    msg = cls()
    conv.fill_command(msg, Twist2D(0.25, -0.5), stamp_ns=7_000_000_123, frame_id='base_link')
    assert conv.twist_from_command(msg) == (0.25, -0.5)
    expected_stamp = 7_000_000_123 if cls is TwistStamped else None
    assert conv.command_stamp_nanoseconds(msg) == expected_stamp


def test_nan_command_is_refused():
    msg = Twist()
    msg.angular.z = float('nan')
    with pytest.raises(conv.MessageError):
        conv.twist_from_command(msg)


def test_path_poses_are_stamped_with_their_time():
    eight = FigureEight()
    times = np.array([0.0, 0.5, 1.0])
    path = Path()
    stamps = [10 * conv.NANOSECONDS + conv.seconds_to_nanoseconds(t) for t in times]
    conv.fill_path(path, [PoseStamped() for _ in times], eight.sample(times), stamps_ns=stamps,
                   frame_id='odom')
    assert len(path.poses) == 3
    assert conv.path_span_seconds(path) == pytest.approx((10.0, 11.0))
    assert path.poses[1].pose.position.x == pytest.approx(eight.sample(0.5).x)
    assert conv.path_span_seconds(Path()) == (None, None)


def test_tracking_error_round_trip_by_name():
    values = {name: float(i) for i, name in enumerate(conv.TRACKING_ERROR_FIELDS)}
    msg = Float64MultiArray()
    conv.fill_tracking_error(msg, MultiArrayDimension(), values)
    assert conv.tracking_error_from_message(msg) == values


def test_messages_read_back_from_a_bag_convert_the_same():
    rclpy_msg = filled_odometry()
    typestore = get_typestore(Stores.ROS2_JAZZY)
    bag_msg = typestore.deserialize_cdr(bytes(serialize_message(rclpy_msg)),
                                        'nav_msgs/msg/Odometry')
    assert conv.pose_from_odometry(bag_msg) == conv.pose_from_odometry(rclpy_msg)
    assert conv.twist_from_odometry(bag_msg) == conv.twist_from_odometry(rclpy_msg)
    assert conv.stamp_to_nanoseconds(bag_msg.header.stamp) == 12_345_678_901
