"""
trajectory_publisher: the reference trajectory as ROS 2 messages.

Publishes, in ``frame_id`` (default ``odom``):

- ``reference/path`` (nav_msgs/Path, reliable, transient local): the whole reference once,
  each pose stamped with its time, so a late subscriber (RViz, the controller) still gets it;
  the same Path on ``plan``, for a controller that follows Paths (``reference_source:
  path``), as it would follow a planner's;
- ``reference/odom`` (nav_msgs/Odometry) at ``publish_rate``: the reference pose, and the
  reference twist in ``child_frame_id`` (v_d, omega_d);
- ``reference/accel`` (geometry_msgs/AccelStamped), same stamp: the reference acceleration
  (xdd_d, ydd_d) in the odom frame for the exact feedforward of eq. (11), and omegadot_d.

The trajectory comes from a scenario file (``scenario``) or from the ``trajectory.*``
parameters. With ``anchor: robot`` (the default) the node waits for the first odometry on
``odom`` and moves and turns the whole trajectory to start at the robot's pose, heading
included (:mod:`..core.trajectories.anchored`), then unsubscribes: put the robot anywhere
and it starts from there; ``anchor: fixed`` keeps the trajectory where it is given, as a
scenario run does.
Its time origin is ``start_time`` on the node clock, or, when that is negative, the first
nonzero clock reading (with ``use_sim_time``: the first /clock received; with ``anchor:
robot``: the first after the odometry) plus ``start_delay``. After ``duration`` (or the end
of a reference that ends by itself, such as ``identification``) the stream stops; the
Path's last stamp tells the controller the end.
"""

from dataclasses import fields
import math
import time
from typing import Dict, Optional

from geometry_msgs.msg import AccelStamped, PoseStamped
from nav_msgs.msg import Odometry, Path
from rclpy.node import Node

from . import parameters
from . import qos
from .node_main import run
from .parameters import ParameterError
from ..boundary import conversions as conv
from ..boundary.scenario_file import load_scenario
from ..core.parameters.trajectory_publisher import MAX_PATH_POSES, PARAMETER_TYPES, SPECS
from ..core.trajectories import sample_times, Trajectory
from ..core.trajectories.anchored import anchored

WAITING_REPEAT = 10.0   # [s, wall] the wait for the anchoring odometry is said this often


def trajectory_from(values: Dict) -> Trajectory:
    """Build the trajectory from the trajectory.* parameter values."""
    cls = PARAMETER_TYPES[values['trajectory.type']]
    kwargs = {f.name: values[f'trajectory.{f.name}'] for f in fields(cls)}
    try:
        return cls(**kwargs)
    except ValueError as error:
        raise ParameterError(f'trajectory.{error}') from None


