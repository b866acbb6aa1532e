"""
The one module that knows message field paths: ROS messages <-> core value types.

Readers use attribute access only, so they accept rclpy messages and messages read back
from a bag by rosbags alike. Writers fill a message instance the caller created (the node
owns the message classes), so this module imports no message package at all.

Conventions (REP 103 / REP 105): poses in the ``odom`` frame, twists in the body frame
(``child_frame_id``, normally ``base_link``), yaw from the quaternion about z, time as
integer nanoseconds.

Topics carrying the reference (published by the trajectory publisher):

- ``reference/odom`` (nav_msgs/Odometry): pose (x_d, y_d, theta_d); twist in the child
  frame, linear.x = v_d, angular.z = omega_d;
- ``reference/accel`` (geometry_msgs/AccelStamped, header.frame_id = odom, same stamp):
  linear.x, linear.y = the reference acceleration [xdd_d, ydd_d] of eq. (11) in the odom
  frame; angular.z = the yaw acceleration omegadot_d;
- ``reference/path`` (nav_msgs/Path, transient local): the whole reference, each pose
  stamped with its time.
"""

import math
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

from ..core.model import Pose2D, Twist2D
from ..core.trajectories import ReferenceSample, TimedPoint

NANOSECONDS = 1_000_000_000

# The tracking-error vector published by the controller (std_msgs/Float64MultiArray).
# Its layout's single dimension carries these names, comma-separated, as its label.
TRACKING_ERROR_FIELDS = (
    'stamp',            # [s] odometry stamp the error belongs to
    'error_x',          # [m] x - x_d (measured odometry)
    'error_y',          # [m] y - y_d
    'error_heading',    # [rad] theta - theta_d, wrapped
    'error_along',      # [m] along the reference direction of travel
    'error_cross',      # [m] to the left of it
    'rmse_x',           # [m] running eq. (17) on x since the controller started
    'rmse_y',           # [m] running eq. (17) on y
    'samples',          # number of samples in the running RMSE
    'actuator_dead_time',       # [s] the dead time the latency compensation uses now
    'actuator_time_constant',   # [s] the lag it uses now (identified while tracking)
)


class MessageError(ValueError):
    """A message whose content cannot be used (NaN, Inf, or a missing stamp)."""


def _finite(values: Iterable[float], what: str) -> None:
    if not all(math.isfinite(v) for v in values):
        msg = f'{what} holds a NaN or Inf'
        raise MessageError(msg)


# --- time -------------------------------------------------------------------------------

def stamp_to_nanoseconds(stamp) -> int:
    """Return a builtin_interfaces/Time as integer nanoseconds."""
    return int(stamp.sec) * NANOSECONDS + int(stamp.nanosec)


def frame_of(msg) -> str:
    """Return a stamped message's frame_id, without the leading '/' of ROS 1 names."""
    return msg.header.frame_id.lstrip('/')


def header_stamp_nanoseconds(msg) -> int:
    """Return the header stamp of any stamped message as integer nanoseconds."""
    return stamp_to_nanoseconds(msg.header.stamp)


def stamp_to_seconds(stamp) -> float:
    """Return a builtin_interfaces/Time as seconds [s]."""
    return stamp_to_nanoseconds(stamp) / NANOSECONDS


def fill_stamp(stamp, nanoseconds: int) -> None:
    """Set a builtin_interfaces/Time from integer nanoseconds (>= 0)."""
    stamp.sec, stamp.nanosec = divmod(int(nanoseconds), NANOSECONDS)


def seconds_to_nanoseconds(seconds: float) -> int:
    """Return seconds [s] as the nearest integer nanoseconds."""
    return int(round(seconds * NANOSECONDS))


# --- orientation ------------------------------------------------------------------------

