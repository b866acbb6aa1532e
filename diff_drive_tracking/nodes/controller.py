"""
controller: the paper's FF+FB tracking law (eqs. 9-16) as a ROS 2 node.

Odometry (``odom``) and the reference (``reference/odom``, ``reference/accel``, latched
``reference/path``; or a planner's ``plan`` with ``reference_source: path``) in, the command
on ``cmd_vel`` (Twist, or TwistStamped with ``cmd_vel_stamped``) out, with the views and
diagnostics of :mod:`.views`; every topic name is relative. The node is only ROS: what it
hears goes into :class:`~..core.inputs.Inputs`, each cycle is
:meth:`~..core.tracker.Tracker.step` (on a plan :meth:`~..core.plan.PlanPhases.cycle`), and
its parameters are the schema of :mod:`..core.parameters.controller`. ``trigger: timer``
runs a cycle per control period; ``odometry``, one per odometry message once its reference
is in (lockstep). The managed node is :mod:`.lifecycle_controller`.
"""

import time
from typing import Dict, Optional, Tuple

from geometry_msgs.msg import AccelStamped, PoseWithCovarianceStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry as OdometryMsg, Path
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy

from . import parameters
from . import qos
from .guarded import (entities, FailSafe, guard_clock, remove_since, subscribe_decoded,
                      warn_without_clock)
from .node_main import run
from .parameters import ParameterError
from .views import diagnostic_values, Views
from ..boundary import conversions as conv
from ..core.cycle import controller_cycle
from ..core.inputs import Inputs
from ..core.laws import MeasuredState
from ..core.model import Twist2D
from ..core.parameters.controller import plan_limits, Settings, settings_from, SPECS
from ..core.plan import CANCELLED, Phase, PlanFollower, PlanPhases
from ..core.supervision import CycleTimes, Overruns, Status
from ..core.tracker import Odometry, Tracker

PLAN_DISCOVERY = 0.2    # [s] wall time between looks for a transient-local plan publisher
UNPAIRED_LIMIT = 64     # reference halves waiting for their partner
STOP_ACK_TIMEOUT = 1.0  # [s] how long shutdown waits for the final zero to be delivered
NO_CLOCK_WARNING = 2.0  # [s] wall time without /clock (use_sim_time) before it is said
ODOMETRY_GATE_PERIOD = 0.1    # [s, wall] odometry trigger: look for the reference stream
WATCHDOG_PERIOD = 0.02  # [s] odometry trigger: the watchdog wakes at most this often ...
WATCHDOG_SHARE = 0.1    # ... and at least every tenth of input_timeout
WALL = ClockType.STEADY_TIME

__all__ = ['Controller', 'main', 'NO_CLOCK_WARNING', 'SPECS']