class TrajectoryPublisher(Node):
    """Publishes the reference as Path, Odometry and AccelStamped."""

    def __init__(self, **kwargs):
        super().__init__('trajectory_publisher', **kwargs)
        values = parameters.declare(self, SPECS)
        if values['scenario']:
            scenario = load_scenario(values['scenario'])
            self.trajectory, self.duration = scenario.trajectory, scenario.duration
        else:
            self.trajectory, self.duration = trajectory_from(values), values['duration']
            # a reference that ends by itself (identification) ends the run there
            self.duration = min(self.duration, getattr(self.trajectory, 'duration', math.inf))
        if self.duration / values['path_period'] > MAX_PATH_POSES:
            msg = (f"parameter 'path_period': {values['path_period']:g} s over "
                   f'{self.duration:g} s would be more than {MAX_PATH_POSES} poses in the Path')
            raise ParameterError(msg)
        self._values = values
        self._start_ns: Optional[int] = (None if values['start_time'] < 0.0 else
                                         conv.seconds_to_nanoseconds(values['start_time']))
        self._finished = False
        self._path: Optional[Path] = None
        self._path_pub = self.create_publisher(Path, 'reference/path', qos.LATCHED)
        # the same Path on plan, where a controller with reference_source path listens
        self._plan_pub = self.create_publisher(Path, 'plan', qos.LATCHED)
        self._odom_pub = self.create_publisher(Odometry, 'reference/odom', 10)
        self._accel_pub = self.create_publisher(AccelStamped, 'reference/accel', 10)
        # filled anew for every sample (publish copies it out)
        self._odom_msg, self._accel_msg = Odometry(), AccelStamped()
        self._anchored = values['anchor'] == 'fixed'   # robot: once the odometry came
        self._waiting_said: Optional[float] = None     # wall time it last said it waits
        self._odom_sub = None
        if not self._anchored:
            self._odom_sub = self.create_subscription(
                Odometry, 'odom', self._on_odometry, qos.sensor_input('best_effort'))
        self.create_timer(1.0 / values['publish_rate'], self._on_timer)
        self.get_logger().info(f'{type(self.trajectory).__name__} for {self.duration:g} s at '
                               f'{values["publish_rate"]:g} Hz in {values["frame_id"]}')

    @property
    def finished(self) -> bool:
        """Return whether the reference has run to its end."""
        return self._finished

    def _on_odometry(self, msg: Odometry) -> None:
        """Anchor the trajectory at the first valid odometry pose; then ignore odometry."""
        if self._anchored:
            return
        try:
            pose = conv.pose_from_odometry(msg)
        except conv.MessageError as error:
            self.get_logger().warn(f'ignoring odometry for the anchor: {error}')
            return
        self.trajectory, self._anchored = anchored(self.trajectory, pose), True
        self.get_logger().info(f'anchored at the robot: ({pose.x:.3f}, {pose.y:.3f}) m, '
                               f'{pose.theta:.3f} rad')

    def _on_timer(self) -> None:
        if not self._anchored:
            self._say_waiting()     # anchor robot: no odometry yet
            return
        if self._odom_sub is not None:
            # anchored: the odometry is not needed any more (nor its decoding, every sample)
            self.destroy_subscription(self._odom_sub)
            self._odom_sub = None
        now_ns = self.get_clock().now().nanoseconds
        if self._start_ns is None:
            if now_ns <= 0:
                return  # no clock yet (sim time before the first /clock)
            self._start_ns = now_ns + conv.seconds_to_nanoseconds(self._values['start_delay'])
        if self._finished:
            return
        if self._path is None:
            self._publish_path()
        tau = (now_ns - self._start_ns) / conv.NANOSECONDS
        if tau < 0.0:
            return
        if tau > self.duration + 1e-9:
            # the clock stepped past the end: the end sample still goes out, at the end
            self._publish_sample(self.duration, self._start_ns +
                                 conv.seconds_to_nanoseconds(self.duration))
            return
        self._publish_sample(tau, now_ns)

    def _say_waiting(self) -> None:
        """Say, at once and then every WAITING_REPEAT s, that the reference waits for odom."""
        now = time.monotonic()
        if self._waiting_said is not None and now - self._waiting_said < WAITING_REPEAT:
            return
        self._waiting_said = now
        self.get_logger().info(f'waiting for odometry on {self._odom_sub.topic_name} to '
                               'start the trajectory at the robot (anchor: robot); nothing '
                               'is published until it comes')

    def _publish_sample(self, tau: float, stamp_ns: int) -> None:
        if tau >= self.duration - 1e-9 and not self._finished:
            self._finished = True      # the end sample is out: nothing more to send
            self.get_logger().info('reference finished')
        odom, accel = self._odom_msg, self._accel_msg
        conv.fill_reference(odom, accel, self.trajectory.sample(tau), stamp_ns=stamp_ns,
                            frame_id=self._values['frame_id'],
                            child_frame_id=self._values['child_frame_id'])
        self._odom_pub.publish(odom)
        self._accel_pub.publish(accel)

    def _publish_path(self) -> None:
        times = sample_times(self.duration, self._values['path_period'])
        path = Path()
        stamps = [self._start_ns + conv.seconds_to_nanoseconds(t) for t in times]
        conv.fill_path(path, [PoseStamped() for _ in times], self.trajectory.sample(times),
                       stamps_ns=stamps, frame_id=self._values['frame_id'])
        self._path = path
        self._path_pub.publish(path)
        self._plan_pub.publish(path)


def main(args=None) -> int:
    """Run the trajectory publisher node."""
    return run('trajectory_publisher', TrajectoryPublisher, args, events=True)


if __name__ == '__main__':
    raise SystemExit(main())