def yaw_from_quaternion(q) -> float:
    """Return the yaw [rad] of a geometry_msgs/Quaternion (rotation about z)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def fill_quaternion(q, yaw: float) -> None:
    """Set a geometry_msgs/Quaternion to a pure rotation of yaw [rad] about z."""
    q.x, q.y = 0.0, 0.0
    q.z, q.w = math.sin(0.5 * yaw), math.cos(0.5 * yaw)


# --- odometry ---------------------------------------------------------------------------

QUATERNION_TOLERANCE = 0.1   # |norm - 1| beyond this is no orientation (all zero, say)


def _unit(q, what: str) -> None:
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if abs(norm - 1.0) > QUATERNION_TOLERANCE:
        msg = f'{what} orientation is no rotation: quaternion norm {norm:.3g}, not 1'
        raise MessageError(msg)


def pose_from_odometry(msg) -> Pose2D:
    """
    Return the planar pose of a nav_msgs/Odometry.

    :raises MessageError: on NaN/Inf, or an orientation quaternion far from unit norm (an
        all-zero one would otherwise read as yaw 0)
    """
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    _finite((p.x, p.y, q.x, q.y, q.z, q.w), 'odometry pose')
    _unit(q, 'odometry')
    return Pose2D(float(p.x), float(p.y), yaw_from_quaternion(q))


def twist_from_odometry(msg) -> Twist2D:
    """Return the body twist (v, omega) of a nav_msgs/Odometry; MessageError on NaN/Inf."""
    t = msg.twist.twist
    _finite((t.linear.x, t.angular.z), 'odometry twist')
    return Twist2D(float(t.linear.x), float(t.angular.z))


def pose_variance_from_odometry(msg) -> Tuple[float, float, float]:
    """Return the variances of x [m^2], y [m^2] and yaw [rad^2] an Odometry reports."""
    return _diagonal(msg.pose.covariance, (0, 7, 35))


def twist_variance_from_odometry(msg) -> Tuple[float, float]:
    """Return the variances of v [m^2/s^2] and omega [rad^2/s^2] an Odometry reports."""
    return _diagonal(msg.twist.covariance, (0, 35))


def _diagonal(covariance, indices) -> Tuple[float, ...]:
    # a driver that fills no covariance leaves zeros: the estimator then uses its own
    if len(covariance) != 36:
        return tuple(0.0 for _ in indices)
    return tuple(float(covariance[i]) for i in indices)


def fill_odometry(msg, *, stamp_ns: int, frame_id: str, child_frame_id: str, pose: Pose2D,
                  twist: Twist2D, pose_variance: Tuple[float, float, float] = (0.0, 0.0, 0.0),
                  twist_variance: Tuple[float, float] = (0.0, 0.0)) -> None:
    """
    Fill a nav_msgs/Odometry: pose in ``frame_id``, twist in ``child_frame_id``.

    :param pose_variance: variances of x [m^2], y [m^2] and yaw [rad^2]
    :param twist_variance: variances of v [m^2/s^2] and omega [rad^2/s^2]
    """
    fill_stamp(msg.header.stamp, stamp_ns)
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    position = msg.pose.pose.position
    position.x, position.y, position.z = float(pose.x), float(pose.y), 0.0
    fill_quaternion(msg.pose.pose.orientation, pose.theta)
    msg.twist.twist.linear.x = float(twist.v)
    msg.twist.twist.angular.z = float(twist.omega)
    # row-major 6x6 over (x, y, z, roll, pitch, yaw); the planar robot cannot move in
    # z, roll or pitch, so those get a large variance as diff_drive_controller does
    pose_cov = [0.0] * 36
    twist_cov = [0.0] * 36
    for i, value in zip((0, 7, 35), pose_variance):
        pose_cov[i] = float(value)
    for i, value in zip((0, 35), twist_variance):
        twist_cov[i] = float(value)
    for i in (14, 21, 28):
        pose_cov[i] = twist_cov[i] = 1e6
    msg.pose.covariance = pose_cov
    msg.twist.covariance = twist_cov


# --- wheel joints -----------------------------------------------------------------------

def fill_joint_state(msg, *, stamp_ns: int, names: Sequence[str], positions: Sequence[float],
                     velocities: Sequence[float], efforts: Optional[Sequence[float]]) -> None:
    """Fill a sensor_msgs/JointState of the wheels [rad, rad/s, N m] (no efforts: empty)."""
    fill_stamp(msg.header.stamp, stamp_ns)
    msg.name = list(names)
    msg.position = [float(v) for v in positions]
    msg.velocity = [float(v) for v in velocities]
    msg.effort = [] if efforts is None else [float(v) for v in efforts]


def wheels_from_joint_state(msg, names: Sequence[str]) -> Dict[str, Tuple[float, float, float]]:
    """
    Return each named joint's (position, velocity, effort) of a JointState; nan where absent.

    :raises MessageError: for a joint the message does not name, or lists that do not match
    """
    count = len(msg.name)
    for field in ('position', 'velocity', 'effort'):
        if len(getattr(msg, field)) not in (0, count):
            raise MessageError(f'joint_states: {len(getattr(msg, field))} {field} values for '
                               f'{count} joints')
    out = {}
    for name in names:
        if name not in msg.name:
            raise MessageError(f'joint_states names no joint {name!r} ({list(msg.name)})')
        i = list(msg.name).index(name)
        out[name] = tuple(float(getattr(msg, field)[i]) if len(getattr(msg, field)) else
                          math.nan for field in ('position', 'velocity', 'effort'))
    return out


# --- localization -----------------------------------------------------------------------

def pose_from_pose_with_covariance(msg) -> Pose2D:
    """Return the planar pose of a geometry_msgs/PoseWithCovarianceStamped."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    _finite((p.x, p.y, q.x, q.y, q.z, q.w), 'localization pose')
    return Pose2D(float(p.x), float(p.y), yaw_from_quaternion(q))


