"""
What the controller shows the standard tools: tracking error, driven path, diagnostics.

- ``tracking_error`` (std_msgs/Float64MultiArray, fields named in its layout) and
  ``tracking_error/pose`` (geometry_msgs/PoseStamped, the error in the reference frame),
  every tracking cycle, each filled only for a listener;
- ``driven_path`` (nav_msgs/Path, the last ``driven_path_length`` poses) and
  ``tracking_markers`` (visualization_msgs/MarkerArray: the reference point tracked and the
  error vector to it), both at ``visualization_rate``;
- ``/diagnostics`` (diagnostic_msgs/DiagnosticArray) every ``diagnostics_period``: the
  status and its reason, the running RMSE, missed cycles, the input ages, the dead time
  and lag in force, and what the reference lately asked beyond the limits (it then warns).
"""

from collections import deque
import math
from typing import Callable, Deque, Dict, Optional, Tuple

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Path
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from visualization_msgs.msg import Marker, MarkerArray

from ..boundary import conversions as conv
from ..core.inputs import Inputs
from ..core.metrics import RunningRmse
from ..core.model import Pose2D
from ..core.parameters.controller import Views as ViewSettings
from ..core.supervision import CycleTimes, Status
from ..core.tracker import CycleOutput


class Views:
    """The controller's views and diagnostics, on ``node``'s publishers and timers."""

    def __init__(self, node: Node, guard: Callable, settings: ViewSettings, inputs: Inputs):
        """
        Create the publishers and timers.

        :param guard: wraps each timer callback (the node's :meth:`~.guarded.FailSafe.guard`)
        :param inputs: the node's inputs, whose frames the views are drawn in
        :param settings: how many poses the driven path keeps, and how often it is drawn
        """
        self._node = node
        self._error_pub = node.create_publisher(Float64MultiArray, 'tracking_error', 10)
        self._error_msg, self._error_dimension = Float64MultiArray(), MultiArrayDimension()
        self._error_pose_pub = node.create_publisher(PoseStamped, 'tracking_error/pose', 10)
        self._error_pose = PoseStamped()
        self.last: Optional[Tuple[int, Pose2D, float, float]] = None   # last tracked cycle
        self._shown: Optional[int] = None                # stamp of the last one shown
        self._driven: Deque[PoseStamped] = deque(maxlen=settings.driven_path_length)
        self._driven_pub = self._markers_pub = None
        self._frames = inputs.frames     # the node's, kept up to date by its callbacks
        if settings.visualization_rate > 0.0:
            self._driven_pub = node.create_publisher(Path, 'driven_path', 1)
            self._markers_pub = node.create_publisher(MarkerArray, 'tracking_markers', 1)
            node.create_timer(1.0 / settings.visualization_rate, guard(self.show))
        namespace = node.get_namespace().strip('/')
        self._marker_prefix = f'{namespace}/' if namespace else ''   # robot1/reference
        self._diagnostics_pub = node.create_publisher(DiagnosticArray, '/diagnostics', 10)

    def tracked(self, out: CycleOutput, inputs: Inputs, rmse: RunningRmse,
                actuators: Tuple[float, float]) -> None:
        """
        Publish a tracking cycle's error (for a listener) and keep it for the views.

        :param actuators: the dead time and lag [s] the latency compensation uses now
        """
        e, odometry = out.error, inputs.odometry
        if self._error_pub.get_subscription_count():
            conv.fill_tracking_error(self._error_msg, self._error_dimension, {
                'stamp': odometry.stamp, 'error_x': e.x, 'error_y': e.y,
                'error_heading': e.heading, 'error_along': e.along, 'error_cross': e.cross,
                'rmse_x': rmse.rmse_x, 'rmse_y': rmse.rmse_y, 'samples': rmse.samples,
                'actuator_dead_time': actuators[0], 'actuator_time_constant': actuators[1]})
            self._error_pub.publish(self._error_msg)
        if self._error_pose_pub.get_subscription_count():
            frame = self._frames['reference'] or self._frames['pose'] or 'odom'
            conv.fill_error_pose(self._error_pose, stamp_ns=inputs.odometry_ns,
                                 frame_id=frame, error_x=e.x, error_y=e.y,
                                 error_heading=e.heading)
            self._error_pose_pub.publish(self._error_pose)
        self.last = (inputs.odometry_ns, odometry.state.pose, out.reference.x,
                     out.reference.y)

    def show(self) -> None:
        """Publish the driven path and the markers of the last tracked cycle, if it is new."""
        if self.last is None or self.last[0] == self._shown:
            return
        stamp_ns, pose, reference_x, reference_y = self.last
        self._shown = stamp_ns
        frame = self._frames['pose'] or 'odom'
        pose_msg = PoseStamped()
        conv.fill_pose_stamped(pose_msg, stamp_ns=stamp_ns, frame_id=frame, pose=pose)
        self._driven.append(pose_msg)
        # built only for a listener (a long Path costs), but kept either way for a late one
        if self._driven_pub.get_subscription_count():
            path = Path()
            path.header = pose_msg.header
            path.poses = list(self._driven)
            self._driven_pub.publish(path)
        if not self._markers_pub.get_subscription_count():
            return
        reference, error = Marker(), Marker()
        conv.fill_tracking_markers(reference, error, Point(), Point(), stamp_ns=stamp_ns,
                                   frame_id=self._frames['reference'] or frame,
                                   namespace=self._marker_prefix, robot=pose,
                                   reference_x=reference_x, reference_y=reference_y)
        self._markers_pub.publish(MarkerArray(markers=[reference, error]))

    def diagnose(self, values: Dict[str, object], severity: str, message: str) -> None:
        """Publish one /diagnostics status with ``values`` (see :func:`diagnostic_values`)."""
        if self.last is not None:
            values['last_tracked_stamp'] = self.last[0] / conv.NANOSECONDS
        array, status = DiagnosticArray(), DiagnosticStatus()
        name = self._node.get_fully_qualified_name().lstrip('/')
        conv.fill_diagnostics(array, status, KeyValue,
                              stamp_ns=self._node.get_clock().now().nanoseconds,
                              name=f'{name}: tracking', hardware_id=name, severity=severity,
                              message=message, values=values)
        self._diagnostics_pub.publish(array)


