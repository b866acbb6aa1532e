"""
controller: the paper's FF+FB tracking law (eqs. 9-16) as a ROS 2 node.

Subscribes to the robot's odometry (``odom``) and the reference (``reference/odom``,
``reference/accel``, latched ``reference/path``), publishes the velocity command on
``cmd_vel`` (geometry_msgs/Twist, or TwistStamped when ``cmd_vel_stamped`` is true) and the
tracking error on ``tracking_error`` (std_msgs/Float64MultiArray, fields named in its
layout). All topic names are relative, so namespaces and ``-r`` remapping apply.

Two triggers: ``timer`` runs one cycle per control period on the node clock with the latest
inputs; ``odometry`` runs one cycle per odometry message, once a reference at or after its
stamp has arrived (used for lockstep simulation and for bases whose odometry sets the
pace). Inputs older than ``input_timeout``, missing, or holding NaN give zero velocity, and
the reason is logged once; so do odometry stamped before the Path's first pose (the
trajectory has not started), a reference stream without its Path (the trajectory is not
known), and a pose in another frame than the reference (``map`` odometry against an
``odom`` reference: nothing transforms one into the other here). After the Path's last
stamp the robot is ramped to rest, and an empty Path is a cancel: ramp to rest at once.
On shutdown a final zero is sent.

For RViz, Foxglove and PlotJuggler: ``tracking_error/pose`` (geometry_msgs/PoseStamped, the
error in the reference frame, every tracking cycle), ``driven_path`` (nav_msgs/Path, the last
``driven_path_length`` poses) and ``tracking_markers`` (visualization_msgs/MarkerArray: the
reference point tracked now and the error vector to it), both at ``visualization_rate``;
``/diagnostics`` (diagnostic_msgs/DiagnosticArray) every ``diagnostics_period``: the status
and its reason, the running RMSE, missed cycles and the input ages, OK, WARN or ERROR.

:class:`LifecycleController` (executable ``lifecycle_controller``) is the same controller as
a managed node: configure reads and validates the parameters and creates the topics,
activate starts tracking, deactivate sends a zero and goes quiet, cleanup removes the
topics, shutdown does both.
"""

from collections import deque
import math
from pathlib import Path as FilePath
import time
import traceback
from typing import Deque, Dict, Optional, Tuple

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import (AccelStamped, Point, PoseStamped, PoseWithCovarianceStamped,
                               Twist, TwistStamped)
from nav_msgs.msg import Odometry as OdometryMsg, Path
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.lifecycle import LifecycleNode, State, TransitionCallbackReturn
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from visualization_msgs.msg import Marker, MarkerArray

from . import parameters
from . import qos
from .node_main import run
from .parameters import ParameterError
from ..bags import bag
from ..boundary import conversions as conv
from ..core.laws import MeasuredState
from ..core.model import Pose2D, Twist2D
from ..core.parameters.controller import plan_limits, Settings, settings_from, SPECS
from ..core.plan import AT_GOAL, CANCELLED, CONTINUED, PlanFollower, SAME
from ..core.supervision import may_answer, Overruns, Status
from ..core.tracker import Odometry, Tracker
from ..core.trajectories import ReferenceSample

BACKWARD_JUMP = 1e-3    # [s] the clock going back by more than this clears the inputs
PLAN_DISCOVERY = 0.2    # [s] wall time between looks for a transient-local plan publisher
GOAL_SETTLE = 1.0       # [s] a plan is tracked this long past its end, then ramped to rest
REFERENCE_BUFFER = 64   # reference samples kept for reference_at (about 1 s at 50 Hz)
UNPAIRED_LIMIT = 64     # reference halves waiting for their partner
STOP_ACK_TIMEOUT = 1.0  # [s] how long shutdown waits for the final zero to be delivered
NO_CLOCK_WARNING = 2.0  # [s] wall time without /clock (use_sim_time) before it is said
ODOMETRY_GATE_PERIOD = 0.1    # [s, wall] odometry trigger: look for the reference stream
WATCHDOG_PERIOD = 0.02  # [s] odometry trigger: the watchdog wakes at most this often ...
WATCHDOG_SHARE = 0.1    # ... and at least every tenth of input_timeout