def variance_from_pose_with_covariance(msg) -> Tuple[float, float, float]:
    """Return the variances of x, y [m^2] and yaw [rad^2] of a PoseWithCovarianceStamped."""
    return _diagonal(msg.pose.covariance, (0, 7, 35))


def fill_pose_with_covariance(msg, *, stamp_ns: int, frame_id: str, pose: Pose2D,
                              variance: Tuple[float, float, float]) -> None:
    """Fill a geometry_msgs/PoseWithCovarianceStamped (as AMCL publishes its pose)."""
    fill_stamp(msg.header.stamp, stamp_ns)
    msg.header.frame_id = frame_id
    position = msg.pose.pose.position
    position.x, position.y, position.z = float(pose.x), float(pose.y), 0.0
    fill_quaternion(msg.pose.pose.orientation, pose.theta)
    cov = [0.0] * 36
    for i, value in zip((0, 7, 35), variance):
        cov[i] = float(value)
    for i in (14, 21, 28):
        cov[i] = 1e6
    msg.pose.covariance = cov


# --- reference --------------------------------------------------------------------------

def reference_from_messages(odometry, accel) -> ReferenceSample:
    """
    Return the reference sample carried by a reference/odom and reference/accel pair.

    :raises MessageError: on NaN/Inf, or if the two stamps differ
    """
    if stamp_to_nanoseconds(odometry.header.stamp) != stamp_to_nanoseconds(accel.header.stamp):
        msg = 'reference odometry and acceleration have different stamps'
        raise MessageError(msg)
    pose = pose_from_odometry(odometry)
    twist = twist_from_odometry(odometry)
    a = accel.accel.linear
    _finite((a.x, a.y), 'reference acceleration')
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    # a negative v_d is a reference driven in reverse: its heading faces away from travel
    return ReferenceSample(t=stamp_to_seconds(odometry.header.stamp), x=pose.x, y=pose.y,
                           vx=twist.v * c, vy=twist.v * s, ax=float(a.x), ay=float(a.y),
                           jx=0.0, jy=0.0, direction=-1.0 if twist.v < 0.0 else 1.0,
                           rest_heading=pose.theta)


class ReferenceAssembler:
    """
    Pairs reference/odom and reference/accel messages by stamp into reference samples.

    The two halves may arrive in either order; a half waits for its partner, and at most
    ``limit`` unpaired halves of each kind are kept (the oldest are dropped).
    """

    def __init__(self, limit: int = 64):
        self._limit = limit
        self._unpaired: Dict[str, Dict[int, object]] = {'odom': {}, 'accel': {}}

    def add(self, kind: str, msg) -> Optional[ReferenceSample]:
        """
        Add one half ('odom' or 'accel'); return the sample once its pair is complete.

        :raises MessageError: if the completed pair holds NaN or Inf
        """
        stamp_ns = header_stamp_nanoseconds(msg)
        partner = self._unpaired['accel' if kind == 'odom' else 'odom'].pop(stamp_ns, None)
        if partner is None:
            mine = self._unpaired[kind]
            mine[stamp_ns] = msg
            while len(mine) > self._limit:
                mine.pop(next(iter(mine)))
            return None
        odometry, accel = (msg, partner) if kind == 'odom' else (partner, msg)
        return reference_from_messages(odometry, accel)


def fill_reference(odometry, accel, sample: ReferenceSample, *, stamp_ns: int,
                   frame_id: str, child_frame_id: str) -> None:
    """Fill the reference/odom and reference/accel pair from one reference sample."""
    fill_odometry(odometry, stamp_ns=stamp_ns, frame_id=frame_id,
                  child_frame_id=child_frame_id,
                  pose=Pose2D(float(sample.x), float(sample.y), float(sample.heading)),
                  twist=Twist2D(float(sample.speed), float(sample.angular_rate)))
    fill_stamp(accel.header.stamp, stamp_ns)
    accel.header.frame_id = frame_id
    accel.accel.linear.x = float(sample.ax)
    accel.accel.linear.y = float(sample.ay)
    accel.accel.linear.z = 0.0
    accel.accel.angular.z = float(sample.angular_acceleration)