def diagnostic_values(now: float, status: Optional[Status], rmse: RunningRmse, inputs: Inputs,
                      *, active: bool, law: str, missed: int,
                      plan_followed: bool,
                      cycle_times: Optional[CycleTimes] = None,
                      actuators: Tuple[float, float] = (0.0, 0.0), identifying: bool = False,
                      demand: str = '') -> Dict[str, object]:
    """
    Return what /diagnostics reports: status, reason, RMSE, missed cycles, input ages.

    With ``cycle_times``, also the median and the 99th percentile of how long the recent
    cycles took to compute [ms] (the law and its supervision, the command published).

    :param actuators: the dead time and lag [s] the latency compensation uses now
    :param identifying: whether they are identified while tracking
    :param demand: what the reference lately asked beyond the limits or the base ('' if
        nothing)
    """
    odometry = inputs.odometry.stamp if inputs.odometry is not None else None
    reference = inputs.latest_reference
    return {
        'status': status.name if status else 'NO_CYCLE',
        'reason': status.value if status else 'no control cycle has run yet',
        'active': active, 'law': law,
        'rmse_x': rmse.rmse_x, 'rmse_y': rmse.rmse_y, 'rmse_samples': rmse.samples,
        'missed_cycles': missed,
        'odometry_age': now - odometry if odometry is not None else math.inf,
        'reference_age': (0.0 if plan_followed else
                          now - reference if reference is not None else math.inf),
        'pose_frame': inputs.frames['pose'], 'reference_frame': inputs.frames['reference'],
        'actuator_dead_time': actuators[0], 'actuator_time_constant': actuators[1],
        'actuator_identification': identifying, 'reference_demand': demand,
        **({} if cycle_times is None else {
            'cycle_time_p50_ms': 1e3 * cycle_times.quantile(0.5),
            'cycle_time_p99_ms': 1e3 * cycle_times.quantile(0.99)}),
    }
