"""
simulator: a simulated differential-drive base standing in for a real one.

Subscribes to ``cmd_vel`` (Twist, or TwistStamped with ``cmd_vel_stamped``) and moves the
true robot with the core's :class:`~..core.robot.SimulatedRobot`: by default the kinematic
base (exact arcs of eq. 1, wheel mapping and limits of eqs. 2-5, the actuators' lag, dead
time and acceleration limit, the scenario's disturbances and model uncertainty), or with
``physics.engine: mujoco`` a body with mass on tyres behind wheel servos
(:mod:`..core.physics`). Publishes

- ``odom`` (nav_msgs/Odometry, ``odom`` -> ``base_link``, twist in the body frame,
  covariance from the noise levels): what the robot's odometry reports: the truth with the
  seeded noise, or wheel-encoder odometry dead-reckoned with the nominal geometry, stamped
  on the base's clock and delivered after its latency and jitter;
- ``ground_truth`` (nav_msgs/Odometry): the noise-free true state, stamped with the instant
  it describes;
- ``joint_states`` (sensor_msgs/JointState) with every odometry sample: the wheels' angles
  and rates, and with the physics engine their servos' torques (``effort``);
- ``localization`` (geometry_msgs/PoseWithCovarianceStamped) when the scenario has a
  localization source: the true pose plus noise, at its rate, after its latency;
- ``/clock`` in lockstep mode.

Modes:

- real time (default): integrates on a timer at ``physics_rate`` on the node clock and
  samples odometry at ``odom_rate``; a command older than ``cmd_timeout`` stops the robot.
  With ``start_wait_for`` (node names) it starts only once each of them subscribes to
  ``odom`` (a recorder that must hear the run from its first message).
- lockstep (``lockstep: true``): the simulator owns time. Once ``odom`` has had
  ``lockstep_subscribers`` and /clock ``lockstep_clock_subscribers`` subscribers for
  ``lockstep_settle``, it publishes /clock at the arrival of the odometry of t_k (t_k
  itself on an ideal base) and that odometry, waits for the command stamped like it (so
  ``cmd_vel_stamped`` must be true), and goes on to the next: deterministic and as fast as
  the loop answers. Until the answer comes the step is re-sent every ``resend_period``
  (wall time), and after ``lockstep_timeout`` the step is taken with zero velocity, as a
  command timeout would. After ``lockstep_max_timeouts`` such steps in a row the run has
  stalled: the node says so and ends (:attr:`Simulator.failure`, exit status 1).

``~/reset`` (std_srvs/Trigger) puts the robot back at its initial state and restarts the
disturbance schedule and the noise generators.

A fleet: with ``robots`` (namespaces, e.g. ``[robot1, robot2, robot3]``) the node hosts one
base per namespace, each on its own topics (``robot1/odom``, ``robot1/cmd_vel``, ...), from
its own scenario (``robot_scenarios``, else ``scenario``). In lockstep the fleet shares one
/clock and steps together: step k goes out to every robot, and the clock moves on once
every robot's controller has answered it (at most after ``lockstep_timeout``, that robot
with zero velocity). Each robot's run is then the run it has alone, as long as the robots'
odometry arrives at the same instant of each step (the same odometry latency; else the
shared clock follows the latest).
"""

from dataclasses import replace
import time
from typing import Dict, List, Optional

from geometry_msgs.msg import Twist, TwistStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from std_srvs.srv import Trigger

from . import parameters
from .node_main import run
from .parameters import ParameterError
from .simulated_base import Base
from ..boundary import conversions as conv
from ..boundary.scenario_file import load_scenario
from ..core.model import Pose2D, Twist2D
from ..core.parameters import simulator as simulator_parameters
from ..core.parameters.simulator import Settings, SPECS
from ..core.physics import mujoco_version
from ..core.robot import PoseFix, SimulatedRobot

SAME_INSTANT = 1e-9   # [s] a sample of step k describes k periods within this


def fleet_settings(values: Dict) -> List[Settings]:
    """Return the settings of each hosted base, a scenario's robot where one is named."""
    return simulator_parameters.fleet_settings(values, load_scenario)


def engine_text(physics) -> str:
    """Return what moves the base, in a few words for the start-up line."""
    if not physics.physical:
        return 'kinematic base'
    return f'MuJoCo {mujoco_version()} base ({physics.model})'


