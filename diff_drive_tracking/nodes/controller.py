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

from geometry_msgs.msg import Twist, TwistStamped
from rclpy.duration import Duration
from rclpy.node import Node

from . import parameters
from .controller_inputs import ControllerInputs
from .guarded import entities, FailSafe, guard_clock, remove_since, warn_without_clock
from .node_main import run
from .parameters import ParameterError
from .views import diagnostic_values, Views
from ..boundary import conversions as conv
from ..core.cycle import controller_cycle
from ..core.inputs import Inputs
from ..core.model import Twist2D
from ..core.parameters.controller import Settings, settings_from, specs
from ..core.plan import Phase, PlanFollower, PlanPhases
from ..core.supervision import CycleTimes, Overruns, Status
from ..core.tracker import Tracker

UNPAIRED_LIMIT = 64     # reference halves waiting for their partner
STOP_ACK_TIMEOUT = 1.0  # [s] how long shutdown waits for the final zero to be delivered
NO_CLOCK_WARNING = 2.0  # [s] wall time without /clock (use_sim_time) before it is said
WATCHDOG_PERIOD = 0.02  # [s] odometry trigger: the watchdog wakes at most this often ...
WATCHDOG_SHARE = 0.1    # ... and at least every tenth of input_timeout

__all__ = ['Controller', 'main', 'NO_CLOCK_WARNING']


class Controller(FailSafe, ControllerInputs, Node):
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
        self._specs = specs()    # the laws registered now, each with its parameters
        self._values = parameters.declare(self, self._specs, check=check)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(lambda parameters: guard_clock(self))
        guard_clock(self)
        self.settings: Optional[Settings] = None
        self._failure: Optional[str] = None   # what a callback raised (see fail)
        self._active = False      # commands go out only while active
        self._before: Optional[Tuple[set, set, set]] = None   # entities before _build

    def configure(self) -> None:
        """Validate the parameters and build the controller; ParameterError if refused."""
        self._values = parameters.read(self, self._specs, self._values)
        self.settings = settings_from(self._values)
        self._failure = None     # configured again after a fault: a fresh start
        self._build()

    def activate(self) -> None:
        """Start tracking from a fresh law state."""
        self.tracker = Tracker(self.settings.law, self.tracker.period,
                               self.settings.input_timeout)
        self.inputs.restart()
        self._status = None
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
        self.follows_path = settings.follows_path
        self.plan = PlanFollower(settings.plan, settings.blend_time)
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
        self.views = Views(self, self.guard, settings.views, self.inputs)
        self.create_timer(settings.views.diagnostics_period, self.guard(self._diagnose))
        self.get_logger().info(
            f'law {settings.law.law.value}, trigger {settings.trigger}, '
            f'{settings.control_rate:g} Hz, input timeout {settings.input_timeout:g} s')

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

    # --- cycles ---------------------------------------------------------------------------

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds / conv.NANOSECONDS

    def _try_cycle(self) -> None:
        """Odometry trigger: run the cycle for the pending odometry once it can be answered."""
        now = self._now()
        if self.inputs.answer_now(now, self.settings.input_timeout,
                                  follows_path=self.follows_path):
            self._cycle(dt=None, stamp_ns=self.inputs.odometry_ns, now=now)

    def _on_timer(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        now = now_ns / conv.NANOSECONDS
        self.inputs.clock_read(now)
        if self.settings.trigger == 'timer':
            self._count_overruns(now)
            self._cycle(dt=self.tracker.period, stamp_ns=now_ns, now=now)
        elif self.inputs.pending:
            self._try_cycle()
        elif self.inputs.overdue(now, self.settings.input_timeout):
            # odometry trigger: a watchdog, since no odometry means no cycles
            self._cycle(dt=self.tracker.period, stamp_ns=now_ns, now=now)

    def _count_overruns(self, now: float) -> None:
        """Log, once a second of the node clock, the periods the timer missed (too high a rate)."""
        self.overruns.tick(now)
        missed = self.overruns.report(now)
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
                                     tolerance=self.settings.goal_tolerance,
                                     once_at_rest=self.settings.trigger == 'timer')
        for line in said:
            self._say(line)
        answers = self.settings.trigger == 'odometry' and inputs.odometry_ns is not None
        if out is None:
            if answers:   # a lockstep simulator waits for an answer to every odometry message
                inputs.answered_with(self._publish_command(Twist2D(0.0, 0.0), stamp_ns))
            return
        self._report(out.status)
        msg = self._publish_command(out.command, stamp_ns)
        if answers:
            inputs.answered_with(msg)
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
            values = parameters.updated(self._specs, self._values, changes)
            settings = settings_from(values)
        except ParameterError as error:
            return parameters.result(error)
        if self.settings is None:
            self._values = values   # a managed node, not configured: checked, kept
            return parameters.result(None)
        self._values, self.settings = values, settings
        # in force from the next cycle on; the tracker keeps what that cycle needs
        self.tracker.reconfigure(settings.law, settings.input_timeout)
        self.plan.limits = settings.plan          # from the next untimed plan on
        self.plan.blend_time = settings.blend_time
        return parameters.result(None)

    def stop(self) -> None:
        """Send a final zero command (called on shutdown, while the context is valid)."""
        if not self._active or self.settings is None:
            return   # a managed node that is not active sends nothing
        o = self.overruns
        if o.total_cycles:   # the timer trigger's count (ddt bench --soak reads it)
            self.get_logger().info(o.total_line())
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