def fill_path(path, poses: Sequence, samples: ReferenceSample, *, stamps_ns: Sequence[int],
              frame_id: str) -> None:
    """
    Fill a nav_msgs/Path from vectorized reference samples.

    :param poses: one geometry_msgs/PoseStamped per sample, created by the caller
    :param samples: the reference at every path time (array fields)
    :param stamps_ns: each pose's stamp (its time on the trajectory clock) [ns]
    """
    fill_stamp(path.header.stamp, stamps_ns[0] if len(stamps_ns) else 0)
    path.header.frame_id = frame_id
    for pose, x, y, theta, stamp in zip(poses, samples.x, samples.y, samples.heading,
                                        stamps_ns):
        fill_stamp(pose.header.stamp, stamp)
        pose.header.frame_id = frame_id
        pose.pose.position.x, pose.pose.position.y = float(x), float(y)
        fill_quaternion(pose.pose.orientation, float(theta))
    path.poses = list(poses)


def path_span_seconds(path) -> Tuple[Optional[float], Optional[float]]:
    """Return the stamps [s] of a Path's first and last pose, (None, None) when empty."""
    if not path.poses:
        return None, None
    return (stamp_to_seconds(path.poses[0].header.stamp),
            stamp_to_seconds(path.poses[-1].header.stamp))


# --- commands ---------------------------------------------------------------------------

def points_from_path(path) -> List[TimedPoint]:
    """
    Return the poses of a nav_msgs/Path as timed points, in the Path's frame.

    Each pose's stamp is its time (0 in an untimed plan, as planners publish them); its
    yaw is kept unless the orientation is the all-zero quaternion, which says nothing.

    :raises MessageError: on NaN/Inf in a pose
    """
    points = []
    for i, stamped in enumerate(path.poses):
        p, q = stamped.pose.position, stamped.pose.orientation
        _finite((p.x, p.y, q.x, q.y, q.z, q.w), f'plan pose {i}')
        yaw = None if (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 0.0) else yaw_from_quaternion(q)
        points.append(TimedPoint(stamp_to_seconds(stamped.header.stamp), float(p.x),
                                 float(p.y), yaw))
    return points


MAX_COMMAND = 1e3   # [m/s], [rad/s] beyond any base: a command above it is refused


def twist_from_command(msg) -> Twist2D:
    """
    Return (v, omega) of a geometry_msgs/Twist or TwistStamped.

    :raises MessageError: on NaN or Inf, or a speed beyond :data:`MAX_COMMAND` (1e308
        would overflow a base without wheel limits into a NaN pose)
    """
    twist = msg.twist if hasattr(msg, 'header') else msg
    _finite((twist.linear.x, twist.angular.z), 'velocity command')
    if max(abs(twist.linear.x), abs(twist.angular.z)) > MAX_COMMAND:
        msg = (f'velocity command ({twist.linear.x:g} m/s, {twist.angular.z:g} rad/s) is '
               f'beyond {MAX_COMMAND:g}')
        raise MessageError(msg)
    return Twist2D(float(twist.linear.x), float(twist.angular.z))


def command_stamp_nanoseconds(msg) -> Optional[int]:
    """Return the stamp of a TwistStamped [ns], or None for an unstamped Twist."""
    return stamp_to_nanoseconds(msg.header.stamp) if hasattr(msg, 'header') else None


def fill_command(msg, command: Twist2D, *, stamp_ns: Optional[int] = None,
                 frame_id: str = 'base_link') -> None:
    """Fill a geometry_msgs/Twist, or a TwistStamped (then stamp_ns and frame_id are used)."""
    if hasattr(msg, 'header'):
        fill_stamp(msg.header.stamp, stamp_ns or 0)
        msg.header.frame_id = frame_id
        twist = msg.twist
    else:
        twist = msg
    twist.linear.x = float(command.v)
    twist.angular.z = float(command.omega)


# --- clock ------------------------------------------------------------------------------

def fill_clock(msg, nanoseconds: int) -> None:
    """Fill a rosgraph_msgs/Clock."""
    fill_stamp(msg.clock, nanoseconds)


# --- tracking error ---------------------------------------------------------------------

