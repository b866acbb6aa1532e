"""
What the controller node hears: its subscriptions and their callbacks.

A part of :class:`.controller.Controller` (a mixin of it): each callback turns a message
into the core's terms (:mod:`..boundary.conversions`) and hands it to the node's
:class:`~..core.inputs.Inputs`, tracker or plan follower; a message that cannot be read is
refused with one warning per kind. Where the odometry trigger runs a cycle, the callbacks
ask the node for it (``_try_cycle``).
"""

from geometry_msgs.msg import AccelStamped, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry as OdometryMsg, Path
from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy

from . import qos
from .guarded import subscribe_decoded
from ..boundary import conversions as conv
from ..core.laws import MeasuredState
from ..core.plan import CANCELLED
from ..core.tracker import Odometry

PLAN_DISCOVERY = 0.2    # [s] wall time between looks for a transient-local plan publisher
ODOMETRY_GATE_PERIOD = 0.1    # [s, wall] odometry trigger: look for the reference stream
WALL = ClockType.STEADY_TIME


class ControllerInputs:
    """The controller's subscriptions and message callbacks (see the module doc)."""

    def _subscribe(self) -> None:
        """Subscribe to the inputs the settings ask for."""
        sensor_qos = qos.sensor_input(self.settings.odometry_reliability)
        reference = [
            self._decoded(OdometryMsg, 'reference/odom',
                          lambda msg: self._on_reference_half('odom', msg)),
            self._decoded(AccelStamped, 'reference/accel',
                          lambda msg: self._on_reference_half('accel', msg))]
        self.create_subscription(Path, 'reference/path', self.guard(self._on_path),
                                 qos.LATCHED)
        if self.settings.trigger == 'odometry' and not self.follows_path:
            # each odometry message waits for its reference: hear odometry only once the
            # reference stream is matched, or a lockstep simulator, which starts when odom
            # has its subscribers, could send its first step before the reference of that
            # step can reach us (a volatile sample sent before matching is lost, and the
            # step then waited for the simulator's timeout)
            self._odometry_gate = self.create_timer(
                ODOMETRY_GATE_PERIOD, self.guard(
                    lambda: self._subscribe_odometry_when_matched(reference, sensor_qos)),
                clock=Clock(clock_type=WALL))
        else:
            self._decoded(OdometryMsg, 'odom', self._on_odometry, sensor_qos)
        self._latched_plan = None
        if self.follows_path:
            # a volatile subscription hears every publisher; a transient-local one, added
            # once such a publisher shows up, gets the plan it sent before we were there
            # (asking for it from the start would warn of incompatible QoS with every
            # volatile planner); a plan heard twice changes nothing
            self._plan_sub = self.create_subscription(
                Path, 'plan', self.guard(self._on_plan), 10)
            self.create_timer(PLAN_DISCOVERY, self.guard(self._discover_latched_plan),
                              clock=Clock(clock_type=WALL))
        if self.settings.law.estimator.pose_source == 'localization':
            self.create_subscription(PoseWithCovarianceStamped, 'localization',
                                     self.guard(self._on_localization), sensor_qos)

    def _decoded(self, msg_type, topic: str, handler, qos_profile=10):
        return subscribe_decoded(self, msg_type, topic, handler, self._refuse_input,
                                 self.guard, qos_profile)

    def _subscribe_odometry_when_matched(self, reference, sensor_qos) -> None:
        if all(s.get_publisher_count() >= 1 for s in reference):
            self.destroy_timer(self._odometry_gate)
            self._decoded(OdometryMsg, 'odom', self._on_odometry, sensor_qos)

    def _on_odometry(self, msg: OdometryMsg) -> None:
        try:
            pose, twist = conv.pose_from_odometry(msg), conv.twist_from_odometry(msg)
        except conv.MessageError as error:
            self._refuse_input('odometry', error)
            return
        stamp_ns, inputs = conv.header_stamp_nanoseconds(msg), self.inputs
        answered = inputs.answer_to(stamp_ns)
        if answered is not None:
            # the same odometry again (a lockstep resend): answer it the same way
            if self._active:
                self._cmd_pub.publish(answered)
            return
        from_odometry = self.settings.law.estimator.pose_source == 'odometry'
        inputs.take_odometry(Odometry(stamp_ns / conv.NANOSECONDS,
                                      MeasuredState(pose, twist.v), twist.omega,
                                      conv.pose_variance_from_odometry(msg),
                                      conv.twist_variance_from_odometry(msg)), stamp_ns,
                             pose_frame=conv.frame_of(msg) if from_odometry else None)
        self.tracker.observe_odometry(inputs.odometry)
        if self.settings.trigger == 'odometry':
            inputs.await_answer(self._now())
            self._try_cycle()

    def _on_reference_half(self, kind: str, msg) -> None:
        try:
            sample = self._assembler.add(kind, msg)
        except conv.MessageError as error:
            self._refuse_input('reference', error)
            return
        if sample is not None:
            self.inputs.add_reference(sample)
            if self.inputs.pending:
                self._try_cycle()

    def _on_localization(self, msg: PoseWithCovarianceStamped) -> None:
        try:
            pose = conv.pose_from_pose_with_covariance(msg)
        except conv.MessageError as error:
            self._refuse_input('localization', error)
            return
        self.inputs.take_frame('pose', conv.frame_of(msg))
        self.tracker.observe_fix(conv.header_stamp_nanoseconds(msg) / conv.NANOSECONDS, pose,
                                 conv.variance_from_pose_with_covariance(msg))

    def _on_path(self, msg: Path) -> None:
        span = conv.path_span_seconds(msg)
        was_cancelled = self.inputs.cancelled or self.inputs.end_time is None
        if span != (None, None) and not self.follows_path:
            self.inputs.take_frame('reference', conv.frame_of(msg))
            try:
                self.inputs.take_path(conv.points_from_path(msg))   # what mpc, rpp look at
            except conv.MessageError as error:
                self._refuse_input('the poses of reference/path', error)
                self.inputs.take_path(())
        elif not self.follows_path:
            self.inputs.take_path(())   # a cancel
        if self.inputs.take_span(span):
            if self.inputs.cancelled and not was_cancelled:
                self.get_logger().info('an empty Path: the trajectory is cancelled, '
                                       'ramping to rest')
        if self.inputs.pending:
            self._try_cycle()

    def _discover_latched_plan(self) -> None:
        if self._latched_plan is not None:
            return
        infos = self.get_publishers_info_by_topic(self._plan_sub.topic_name)
        if any(info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
               for info in infos):
            self._latched_plan = self.create_subscription(
                Path, 'plan', self.guard(self._on_plan), qos.LATCHED)

    def _on_plan(self, msg: Path) -> None:
        odometry = self.inputs.odometry
        try:
            points = conv.points_from_path(msg)
            event = self.plan.receive(points, self._now(), self.tracker.command.v,
                                      frame=conv.frame_of(msg),
                                      pose=odometry.state.pose if odometry else None,
                                      tolerance=self.settings.goal_tolerance)
        except (conv.MessageError, ValueError, ArithmeticError) as error:
            # a SampleError (a ValueError) names what is wrong; whatever else a Path can
            # make the numerics raise is refused the same way: a bad plan never ends the node
            self.get_logger().warn(f'ignoring the plan: {error}')
            return
        if event is not CANCELLED:
            # the same poses in another frame are another plan: take its frame either way
            self.inputs.take_frame('reference', conv.frame_of(msg))
        self._say(self.phases.received(event, len(points)))

    def _refuse_input(self, what: str, error: Exception) -> None:
        if what not in self._bad_inputs:
            self._bad_inputs.add(what)
            self.get_logger().warn(f'ignoring {what}: {error} (said once)')