class Controller(Node):
    """The tracking controller node."""

    managed = False   # a LifecycleController builds itself on configure

    def __init__(self, **kwargs):
        super().__init__('controller', **kwargs)
        # a managed node declares what it is given and refuses bad values on configure
        self._values = parameters.declare(self, SPECS, check=not self.managed)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(lambda parameters: self._guard_clock())
        self._guard_clock()
        self.settings: Optional[Settings] = None
        self._failure: Optional[str] = None   # what a callback raised (see _fail)
        self._active = not self.managed   # commands go out (a managed node: once active)
        self._before: Optional[Tuple[set, set, set]] = None   # entities before _build
        if not self.managed:
            self.settings = settings_from(self._values)
            self._build()

    def _build(self) -> None:
        """Create the tracking state, the topics and the timers from the settings."""
        self._before = (set(self.publishers), set(self.subscriptions), set(self.timers))
        period = 1.0 / self.settings.control_rate
        self.tracker = Tracker(self.settings.law, period, self.settings.input_timeout)
        self._odometry: Optional[Odometry] = None
        self._odometry_ns: Optional[int] = None
        self._pending = False
        self._pending_since = 0.0
        self._clock_start: Optional[float] = None
        self._answered: Optional[Tuple[int, object]] = None
        self._references: Deque[ReferenceSample] = deque(maxlen=REFERENCE_BUFFER)
        self._assembler = conv.ReferenceAssembler(UNPAIRED_LIMIT)
        self._start_time: Optional[float] = None
        self._end_time: Optional[float] = None
        self._status: Optional[Status] = None
        self._bad_inputs = set()
        self._frames = {'pose': '', 'reference': ''}   # frame_id of each, '' if unknown

        self._cmd_type = TwistStamped if self.settings.cmd_vel_stamped else Twist
        self._cmd_pub = self.create_publisher(self._cmd_type, 'cmd_vel', 10)
        self._error_pub = self.create_publisher(Float64MultiArray, 'tracking_error', 10)
        # one message of each kind, filled anew each cycle (publish copies it out)
        self._command_msg = self._cmd_type()
        self._error_msg, self._error_dimension = Float64MultiArray(), MultiArrayDimension()
        sensor_qos = qos.sensor_input(self._values['odometry_reliability'])
        self.follows_path = self._values['reference_source'] == 'path'
        reference = [
            self._decoded(OdometryMsg, 'reference/odom',
                          lambda msg: self._on_reference_half('odom', msg)),
            self._decoded(AccelStamped, 'reference/accel',
                          lambda msg: self._on_reference_half('accel', msg))]
        self.create_subscription(Path, 'reference/path', self._while_configured(self._on_path),
                                 qos.LATCHED)
        if self.settings.trigger == 'odometry' and not self.follows_path:
            # each odometry message waits for its reference: hear odometry only once the
            # reference stream is matched, or a lockstep simulator, which starts when odom
            # has its subscribers, could send its first step before the reference of that
            # step can reach us (a volatile sample sent before matching is lost, and the
            # step then waited for the simulator's timeout)
            self._odometry_gate = self.create_timer(
                ODOMETRY_GATE_PERIOD, self._while_configured(
                    lambda: self._subscribe_odometry_when_matched(reference, sensor_qos)),
                clock=Clock(clock_type=ClockType.STEADY_TIME))
        else:
            self._decoded(OdometryMsg, 'odom', self._on_odometry, sensor_qos)
        self.plan = PlanFollower(plan_limits(self._values), self._values['path.blend_time'])
        self._phase = 'idle'     # path: idle | following | stopping
        self._said_at_goal = False   # the plan's end reached already: said once
        self._rested = False     # stream: at rest after the end, the final zero sent
        self._last_now: Optional[float] = None   # [s] the clock at the last cycle
        self._latched_plan = None
        if self.follows_path:
            # a volatile subscription hears every publisher; a transient-local one, added
            # once such a publisher shows up, gets the plan it sent before we were there
            # (asking for it from the start would warn of incompatible QoS with every
            # volatile planner); a plan heard twice changes nothing
            self._plan_sub = self.create_subscription(
                Path, 'plan', self._while_configured(self._on_plan), 10)
            self.create_timer(PLAN_DISCOVERY, self._while_configured(self._discover_latched_plan),
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        if self.settings.law.estimator.pose_source == 'localization':
            self.create_subscription(PoseWithCovarianceStamped, 'localization',
                                     self._while_configured(self._on_localization), sensor_qos)
        self.overruns = Overruns(period)
        # timer trigger: one cycle per period; odometry trigger: a watchdog, which need not
        # wake at a high control rate (1 kHz odometry would mean 1 kHz timer wake-ups): at
        # most every WATCHDOG_PERIOD, and within a tenth of the input timeout
        timer_period = period if self.settings.trigger == 'timer' else max(
            period, min(WATCHDOG_SHARE * self.settings.input_timeout, WATCHDOG_PERIOD))
        self.create_timer(timer_period, self._while_configured(self._on_timer))
        self._clock_checker = self.create_timer(
            NO_CLOCK_WARNING, self._while_configured(self._check_clock),
            clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._build_views()
        self.get_logger().info(
            f'law {self.settings.law.law.value}, trigger {self.settings.trigger}, '
            f'{self.settings.control_rate:g} Hz, input timeout {self.settings.input_timeout:g} s')

    def _build_views(self) -> None:
        """Create what RViz, Foxglove and PlotJuggler read, and /diagnostics."""
        self._error_pose_pub = self.create_publisher(PoseStamped, 'tracking_error/pose', 10)
        self._error_pose = PoseStamped()
        self._view: Optional[Tuple[int, Pose2D, float, float]] = None   # last tracked cycle
        self._viewed: Optional[int] = None                # stamp of the last one shown
        self._driven: Deque[PoseStamped] = deque(maxlen=self._values['driven_path_length'])
        if self._values['visualization_rate'] > 0.0:
            self._driven_pub = self.create_publisher(Path, 'driven_path', 1)
            self._markers_pub = self.create_publisher(MarkerArray, 'tracking_markers', 1)
            self.create_timer(1.0 / self._values['visualization_rate'],
                              self._while_configured(self._show))
        namespace = self.get_namespace().strip('/')
        self._marker_prefix = f'{namespace}/' if namespace else ''   # robot1/reference
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_timer(self._values['diagnostics_period'],
                          self._while_configured(self._diagnose))

    def _teardown(self) -> None:
        """Remove what _build created: topics, timers (a managed node's cleanup)."""
        if self._before is None:
            return
        publishers, subscriptions, timers = self._before
        for publisher in [p for p in self.publishers if p not in publishers]:
            self.destroy_publisher(publisher)
        for subscription in [s for s in self.subscriptions if s not in subscriptions]:
            self.destroy_subscription(subscription)
        for timer in [t for t in self.timers if t not in timers]:
            self.destroy_timer(timer)
        self._before = None

    @property
    def status(self) -> Optional[Status]:
        """Return what the last cycle did (None before the first cycle)."""
        return self._status

    @property
    def span(self) -> Tuple[Optional[float], Optional[float]]:
        """Return the reference's first and last stamp [s] from its Path (None: no Path)."""
        return self._start_time, self._end_time

    @property
    def frames(self) -> Dict[str, str]:
        """Return the frame_id of the pose and of the reference ('' while unknown)."""
        return dict(self._frames)

    @property
    def input_stamps(self) -> Tuple[Optional[float], Optional[float]]:
        """Return the stamps [s] of the latest valid odometry and reference (None if none)."""
        return (self._odometry.stamp if self._odometry else None,
                self._references[-1].t if self._references else None)

    def _while_configured(self, callback):
        """
        Return ``callback``, made to do nothing while the node has no settings or failed.

        A managed node's cleanup destroys its subscriptions and timers, yet rclpy's
        EventsExecutor may still run a callback of theirs for an event queued before: with
        the settings gone it would raise and end the executor, and the node would answer
        no lifecycle service any more.

        An exception out of the callback is a fault of this node (see :meth:`_fail`): the
        robot is stopped, not left driving on the last command of a dead process.
        """
        def guarded(*args) -> None:
            if self.settings is None or self.failed:
                return
            try:
                callback(*args)
            except Exception as error:     # noqa: B902 the one place every fault ends
                self._fail(error)
        return guarded

    def _guard_clock(self) -> None:
        """
        Refuse a /clock message that rclpy's time source cannot take (negative seconds).

        rclpy's own /clock callback (there with use_sim_time) raises on a time before 1970,
        and that would end the executor: the message is dropped and said once instead.
        Called again after every parameter change, since use_sim_time set at run time makes
        rclpy subscribe to /clock anew.
        """
        clock = next((s for s in self.subscriptions if s.topic_name == '/clock'), None)
        if clock is None or getattr(clock.callback, 'refuses_negative_time', False):
            return
        take = clock.callback

        def guarded(msg) -> None:
            if msg.clock.sec >= 0:
                take(msg)
            elif not self._clock_refused:
                self._clock_refused = True
                self.get_logger().warn(f'ignoring /clock at {msg.clock.sec} s: a time before '
                                       '1970 is no ROS time (said once)')

        guarded.refuses_negative_time = True
        self._clock_refused = False
        clock.callback = guarded

    @property
    def failed(self) -> bool:
        """Return whether a callback raised: the node sent its zero and does nothing more."""
        return self._failure is not None

    def _fail(self, error: Exception) -> None:
        """
        Stop the robot after ``error`` escaped a callback: one error line, then a zero.

        The node then runs no callback of its own any more; :func:`.node_main.run` sees
        :attr:`failed` and ends the process with status 1, so that a supervisor (a launch
        file's respawn, systemd) can start it again. A base without a command timeout stays
        at rest on the zero instead of driving on with the last command.
        """
        frame = traceback.extract_tb(error.__traceback__)[-1]
        where = f'{FilePath(frame.filename).name}:{frame.lineno}'
        self._failure = f'{type(error).__name__}: {error} (at {where})'
        self.get_logger().error(f'internal error, {self._failure}: commanding zero and '
                                'stopping the controller')
        if self._active and self.context.ok():
            self._send_zero()

    # --- inputs ---------------------------------------------------------------------------

    def _decoded(self, msg_type, topic: str, handler, qos_profile=10):
        """
        Subscribe to ``topic`` as bytes and decode them with the bags' (rosbags') decoder.

        The same message, in the same attribute names, a good deal faster than rclpy's
        message objects (the odometry and the reference come every cycle); bytes that do
        not decode are refused like a NaN. Return the subscription.
        """
        name = bag.type_name(msg_type)

        def take(data: bytes) -> None:
            try:
                msg = bag.deserialize(data, name, topic)
            except bag.BagError as error:
                self._refuse_input(topic, error)
                return
            handler(msg)

        return self.create_subscription(msg_type, topic, self._while_configured(take),
                                        qos_profile, raw=True)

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
        stamp_ns = conv.header_stamp_nanoseconds(msg)
        if self._answered is not None and self._answered[0] == stamp_ns:
            # the same odometry again (a lockstep resend): answer it the same way
            if self._active:
                self._cmd_pub.publish(self._answered[1])
            return
        if self.settings.law.estimator.pose_source == 'odometry':
            self._frames['pose'] = conv.frame_of(msg)
        self._odometry_ns = stamp_ns
        self._odometry = Odometry(stamp_ns / conv.NANOSECONDS, MeasuredState(pose, twist.v),
                                  twist.omega, conv.pose_variance_from_odometry(msg),
                                  conv.twist_variance_from_odometry(msg))
        self.tracker.observe_odometry(self._odometry)
        if self.settings.trigger == 'odometry':
            if not self._pending:
                self._pending, self._pending_since = True, self._now()
            self._try_cycle()

    def _on_reference_half(self, kind: str, msg) -> None:
        try:
            sample = self._assembler.add(kind, msg)
        except conv.MessageError as error:
            self._refuse_input('reference', error)
            return
        if sample is None:
            return
        if not self._references or sample.t > self._references[-1].t:
            self._references.append(sample)
        if self._pending:
            self._try_cycle()

    def _on_localization(self, msg: PoseWithCovarianceStamped) -> None:
        try:
            pose = conv.pose_from_pose_with_covariance(msg)
        except conv.MessageError as error:
            self._refuse_input('localization', error)
            return
        self._frames['pose'] = conv.frame_of(msg)
        self.tracker.observe_fix(conv.header_stamp_nanoseconds(msg) / conv.NANOSECONDS, pose,
                                 conv.variance_from_pose_with_covariance(msg))

    def _on_path(self, msg: Path) -> None:
        span = conv.path_span_seconds(msg)
        if span == (None, None):
            # an empty Path cancels: every stamp lies past its end, so the robot is ramped
            # to rest (its end time must not just be forgotten)
            if self._end_time not in (None, -math.inf):
                self.get_logger().info('an empty Path: the trajectory is cancelled, '
                                       'ramping to rest')
            span = (-math.inf, -math.inf)
        elif self.follows_path is False:
            self._frames['reference'] = conv.frame_of(msg)
        if span != (self._start_time, self._end_time):
            self._rested = False     # a new trajectory: commands again
        self._start_time, self._end_time = span
        if self._pending:
            self._try_cycle()

    def _discover_latched_plan(self) -> None:
        if self._latched_plan is not None:
            return
        infos = self.get_publishers_info_by_topic(self._plan_sub.topic_name)
        if any(info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
               for info in infos):
            self._latched_plan = self.create_subscription(
                Path, 'plan', self._while_configured(self._on_plan), qos.LATCHED)

    def _on_plan(self, msg: Path) -> None:
        pose = self._odometry.state.pose if self._odometry is not None else None
        try:
            points = conv.points_from_path(msg)
            event = self.plan.receive(points, self._now(), self.tracker.command.v,
                                      frame=conv.frame_of(msg), pose=pose,
                                      tolerance=self._values['goal_tolerance'])
        except (conv.MessageError, ValueError, ArithmeticError) as error:
            # a SampleError (a ValueError) names what is wrong; whatever else a Path can
            # make the numerics raise is refused the same way: a bad plan never ends the node
            self.get_logger().warn(f'ignoring the plan: {error}')
            return
        if event is not CANCELLED:
            # the same poses in another frame are another plan: take its frame either way
            self._frames['reference'] = conv.frame_of(msg)
        if event is SAME:
            return
        if event is AT_GOAL:
            if not self._said_at_goal:      # a replanner sends such pieces every second
                self._said_at_goal = True
                self.get_logger().info(f'{event} ({len(points)} poses; said once)')
            return
        self._said_at_goal = False
        # a replanner continues the plan every second or faster: that is no news
        say = self.get_logger().debug if event is CONTINUED else self.get_logger().info
        say(f'{event} ({len(points)} poses)')
        self._phase = 'stopping' if event is CANCELLED else 'following'

    def _refuse_input(self, what: str, error: Exception) -> None:
        if what not in self._bad_inputs:
            self._bad_inputs.add(what)
            self.get_logger().warn(f'ignoring {what}: {error} (said once)')

    # --- cycles ---------------------------------------------------------------------------

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds / conv.NANOSECONDS

    def _try_cycle(self) -> None:
        """
        Odometry trigger: run the cycle for the pending odometry once it can be answered.

        See :func:`..core.supervision.may_answer`; the waiting time is counted on the node
        clock, which in lockstep stands still while the loop waits.
        """
        latest = self._references[-1].t if self._references else None
        if self.follows_path:
            # the plan is known in full (or not at all): nothing to wait for
            latest = math.inf
        elif self._end_time is None:
            latest = None    # a stream is tracked only with its Path: wait for it too
        now = self._now()
        if may_answer(self._odometry.stamp, latest, now - self._pending_since,
                      self.settings.input_timeout, self._start_time, self._end_time):
            self._pending = False
            self._cycle(dt=None, stamp_ns=self._odometry_ns, now=now)

    def _on_timer(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        now = now_ns / conv.NANOSECONDS
        if self._clock_start is None:
            self._clock_start = now
        if self.settings.trigger == 'timer':
            self._count_overruns(now)
            self._cycle(dt=self.tracker.period, stamp_ns=now_ns, now=now)
        elif self._pending:
            self._try_cycle()
        elif self._odometry_overdue(now):
            # odometry trigger: a watchdog, since no odometry means no cycles
            self._cycle(dt=self.tracker.period, stamp_ns=now_ns, now=now)

    def _check_clock(self) -> None:
        """Say once when use_sim_time is on and no /clock has come (no cycle ever runs)."""
        if self.get_clock().now().nanoseconds == 0:
            self.get_logger().warn(
                f'use_sim_time is true and no /clock came in {NO_CLOCK_WARNING:g} s: no '
                'cycle runs and nothing is commanded until the clock does (a base must stop '
                'on its own command timeout)')
        self._clock_checker.cancel()

    def _count_overruns(self, now: float) -> None:
        """Log, once a second, the control periods the timer missed (too high a rate)."""
        self.overruns.tick(now)
        missed = self.overruns.report(time.monotonic())
        if missed is not None:
            self.get_logger().warn(
                f'missed {missed[0]} of {missed[1]} control periods in the last '
                f'{self.overruns.report_period:g} s: {self.settings.control_rate:g} Hz is '
                'more than this machine keeps up with (docs/performance.md, "Control rate")')

    def _odometry_overdue(self, now: float) -> bool:
        """
        Return whether odometry is missing or stale for longer than input_timeout.

        Missing counts from the first clock reading, so that a zero from this watchdog is
        never stamped with the lockstep simulator's first step, which it would take for an
        answer.
        """
        last = self._odometry.stamp if self._odometry is not None else self._clock_start
        return now - last > self.settings.input_timeout

    def _path_cycle(self, dt: Optional[float], now: float):
        """Run one cycle on the followed plan at ``now``; return its output, None when idle."""
        if self._phase == 'idle':
            return None
        if self._phase == 'stopping':
            # cancelled: ramp to rest as at the end of a trajectory
            out = self.tracker.step(now, self._odometry, [], -math.inf, dt=dt,
                                    reference_fn=self.plan.sample)
            if out.command == (0.0, 0.0):
                self.get_logger().info('at rest after the cancel')
                self._phase = 'idle'
            return out
        start, end = self.plan.span
        out = self.tracker.step(now, self._odometry, [], end + GOAL_SETTLE, dt=dt,
                                start_time=start, reference_fn=self.plan.sample)
        if out.status is Status.FINISHED and out.command == (0.0, 0.0):
            self._say_goal()
        return out

    def _say_goal(self) -> None:
        """At rest after the plan: log the final error once; then publish nothing."""
        state = self._odometry.state
        error = self.plan.distance_to_goal(state.pose)
        tolerance = self._values['goal_tolerance']
        # the command has come to rest: whether the goal is reached is where it stopped
        if error <= tolerance:
            self.get_logger().info(f'goal reached: at rest {error:.3f} m from the last pose '
                                   f'(goal_tolerance {tolerance:g} m)')
        else:
            self.get_logger().warn(f'stopped {error:.3f} m from the last pose, beyond '
                                   f'goal_tolerance {tolerance:g} m')
        self.plan.clear()
        self._phase = 'idle'

    def _clear_on_time_jump(self, now: float) -> None:
        """Void every input when the clock jumps back (a /clock reset, an NTP step)."""
        if self._last_now is not None and now < self._last_now - BACKWARD_JUMP:
            self.get_logger().warn(f'the clock jumped back by {self._last_now - now:.3f} s: '
                                   'dropping odometry and reference, commanding zero')
            self._odometry, self._odometry_ns, self._answered = None, None, None
            self._references.clear()
            self.tracker.memory, self.tracker.last_stamp = None, None
            self.tracker.commands.clear()   # they are kept in the order of their times
        self._last_now = now

    def _held(self) -> Optional[Status]:
        """Return why the inputs cannot be tracked whatever their stamps, None if they can."""
        return Status.FRAME_MISMATCH if self._frames_differ() else None

    def _frames_differ(self) -> bool:
        pose, reference = self._frames['pose'], self._frames['reference']
        if not conv.frames_differ(pose, reference):
            return False
        key = f'frames {pose} {reference}'
        if key not in self._bad_inputs:
            self._bad_inputs.add(key)
            source = self.settings.law.estimator.pose_source
            self.get_logger().error(
                f'the pose ({source}) is in frame {pose!r}, the reference in {reference!r}: '
                'refusing to track (give both in one frame: the frame_id parameter of '
                'the trajectory publisher, a plan in the frame of the odometry, or '
                'pose_source localization for a map-frame plan)')
        return True

    def _cycle(self, *, dt: Optional[float], stamp_ns: int, now: float) -> None:
        """Run one control cycle at ``now`` [s] on the node clock (read once per cycle)."""
        if not self._active:
            return   # a managed node, not active: quiet
        self._clear_on_time_jump(now)
        idle = self.follows_path and self._phase == 'idle'
        held = None if idle else self._held()
        if held is not None:
            out = self.tracker.hold(now, held)
        elif self.follows_path:
            out = self._path_cycle(dt, now)
            if out is None:
                if self.settings.trigger == 'odometry' and self._odometry_ns is not None:
                    # a lockstep simulator waits for an answer to every odometry message
                    self._answered = (self._odometry_ns, self._publish_command(
                        Twist2D(0.0, 0.0), stamp_ns))
                return  # idle: one zero was sent when it stopped; nothing more
        else:
            out = self.tracker.step(now, self._odometry, self._references,
                                    self._end_time, dt=dt, start_time=self._start_time,
                                    trajectory_known=self._end_time is not None)
            at_rest = out.status is Status.FINISHED and out.command == (0.0, 0.0)
            if at_rest and self.settings.trigger == 'timer':
                if self._rested:
                    return   # after the end, at rest: one zero was sent, nothing more
                self._rested = True
        self._report(out.status)
        msg = self._publish_command(out.command, stamp_ns)
        if self.settings.trigger == 'odometry' and self._odometry_ns is not None:
            self._answered = (self._odometry_ns, msg)
        if out.error is not None:
            # each filled and published for a listener only (with none it would go nowhere)
            e = out.error
            if self._error_pub.get_subscription_count():
                rmse = self.tracker.rmse
                conv.fill_tracking_error(self._error_msg, self._error_dimension, {
                    'stamp': self._odometry.stamp, 'error_x': e.x, 'error_y': e.y,
                    'error_heading': e.heading, 'error_along': e.along,
                    'error_cross': e.cross, 'rmse_x': rmse.rmse_x, 'rmse_y': rmse.rmse_y,
                    'samples': rmse.samples})
                self._error_pub.publish(self._error_msg)
            if self._error_pose_pub.get_subscription_count():
                frame = self._frames['reference'] or self._frames['pose'] or 'odom'
                conv.fill_error_pose(self._error_pose, stamp_ns=self._odometry_ns,
                                     frame_id=frame, error_x=e.x, error_y=e.y,
                                     error_heading=e.heading)
                self._error_pose_pub.publish(self._error_pose)
            self._view = (self._odometry_ns, self._odometry.state.pose, out.reference.x,
                          out.reference.y)

    def _publish_command(self, command: Twist2D, stamp_ns: int):
        msg = self._command_msg
        conv.fill_command(msg, command, stamp_ns=stamp_ns,
                          frame_id=self.settings.base_frame_id)
        self._cmd_pub.publish(msg)
        return msg

    # --- what the standard tools show ----------------------------------------------------

    def _show(self) -> None:
        """Publish the driven path and the markers of the last tracked cycle, if it is new."""
        if not self._active or self._view is None or self._view[0] == self._viewed:
            return
        stamp_ns, pose, reference_x, reference_y = self._view
        self._viewed = stamp_ns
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
                                   namespace=self._marker_prefix,
                                   robot=pose, reference_x=reference_x,
                                   reference_y=reference_y)
        self._markers_pub.publish(MarkerArray(markers=[reference, error]))

    def diagnostic_values(self) -> Dict[str, object]:
        """Return what /diagnostics reports: status, reason, RMSE, missed cycles, ages."""
        now = self._now()
        odometry, reference = self.input_stamps
        status = self._status
        rmse = self.tracker.rmse
        values = {
            'status': status.name if status else 'NO_CYCLE',
            'reason': status.value if status else 'no control cycle has run yet',
            'active': self._active, 'law': self.settings.law.law.value,
            'rmse_x': rmse.rmse_x, 'rmse_y': rmse.rmse_y, 'rmse_samples': rmse.samples,
            'missed_cycles': self.overruns.total_missed,
            'odometry_age': now - odometry if odometry is not None else math.inf,
            'reference_age': (0.0 if self.follows_path and self._phase != 'idle' else
                              now - reference if reference is not None else math.inf),
            'pose_frame': self._frames['pose'], 'reference_frame': self._frames['reference'],
        }
        if self._view is not None:
            values['last_tracked_stamp'] = self._view[0] / conv.NANOSECONDS
        return values

    def _diagnose(self) -> None:
        severity = self._status.severity if self._status is not None else 'warn'
        if severity == 'ok' and self.overruns.overloaded:
            severity = 'warn'   # too high a rate for this machine (docs/performance.md)
        values = self.diagnostic_values()
        array, status = DiagnosticArray(), DiagnosticStatus()
        name = self.get_fully_qualified_name().lstrip('/')
        message = values['reason'] if self._active else 'inactive: commanding nothing'
        conv.fill_diagnostics(array, status, KeyValue,
                              stamp_ns=self.get_clock().now().nanoseconds,
                              name=f'{name}: tracking', hardware_id=name,
                              severity=severity if self._active else 'ok', message=message,
                              values=values)
        self._diagnostics_pub.publish(array)

    def _report(self, status: Status) -> None:
        if status is self._status:
            return
        self._status = status
        if status.commands_zero:
            self.get_logger().warn(f'{status.value}: commanding zero velocity')
        else:
            self.get_logger().info(status.value)

    # --- parameters and shutdown ----------------------------------------------------------

    def _on_set_parameters(self, changes):
        try:
            return self._set_parameters(changes)
        except Exception as error:     # noqa: B902 a fault of the node, not of the value
            self._fail(error)
            return parameters.result(error)

    def _set_parameters(self, changes):
        try:
            values = parameters.updated(SPECS, self._values, changes)
            settings = settings_from(values)
        except ParameterError as error:
            return parameters.result(error)
        if self.settings is None:
            self._values = values   # a managed node, not configured: checked, kept
            return parameters.result(None)
        self._values, self.settings = values, settings
        # in force from the next cycle on; the tracker keeps what that cycle needs
        self.tracker.reconfigure(settings.law, settings.input_timeout)
        self.plan.limits = plan_limits(values)          # from the next untimed plan on
        self.plan.blend_time = values['path.blend_time']
        return parameters.result(None)

    def stop(self) -> None:
        """Send a final zero command (called on shutdown, while the context is valid)."""
        if not self._active or self.settings is None:
            return   # a managed node that is not active sends nothing
        o = self.overruns
        if o.total_missed:
            self.get_logger().info(f'missed {o.total_missed} of {o.total_missed + o.total_cycles}'
                                   ' control periods in all')
        if self.context.ok():
            self._send_zero()

    def _send_zero(self) -> None:
        """Publish a zero command and wait until it is delivered (bounded)."""
        self._publish_command(Twist2D(0.0, 0.0), self.get_clock().now().nanoseconds)
        self._cmd_pub.wait_for_all_acked(Duration(seconds=STOP_ACK_TIMEOUT))


class LifecycleController(Controller, LifecycleNode):
    """
    The controller as a managed node, brought up the way Nav2 brings up its servers.

    - configure: read and validate the parameters (a refused value fails the transition and
      says why), create the subscriptions, publishers and timers;
    - activate: track; the law starts afresh from the measured state;
    - deactivate: one zero command, then quiet (inputs are still heard);
    - cleanup: remove the topics and timers (back to unconfigured);
    - shutdown: a zero if active, then as cleanup.
    """

    managed = True

    def on_configure(self, state: State) -> TransitionCallbackReturn:
        """Read and validate the parameters; build the controller."""
        try:
            self._values = parameters.read(self, SPECS, self._values)
            self.settings = settings_from(self._values)
        except ParameterError as error:
            self.get_logger().error(f'configure refused: {error}')
            return TransitionCallbackReturn.FAILURE
        self._failure = None     # configured again after a fault: a fresh start
        self._build()
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: State) -> TransitionCallbackReturn:
        """Start tracking from a fresh law state."""
        self.tracker = Tracker(self.settings.law, self.tracker.period,
                               self.settings.input_timeout)
        self._answered, self._status, self._rested = None, None, False
        self._active = True
        self.get_logger().info('active: tracking')
        return super().on_activate(state)

    def on_deactivate(self, state: State) -> TransitionCallbackReturn:
        """Send one zero and go quiet."""
        self._send_zero()
        self._active = False
        self.get_logger().info('inactive: one zero sent, commanding nothing')
        return super().on_deactivate(state)

    def on_cleanup(self, state: State) -> TransitionCallbackReturn:
        """Remove the topics and timers; the parameters stay."""
        self._teardown()
        self.settings = None
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: State) -> TransitionCallbackReturn:
        """Send a zero if active; then remove everything."""
        if self._active:
            self._send_zero()
            self._active = False
        self._teardown()
        self.settings = None
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state: State) -> TransitionCallbackReturn:
        """Stop commanding and go back to unconfigured."""
        return self.on_shutdown(state)

    def destroy_node(self) -> None:
        """
        Destroy the node together with its lifecycle services.

        rclpy's LifecycleNode leaves its state machine to the garbage collector, and with it
        the lifecycle services and the node on the graph: a managed controller destroyed in
        a script was still found under ``controller/get_state`` and answered nothing.
        """
        self._state_machine.destroy_when_not_in_use()
        super().destroy_node()


def main(args=None) -> int:
    """Run the controller node."""
    return run('controller', Controller, args, events=True)


def lifecycle_main(args=None) -> int:
    """Run the controller as a managed (lifecycle) node."""
    return run('lifecycle_controller', LifecycleController, args, events=True)


if __name__ == '__main__':
    raise SystemExit(main())