def fill_tracking_error(msg, dimension, values: Dict[str, float]) -> None:
    """
    Fill a std_msgs/Float64MultiArray with the TRACKING_ERROR_FIELDS, in order.

    :param dimension: a std_msgs/MultiArrayDimension created by the caller
    """
    dimension.label = ','.join(TRACKING_ERROR_FIELDS)
    dimension.size = len(TRACKING_ERROR_FIELDS)
    dimension.stride = len(TRACKING_ERROR_FIELDS)
    msg.layout.dim = [dimension]
    msg.layout.data_offset = 0
    msg.data = [float(values[name]) for name in TRACKING_ERROR_FIELDS]


def tracking_error_from_message(msg) -> Dict[str, float]:
    """Return the tracking-error fields of a Float64MultiArray by name."""
    names = msg.layout.dim[0].label.split(',') if msg.layout.dim else TRACKING_ERROR_FIELDS
    return {name: float(value) for name, value in zip(names, msg.data)}


# --- what the standard tools show (RViz, Foxglove, PlotJuggler, diagnostics) -------------

def fill_pose_stamped(msg, *, stamp_ns: int, frame_id: str, pose: Pose2D) -> None:
    """Fill a geometry_msgs/PoseStamped with a planar pose."""
    fill_stamp(msg.header.stamp, stamp_ns)
    msg.header.frame_id = frame_id
    msg.pose.position.x, msg.pose.position.y = float(pose.x), float(pose.y)
    fill_quaternion(msg.pose.orientation, float(pose.theta))


def fill_error_pose(msg, *, stamp_ns: int, frame_id: str, error_x: float, error_y: float,
                    error_heading: float) -> None:
    """
    Fill a geometry_msgs/PoseStamped with the tracking error, its fields named by the message.

    position.x, position.y: x - x_d and y - y_d [m] in the reference frame ``frame_id``;
    orientation: the heading error theta - theta_d about z.
    """
    fill_pose_stamped(msg, stamp_ns=stamp_ns, frame_id=frame_id,
                      pose=Pose2D(error_x, error_y, error_heading))


MARKER_RGBA = {'reference': (0.1, 0.78, 0.27, 1.0), 'error': (0.96, 0.47, 0.0, 1.0)}


def fill_tracking_markers(reference_marker, error_marker, start, end, *, stamp_ns: int,
                          frame_id: str, namespace: str, robot: Pose2D, reference_x: float,
                          reference_y: float) -> None:
    """
    Fill two visualization_msgs/Marker: the reference point tracked now, and the error vector.

    The reference point is a sphere (ns ``<namespace>reference``); the error is an arrow from
    the robot to the reference point (ns ``<namespace>error``), whose length is the position
    error. ``start`` and ``end`` are geometry_msgs/Point instances for the arrow.
    """
    for marker, kind in ((reference_marker, 'reference'), (error_marker, 'error')):
        fill_stamp(marker.header.stamp, stamp_ns)
        marker.header.frame_id = frame_id
        marker.ns = namespace + kind
        marker.id = 0
        marker.action = marker.ADD
        marker.pose.orientation.w = 1.0
        marker.color.r, marker.color.g, marker.color.b, marker.color.a = MARKER_RGBA[kind]
    reference_marker.type = reference_marker.SPHERE
    reference_marker.pose.position.x = float(reference_x)
    reference_marker.pose.position.y = float(reference_y)
    reference_marker.scale.x = reference_marker.scale.y = reference_marker.scale.z = 0.05
    error_marker.type = error_marker.ARROW
    start.x, start.y, start.z = float(robot.x), float(robot.y), 0.0
    end.x, end.y, end.z = float(reference_x), float(reference_y), 0.0
    error_marker.points = [start, end]
    # arrow by its points: shaft diameter, head diameter, head length [m]
    error_marker.scale.x, error_marker.scale.y, error_marker.scale.z = 0.01, 0.025, 0.02


def fill_diagnostics(array, status, key_value, *, stamp_ns: int, name: str, hardware_id: str,
                     severity: str, message: str, values: Dict[str, object]) -> None:
    """
    Fill a diagnostic_msgs/DiagnosticArray with one DiagnosticStatus, as an aggregator reads it.

    :param status: the DiagnosticStatus to fill and put in the array
    :param key_value: the diagnostic_msgs/KeyValue class (one instance per value)
    :param severity: ok, warn or error (DiagnosticStatus OK, WARN, ERROR)
    :param values: named values; floats are written with 6 significant digits
    """
    fill_stamp(array.header.stamp, stamp_ns)
    status.level = getattr(status, severity.upper())
    status.name, status.hardware_id, status.message = name, hardware_id, message
    status.values = [key_value(key=key, value=(f'{value:.6g}' if isinstance(value, float)
                                               else str(value)))
                     for key, value in values.items()]
    array.status = [status]