class Controller(FailSafe, Node):
    """
    The tracking controller node, configured and activated as it starts.

    It goes through the same lifecycle as the managed node
    (:class:`.lifecycle_controller.LifecycleController`): :meth:`configure` (validate the
    parameters, create the topics and timers), :meth:`activate` (track), :meth:`deactivate`
    (one zero, then quiet) and :meth:`cleanup`; this node runs the first two at once.
    """

    def __init__(self, **kwargs):
        super().__init__('controller', **kwargs)
        self._declare(check=True)
        self.configure()
        self.activate()

    def _declare(self, *, check: bool) -> None:
        """
        Declare the parameters and their callbacks; nothing is configured yet.

        :param check: refuse a bad value now (False: a managed node says it on configure)
        """
        self._values = parameters.declare(self, SPECS, check=check)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(lambda parameters: guard_clock(self))
        guard_clock(self)
        self.settings: Optional[Settings] = None
        self._failure: Optional[str] = None   # what a callback raised (see fail)
        self._active = False      # commands go out only while active
        self._before: Optional[Tuple[set, set, set]] = None   # entities before _build

    def configure(self) -> None:
        """Validate the parameters and build the controller; ParameterError if refused."""
        self._values = parameters.read(self, SPECS, self._values)
        self.settings = settings_from(self._values)
        self._failure = None     # configured again after a fault: a fresh start
        self._build()

    def activate(self) -> None:
        """Start tracking from a fresh law state."""
        self.tracker = Tracker(self.settings.law, self.tracker.period,
                               self.settings.input_timeout)
        self.inputs.answered, self.inputs.rested, self._status = None, False, None
        self._active = True

    def deactivate(self) -> None:
        """Send one zero and go quiet (the inputs are still heard)."""
        self._send_zero()
        self._active = False

    def cleanup(self) -> None:
        """Remove the topics and timers; the parameters stay."""
        self._teardown()
        self.settings = None

    def _build(self) -> None:
        """Create the tracking state, the topics and the timers from the settings."""
        self._before = entities(self)
        settings = self.settings
        period = 1.0 / settings.control_rate
        self.tracker = Tracker(settings.law, period, settings.input_timeout)
        self.inputs = Inputs()
        self._assembler = conv.ReferenceAssembler(UNPAIRED_LIMIT)
        self._status: Optional[Status] = None
        self._bad_inputs = set()
        self._cmd_type = TwistStamped if settings.cmd_vel_stamped else Twist
        self._cmd_pub = self.create_publisher(self._cmd_type, 'cmd_vel', 10)
        self._command_msg = self._cmd_type()   # filled anew each cycle (publish copies it)
        self.follows_path = self._values['reference_source'] == 'path'
        self.plan = PlanFollower(plan_limits(self._values), self._values['path.blend_time'])
        self.phases = PlanPhases(self.plan)
        self._subscribe()
        self.overruns = Overruns(period)
        self.cycle_times = CycleTimes()     # compute time per cycle, for /diagnostics
        # timer trigger: one cycle per period; odometry trigger: a watchdog, which need not
        # wake at a high control rate (1 kHz odometry would mean 1 kHz timer wake-ups): at
        # most every WATCHDOG_PERIOD, and within a tenth of the input timeout
        timer_period = period if settings.trigger == 'timer' else max(
            period, min(WATCHDOG_SHARE * settings.input_timeout, WATCHDOG_PERIOD))
        self.create_timer(timer_period, self.guard(self._on_timer))
        warn_without_clock(self, NO_CLOCK_WARNING, self.guard)
        self.views = Views(self, self.guard, self._values, self.inputs)
        self.create_timer(self._values['diagnostics_period'],
                          self.guard(self._diagnose))
        self.get_logger().info(
            f'law {settings.law.law.value}, trigger {settings.trigger}, '
            f'{settings.control_rate:g} Hz, input timeout {settings.input_timeout:g} s')

    def _subscribe(self) -> None:
        """Subscribe to the inputs the settings ask for."""
        sensor_qos = qos.sensor_input(self._values['odometry_reliability'])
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

    def _teardown(self) -> None:
        """Remove what _build created: topics, timers (a managed node's cleanup)."""
        remove_since(self, self._before)
        self._before = None

    @property
    def status(self) -> Optional[Status]:
        """Return what the last cycle did (None before the first cycle)."""
        return self._status

    @property
    def span(self) -> Tuple[Optional[float], Optional[float]]:
        """Return the reference's first and last stamp [s] from its Path (None: no Path)."""
        return self.inputs.start_time, self.inputs.end_time

    @property
    def frames(self) -> Dict[str, str]:
        """Return the frame_id of the pose and of the reference ('' while unknown)."""
        return dict(self.inputs.frames)

    @property
    def input_stamps(self) -> Tuple[Optional[float], Optional[float]]:
        """Return the stamps [s] of the latest valid odometry and reference (None if none)."""
        odometry = self.inputs.odometry
        return (odometry.stamp if odometry else None, self.inputs.latest_reference)

    def ready(self) -> bool:
        """Return whether the node is configured (its guarded callbacks run only then)."""
        return self.settings is not None

    def stop_safely(self) -> None:
        """Command zero after a fault, if commands go out (see :class:`.guarded.FailSafe`)."""
        if self._active and self.context.ok():
            self._send_zero()

    def _say(self, said) -> None:
        """Log what the core said (a :class:`~..core.plan.Said`), if anything."""
        # one call per level: rclpy refuses another severity from the same line
        if said is None:
            return
        if said.level == 'warn':
            self.get_logger().warn(said.text)
        elif said.level == 'info':
            self.get_logger().info(said.text)
        else:
            self.get_logger().debug(said.text)

    # --- inputs ---------------------------------------------------------------------------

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
        if inputs.answered is not None and inputs.answered[0] == stamp_ns:
            # the same odometry again (a lockstep resend): answer it the same way
            if self._active:
                self._cmd_pub.publish(inputs.answered[1])
            return
        if self.settings.law.estimator.pose_source == 'odometry':
            inputs.frames['pose'] = conv.frame_of(msg)
        inputs.take_odometry(Odometry(stamp_ns / conv.NANOSECONDS,
                                      MeasuredState(pose, twist.v), twist.omega,
                                      conv.pose_variance_from_odometry(msg),
                                      conv.twist_variance_from_odometry(msg)), stamp_ns)
        self.tracker.observe_odometry(inputs.odometry)
        if self.settings.trigger == 'odometry':
            if not inputs.pending:
                inputs.pending, inputs.pending_since = True, self._now()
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
        self.inputs.frames['pose'] = conv.frame_of(msg)
        self.tracker.observe_fix(conv.header_stamp_nanoseconds(msg) / conv.NANOSECONDS, pose,
                                 conv.variance_from_pose_with_covariance(msg))

    def _on_path(self, msg: Path) -> None:
        span = conv.path_span_seconds(msg)
        was_cancelled = self.inputs.cancelled or self.inputs.end_time is None
        if span != (None, None) and not self.follows_path:
            self.inputs.frames['reference'] = conv.frame_of(msg)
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
                                      tolerance=self._values['goal_tolerance'])
        except (conv.MessageError, ValueError, ArithmeticError) as error:
            # a SampleError (a ValueError) names what is wrong; whatever else a Path can
            # make the numerics raise is refused the same way: a bad plan never ends the node
            self.get_logger().warn(f'ignoring the plan: {error}')
            return
        if event is not CANCELLED:
            # the same poses in another frame are another plan: take its frame either way
            self.inputs.frames['reference'] = conv.frame_of(msg)
        self._say(self.phases.received(event, len(points)))

    def _refuse_input(self, what: str, error: Exception) -> None:
        if what not in self._bad_inputs:
            self._bad_inputs.add(what)
            self.get_logger().warn(f'ignoring {what}: {error} (said once)')

    # --- cycles ---------------------------------------------------------------------------

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds / conv.NANOSECONDS

    def _try_cycle(self) -> None:
        """Odometry trigger: run the cycle for the pending odometry once it can be answered."""
        now = self._now()
        if self.inputs.answerable(now, self.settings.input_timeout,
                                  follows_path=self.follows_path):
            self.inputs.pending = False
            self._cycle(dt=None, stamp_ns=self.inputs.odometry_ns, now=now)

    def _on_timer(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        now = now_ns / conv.NANOSECONDS
        if self.inputs.clock_start is None:
            self.inputs.clock_start = now
        if self.settings.trigger == 'timer':
            self._count_overruns(now)
            self._cycle(dt=self.tracker.period, stamp_ns=now_ns, now=now)
        elif self.inputs.pending:
            self._try_cycle()
        elif self.inputs.overdue(now, self.settings.input_timeout):
            # odometry trigger: a watchdog, since no odometry means no cycles
            self._cycle(dt=self.tracker.period, stamp_ns=now_ns, now=now)

    def _count_overruns(self, now: float) -> None:
        """Log, once a second, the control periods the timer missed (too high a rate)."""
        self.overruns.tick(now)
        missed = self.overruns.report(time.monotonic())
        if missed is not None:
            self.get_logger().warn(
                f'missed {missed[0]} of {missed[1]} control periods in the last '
                f'{self.overruns.report_period:g} s: {self.settings.control_rate:g} Hz is '
                'more than this machine keeps up with (docs/performance.md, "Control rate")')

    def _frames_differ(self) -> bool:
        """Return whether pose and reference are in different frames (said once a pair)."""
        if not self.inputs.frames_differ():
            return False
        key = f'frames {self.inputs.frames}'
        if key not in self._bad_inputs:
            self._bad_inputs.add(key)
            self.get_logger().error(self.inputs.frame_mismatch(
                self.settings.law.estimator.pose_source))
        return True

    def _cycle(self, *, dt: Optional[float], stamp_ns: int, now: float) -> None:
        """Run one control cycle at ``now`` [s] on the node clock (read once per cycle)."""
        if not self._active:
            return   # a managed node, not active: quiet
        began = time.perf_counter()
        try:
            self._compute_cycle(dt=dt, stamp_ns=stamp_ns, now=now)
        finally:
            self.cycle_times.add(time.perf_counter() - began)

    def _compute_cycle(self, *, dt: Optional[float], stamp_ns: int, now: float) -> None:
        inputs = self.inputs
        out, said = controller_cycle(self.tracker, inputs, self.phases, now, dt,
                                     follows_path=self.follows_path,
                                     frames_differ=self._frames_differ,
                                     tolerance=self._values['goal_tolerance'],
                                     once_at_rest=self.settings.trigger == 'timer')
        for line in said:
            self._say(line)
        answers = self.settings.trigger == 'odometry' and inputs.odometry_ns is not None
        if out is None:
            if answers:   # a lockstep simulator waits for an answer to every odometry message
                inputs.answered = (inputs.odometry_ns,
                                   self._publish_command(Twist2D(0.0, 0.0), stamp_ns))
            return
        self._report(out.status)
        msg = self._publish_command(out.command, stamp_ns)
        if answers:
            inputs.answered = (inputs.odometry_ns, msg)
        if out.error is not None:
            self.views.tracked(out, inputs, self.tracker.rmse, self.tracker.actuators)

    def _publish_command(self, command: Twist2D, stamp_ns: int):
        msg = self._command_msg
        conv.fill_command(msg, command, stamp_ns=stamp_ns,
                          frame_id=self.settings.base_frame_id)
        self._cmd_pub.publish(msg)
        return msg

    def _report(self, status: Status) -> None:
        if status is self._status:
            return
        self._status = status
        if status.commands_zero:
            self.get_logger().warn(f'{status.value}: commanding zero velocity')
        else:
            self.get_logger().info(status.value)

    def diagnostic_values(self) -> Dict[str, object]:
        """Return what /diagnostics reports: status, reason, RMSE, missed cycles, ages."""
        now = self._now()
        return diagnostic_values(now, self._status, self.tracker.rmse, self.inputs,
                                 active=self._active, law=self.settings.law.law.value,
                                 missed=self.overruns.total_missed,
                                 cycle_times=self.cycle_times,
                                 plan_followed=self.follows_path and
                                 self.phases.phase is not Phase.IDLE,
                                 actuators=self.tracker.actuators,
                                 identifying=self.tracker.identifier is not None,
                                 demand=self.tracker.demand.warning(now))

    def _diagnose(self) -> None:
        severity = self._status.severity if self._status is not None else 'warn'
        if severity == 'ok' and self.overruns.overloaded:
            severity = 'warn'   # too high a rate for this machine (docs/performance.md)
        values = self.diagnostic_values()
        message = values['reason']
        if values['reference_demand'] and severity == 'ok':
            severity, message = 'warn', f"{message}; {values['reference_demand']}"
        if self._active:
            self.views.diagnose(values, severity, message)
        else:
            self.views.diagnose(values, 'ok', 'inactive: commanding nothing')

    # --- parameters and shutdown ----------------------------------------------------------

    def _on_set_parameters(self, changes):
        try:
            return self._set_parameters(changes)
        except Exception as error:     # noqa: B902 a fault of the node, not of the value
            self.fail(error)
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


def main(args=None) -> int:
    """Run the controller node."""
    return run('controller', Controller, args, events=True)


if __name__ == '__main__':
    raise SystemExit(main())