class Simulator(Node):
    """The simulated base (or a fleet of them)."""

    def __init__(self, **kwargs):
        super().__init__('simulator', **kwargs)
        self._values = parameters.declare(self, SPECS)
        fleet = fleet_settings(self._values)
        self.settings = fleet[0]
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.lockstep = self._values['lockstep']
        if self.lockstep and not self._values['cmd_vel_stamped']:
            msg = ("parameter 'lockstep' needs cmd_vel_stamped: true (the stamp says which "
                   'step a command answers)')
            raise ParameterError(msg)
        if self.lockstep and any(f.robot.odometry.clock_offset > 0.0 for f in fleet):
            msg = ('a base clock ahead of the controller (clock_offset > 0) cannot run in '
                   'lockstep: its odometry would come from the future; use real time')
            raise ParameterError(msg)
        self._period_ns = conv.seconds_to_nanoseconds(1.0 / self.settings.odom_rate)
        self.finished = False
        self.failure: Optional[str] = None   # why a lockstep run stalled, once it has
        self._time_offset_ns = 0     # lockstep: time before the last reset
        self._bad_command = False
        cmd_type = TwistStamped if self._values['cmd_vel_stamped'] else Twist
        namespaces = list(self._values['robots']) or ['']
        for namespace in namespaces:
            self._check_namespace(namespace)
        self.bases = [Base(self, namespace, settings, cmd_type)
                      for namespace, settings in zip(namespaces, fleet)]
        steps = [b.steps for b in self.bases]
        self._steps = None if None in steps else max(steps)
        self._clock_msg = ClockMsg()
        self._reset_state()
        self.create_service(Trigger, '~/reset', self._on_reset)
        if self.lockstep:
            self._clock_pub = self.create_publisher(
                ClockMsg, '/clock', QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
            self._wall = Clock(clock_type=ClockType.STEADY_TIME)
            self.create_timer(0.05, self._on_lockstep_watchdog, clock=self._wall)
            self._start_ns = conv.seconds_to_nanoseconds(self._values['clock_start'])
            self._audience_since: Optional[float] = None
        else:
            self.create_timer(1.0 / (self.settings.odom_rate * self.settings.robot.substeps),
                              self._on_physics_timer)
        fleet_text = (f'{len(self.bases)} robots ({", ".join(namespaces)}), '
                      if self._values['robots'] else '')
        self.get_logger().info(
            f'{"lockstep" if self.lockstep else "real time"}, {fleet_text}'
            f'{engine_text(self.settings.robot.physics)}, odometry at '
            f'{self.settings.odom_rate:g} Hz, {self.settings.robot.substeps} integration '
            f'steps each, {len(self.settings.robot.schedule.events)} scheduled disturbances'
            + (f'; waits for {", ".join(self._values["start_wait_for"])} on odom to start'
               if self._values['start_wait_for'] and not self.lockstep else ''))

    def _check_namespace(self, namespace: str) -> None:
        try:
            self.resolve_topic_name(f'{namespace}/odom' if namespace else 'odom')
        except RuntimeError as error:   # rclpy's RCLError for a name rcl cannot expand
            reason = str(error).split(', at /')[0].replace('failed to resolve name: ', '')
            raise ParameterError(f"parameter 'robots': {namespace!r} is no namespace: "
                                 f'{reason}') from None

    # --- state ----------------------------------------------------------------------------

    def _reset_state(self) -> None:
        for base in self.bases:
            spec = base.settings.robot
            if not self.lockstep:
                spec = replace(spec, schedule_start=self._values['start_delay'])
            base.robot = SimulatedRobot(spec)
            base.sent, base.expected_ns, base.answer = [], None, None
        self._step = 0                  # lockstep: odometry periods since the (re)start
        self._unanswered = 0            # lockstep: steps in a row taken without an answer
        self._origin_ns: Optional[int] = None   # real time: the robot's time 0 on the clock
        self._sent: Optional[list] = None   # lockstep: the clock of this step, once started
        self._first_sent = 0.0          # lockstep: wall time the current step was sent
        self._last_sent = 0.0           # lockstep: wall time it was last (re)sent

    @property
    def failed(self) -> bool:
        """Return whether the lockstep run stalled (:func:`.node_main.run` exits with 1)."""
        return self.failure is not None

    def _stall(self, reason: str) -> None:
        """End a lockstep run that cannot go on: one error line, and no step more."""
        self.failure = reason
        self.finished = True
        self.get_logger().error(f'{reason}: ending the run')

    @property
    def robot(self) -> SimulatedRobot:
        """Return the (first) hosted robot."""
        return self.bases[0].robot

    @property
    def pose(self) -> Pose2D:
        """Return the (first) robot's true pose."""
        return self.robot.state.pose

    @property
    def twist(self) -> Twist2D:
        """Return the (first) robot's true body twist."""
        return self.robot.state.twist

    @property
    def _frames(self) -> Dict[str, str]:
        """Return the odometry's frame_id and child_frame_id (REP 105)."""
        return {'frame_id': self._values['frame_id'],
                'child_frame_id': self._values['child_frame_id']}

    # --- lockstep -------------------------------------------------------------------------

    def _publish_step(self) -> None:
        """Publish the odometry of step k (and what arrived with it) at its arrival."""
        period = 1.0 / self.settings.odom_rate
        base_ns = self._start_ns + self._time_offset_ns
        # integer steps, so that the stamps of an ideal base are exact multiples
        sample_ns = base_ns + self._step * self._period_ns
        delay_ns = 0
        for base in self.bases:
            robot = base.robot
            robot.advance_to(self._step * period)
            reading = robot.last_sample
            if abs(reading.sample_time - self._step * period) > SAME_INSTANT:
                self._stall(f'the simulated base has no odometry of step {self._step} '
                            f'({self._step * period:.6f} s): its last is of '
                            f'{reading.sample_time:.6f} s')
                return
            robot.advance_to(reading.delivery)
            delay_ns = max(delay_ns, conv.seconds_to_nanoseconds(reading.delivery -
                                                                 reading.sample_time))
            base.sent, base.answer = [], None
            for delivered in robot.deliveries(reading.delivery):
                if isinstance(delivered, PoseFix) or delivered is reading:
                    base.sent += base.messages(delivered, base_ns, self._frames)
            base.expected_ns = sample_ns + conv.seconds_to_nanoseconds(
                reading.stamp - reading.sample_time)
            # the stamps of odometry and truth are those of the integer step
            for publisher, msg in base.sent:
                if publisher in (base.odom_pub, base.truth_pub, base.joints_pub):
                    conv.fill_stamp(msg.header.stamp, base.expected_ns
                                    if publisher is base.odom_pub else sample_ns)
        conv.fill_clock(self._clock_msg, sample_ns + delay_ns)
        self._sent = [(self._clock_pub, self._clock_msg)]
        self._resend()
        self._first_sent = self._last_sent
        if self._steps is not None and self._step >= self._steps:
            self.finished = True
            self.get_logger().info(f'run complete after {self._step} steps')

    def _awaited_are_there(self, base: Base, parameter: str = 'lockstep_wait_for') -> bool:
        """Return whether every node named by ``parameter`` subscribes to the base's odom."""
        wanted = self._values[parameter]
        if not wanted:
            return True
        there = set()
        for info in self.get_subscriptions_info_by_topic(base.odom_pub.topic_name):
            namespace = info.node_namespace.rstrip('/')
            there |= {info.node_name, f'{namespace}/{info.node_name}'}
        return all(name in there for name in wanted)

    def _resend(self) -> None:
        """Send the clock, then every robot's step that is not answered yet."""
        for publisher, msg in self._sent:
            publisher.publish(msg)
        for base in self.bases:
            if base.answer is None:
                for publisher, msg in base.sent:
                    publisher.publish(msg)
        self._last_sent = time.monotonic()

    def _answer(self, base: Base, command: Twist2D, *, answered: bool = True) -> None:
        """
        Take one robot's answer; step the fleet once every robot has answered.

        :param answered: False for the zeros of a step that timed out (the last call of
            that step)
        """
        base.answer = command
        if all(b.answer is not None for b in self.bases):
            if answered:
                self._unanswered = 0
            for b in self.bases:
                b.robot.command(b.robot.t, b.answer)
            self._step += 1
            self._publish_step()

    def _on_lockstep_watchdog(self) -> None:
        if self._sent is None:
            audience = (all(b.odom_pub.get_subscription_count() >=
                            self._values['lockstep_subscribers'] and
                            self._awaited_are_there(b) for b in self.bases) and
                        self._clock_pub.get_subscription_count() >=
                        self._values['lockstep_clock_subscribers'])
            if not audience:
                self._audience_since = None
            elif self._audience_since is None:
                self._audience_since = time.monotonic()
            elif time.monotonic() - self._audience_since >= self._values['lockstep_settle']:
                self._publish_step()   # the audience is there and settled: the first step
            return
        if self.finished:
            return
        now = time.monotonic()
        if now - self._first_sent > self._values['lockstep_timeout']:
            late = [b for b in self.bases if b.answer is None]
            who = (f' ({", ".join(b.namespace for b in late)})'
                   if self._values['robots'] else '')
            timeout = self._values['lockstep_timeout']
            limit = self._values['lockstep_max_timeouts']
            self._unanswered += 1
            if limit and self._unanswered >= limit:
                self._stall(f'no command for {self._unanswered} steps in a row (steps '
                            f'{self._step - self._unanswered + 1} to {self._step}{who}, '
                            f'{timeout:g} s each): the run has stalled')
                return
            self.get_logger().warn(f'no command for step {self._step}{who} within '
                                   f'{timeout:g} s: stepping with zero velocity')
            for base in late[:-1]:
                base.answer = Twist2D(0.0, 0.0)
            self._answer(late[-1], Twist2D(0.0, 0.0), answered=False)
        elif now - self._last_sent > self._values['resend_period']:
            self._resend()

    # --- real time ------------------------------------------------------------------------

    def _robot_time(self, now_ns: int) -> float:
        return (now_ns - self._origin_ns) / conv.NANOSECONDS

    def _on_physics_timer(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        if now_ns <= 0:
            return
        if self._origin_ns is None:
            if not all(self._awaited_are_there(b, 'start_wait_for') for b in self.bases):
                return   # the robot holds still, nothing is published, until they listen
            self._origin_ns = now_ns
        t = self._robot_time(now_ns)
        for base in self.bases:
            stale = (base.command_ns is None or now_ns - base.command_ns >
                     self._values['cmd_timeout'] * conv.NANOSECONDS)
            if stale and not base.timed_out:
                who = f' ({base.namespace})' if base.namespace else ''
                self.get_logger().warn(f'no command within cmd_timeout{who}: stopping the '
                                       'robot')
                base.robot.command(t, Twist2D(0.0, 0.0))
            base.timed_out = stale
            base.robot.advance_to(t)
            for reading in base.robot.deliveries(t):
                for publisher, msg in base.messages(reading, self._origin_ns, self._frames):
                    publisher.publish(msg)

    # --- inputs ---------------------------------------------------------------------------

    def _on_command(self, base: Base, msg) -> None:
        try:
            command = conv.twist_from_command(msg)
        except conv.MessageError as error:
            if not self._bad_command:
                self._bad_command = True
                self.get_logger().warn(f'ignoring command: {error} (said once)')
            return
        if self.lockstep:
            if self.finished or base.answer is not None or \
                    conv.command_stamp_nanoseconds(msg) != base.expected_ns:
                return  # an answer to another step, again, or after the end
            self._answer(base, command)
            return
        if self._origin_ns is None:
            return  # no clock yet
        now_ns = self.get_clock().now().nanoseconds
        if base.timed_out and base.command_ns is not None:
            self.get_logger().info('commands are arriving again')
        base.timed_out = False
        base.command_ns = now_ns
        base.robot.command(self._robot_time(now_ns), command)

    def _on_reset(self, request, response):
        if self.lockstep:
            # time goes on (ROS time never runs backwards); the schedule restarts here
            self._time_offset_ns += (self._step + 1) * self._period_ns
        self._reset_state()
        if self.lockstep:
            self.finished = False
            self._publish_step()
        response.success = True
        p = self.pose
        response.message = (f'robot back at x={p.x:g} m, y={p.y:g} m, theta={p.theta:g} rad; '
                            f'disturbance schedule and noise restarted')
        return response

    def _on_set_parameters(self, changes):
        try:
            self._values = parameters.updated(SPECS, self._values, changes)
        except ParameterError as error:
            return parameters.result(error)
        return parameters.result(None)


def main(args=None) -> int:
    """Run the simulator node."""
    return run('simulator', Simulator, args, events=True)


if __name__ == '__main__':
    raise SystemExit(main())
