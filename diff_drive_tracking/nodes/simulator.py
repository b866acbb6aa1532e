"""
simulator: a kinematic differential-drive base standing in for a real one.

Subscribes to ``cmd_vel`` (Twist, or TwistStamped with ``cmd_vel_stamped``), moves the
true robot with the core model (exact arcs of eq. 1, wheel mapping and limits of eqs. 2-5,
the scenario's disturbances and model uncertainty) and publishes

- ``odom`` (nav_msgs/Odometry, ``odom`` -> ``base_link``, twist in the body frame,
  covariance from the noise levels): what the robot's odometry reports, with the seeded noise;
- ``ground_truth`` (nav_msgs/Odometry): the noise-free true state;
- ``/clock`` in lockstep mode.

Modes:

- real time (default): integrates on a timer at ``physics_rate`` on the node clock and
  publishes odometry at ``odom_rate``; a command older than ``cmd_timeout`` stops the robot.
- lockstep (``lockstep: true``): the simulator owns time. Once ``odom`` has had
  ``lockstep_subscribers`` and /clock ``lockstep_clock_subscribers`` subscribers for
  ``lockstep_settle``, it publishes /clock = t_k and the
  odometry at t_k, waits for the command stamped t_k (so ``cmd_vel_stamped`` must be true),
  advances one odometry period and repeats: deterministic and as fast as the loop answers.
  Until the answer comes the step is re-sent every ``resend_period`` (wall time), and after
  ``lockstep_timeout`` the step is taken with zero velocity, as a command timeout would.

``~/reset`` (std_srvs/Trigger) puts the robot back at its initial state and restarts the
disturbance schedule and the noise generator.
"""

from dataclasses import dataclass
import time
from typing import Dict, Optional

from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from std_srvs.srv import Trigger

from . import parameters
from .node_main import run
from .parameters import ParameterError, Spec
from ..boundary import conversions as conv
from ..boundary.scenario_file import load_scenario
from ..core.disturbance import DisturbanceSchedule, OdometryNoise
from ..core.model import DiffDriveGeometry, Pose2D, Twist2D
from ..core.plant import plant_advance

VARIANCE_FLOOR = 1e-9   # reported variance when a channel has no noise

# The robot and the run are read once at start-up (read-only); the timeouts can change.
SPECS = (
    Spec('scenario', '', 'Scenario file or name; when set, robot, initial state, rates, '
         'duration, disturbances, noise and seed come from it (the parameters below that '
         'say "without a scenario" are then ignored).', read_only=True),
    Spec('initial_x', 0.0, 'Initial x [m] (without a scenario).', read_only=True),
    Spec('initial_y', 0.0, 'Initial y [m] (without a scenario).', read_only=True),
    Spec('initial_theta', 0.0, 'Initial heading [rad] (without a scenario).', read_only=True),
    Spec('initial_speed', 0.0, 'Initial linear speed [m/s] (without a scenario).', read_only=True),
    Spec('wheel_radius', 0.033, 'Wheel radius r [m] (without a scenario).', 0.0, 10.0,
         read_only=True, exclusive_minimum=True),
    Spec('track_width', 0.160, 'Track width L [m] (without a scenario).', 0.0, 10.0,
         read_only=True, exclusive_minimum=True),
    Spec('max_wheel_speed', 1e3, 'Wheel speed limit [rad/s] (without a scenario).', 0.0,
         1e6, read_only=True, exclusive_minimum=True),
    Spec('position_noise_std', 0.0, 'Odometry noise on x and y [m] (without a scenario).',
         0.0, 10.0, read_only=True),
    Spec('heading_noise_std', 0.0, 'Odometry noise on heading [rad] (without a scenario).',
         0.0, 10.0, read_only=True),
    Spec('seed', 0, 'Noise generator seed (without a scenario).', 0, 2 ** 31 - 1,
         read_only=True),
    Spec('physics_rate', 200.0, 'Integration steps per second [Hz] (without a scenario); '
         'an integer multiple of odom_rate.', 0.0, 1e5, read_only=True,
         exclusive_minimum=True),
    Spec('odom_rate', 50.0, 'Odometry messages per second [Hz] (with a scenario: its '
         'control_rate).', 0.0, 1e4, read_only=True, exclusive_minimum=True),
    Spec('duration', 0.0, 'Lockstep: stop after this long [s], 0 for never (without a '
         'scenario).', 0.0, 1e7, read_only=True),
    Spec('lockstep', False, 'Own the clock and step only when the controller answers.',
         read_only=True),
    Spec('clock_start', 1.0, 'Lockstep: the first /clock value [s] (ROS time 0 means "no '
         'clock yet").', 0.0, 1e9, read_only=True, exclusive_minimum=True),
    Spec('lockstep_subscribers', 1, 'Lockstep: publish the first step only once odom has '
         'this many subscribers (the controller, plus any recorder or listener that must '
         'not miss the start).', 1, 1000, read_only=True),
    Spec('lockstep_clock_subscribers', 2, 'Lockstep: publish the first step only once /clock '
         'has this many subscribers (every node on sim time: by default the trajectory '
         'publisher and the controller), so none of them misses the first time.', 0, 1000,
         read_only=True),
    Spec('lockstep_settle', 0.5, 'Lockstep: once the subscribers are there, wait this long '
         '[s, wall time] before the first step, so that their other subscriptions match too.',
         0.0, 60.0, read_only=True),
    Spec('resend_period', 0.5, 'Lockstep: re-send an unanswered step after this long '
         '[s, wall time].', 0.0, 60.0, exclusive_minimum=True),
    Spec('lockstep_timeout', 5.0, 'Lockstep: take an unanswered step with zero velocity '
         'after this long [s, wall time].', 0.0, 600.0, exclusive_minimum=True),
    Spec('start_delay', 0.0, 'Real time: the disturbance schedule starts this long [s] after '
         'the first clock reading; give it the start_delay of the trajectory publisher so '
         'both count time from the same instant.', 0.0, 3600.0, read_only=True),
    Spec('cmd_timeout', 0.5, 'Real time: a command older than this [s] stops the robot.',
         0.0, 60.0, exclusive_minimum=True),
    Spec('cmd_vel_stamped', False, 'Subscribe to geometry_msgs/TwistStamped instead of '
         'Twist (required in lockstep).', read_only=True),
    Spec('frame_id', 'odom', 'Odometry frame (REP 105).', read_only=True),
    Spec('child_frame_id', 'base_link', 'Body frame (REP 105).', read_only=True),
)


@dataclass(frozen=True)
class Settings:
    """The simulated robot and run, from a scenario or from the parameters."""

    robot: DiffDriveGeometry
    initial_pose: Pose2D
    initial_speed: float
    disturbances: DisturbanceSchedule
    noise: OdometryNoise
    seed: int
    physics_rate: float
    odom_rate: float
    duration: float

    @property
    def substeps(self) -> int:
        """Return the integration steps per odometry period."""
        return int(round(self.physics_rate / self.odom_rate))


def settings_from(values: Dict) -> Settings:
    """Build the settings from a scenario (if given) or the parameters."""
    if values['scenario']:
        s = load_scenario(values['scenario'])
        return Settings(s.robot, s.initial_pose(), s.initial_speed(), s.disturbances, s.noise,
                        s.seed, s.physics_rate, s.control_rate, s.duration)
    ratio = values['physics_rate'] / values['odom_rate']
    if ratio < 1.0 or abs(ratio - round(ratio)) > 1e-9:
        msg = (f"parameter 'physics_rate' must be an integer multiple of odom_rate "
               f'({values["odom_rate"]:g} Hz), got {values["physics_rate"]:g}')
        raise ParameterError(msg)
    return Settings(
        DiffDriveGeometry(values['wheel_radius'], values['track_width'],
                          values['max_wheel_speed']),
        Pose2D(values['initial_x'], values['initial_y'], values['initial_theta']),
        values['initial_speed'], DisturbanceSchedule(),
        OdometryNoise(position_std=values['position_noise_std'],
                      heading_std=values['heading_noise_std']),
        values['seed'], values['physics_rate'], values['odom_rate'], values['duration'])


class Simulator(Node):
    """The kinematic base."""

    def __init__(self, **kwargs):
        super().__init__('simulator', **kwargs)
        self._values = parameters.declare(self, SPECS)
        self.settings = settings_from(self._values)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.lockstep = self._values['lockstep']
        if self.lockstep and not self._values['cmd_vel_stamped']:
            msg = ("parameter 'lockstep' needs cmd_vel_stamped: true (the stamp says which "
                   'step a command answers)')
            raise ParameterError(msg)
        self._period_ns = conv.seconds_to_nanoseconds(1.0 / self.settings.odom_rate)
        self._steps = (int(round(self.settings.duration * self.settings.odom_rate))
                       if self.settings.duration > 0.0 else None)
        self.finished = False
        self._reset_state()

        self._command = Twist2D(0.0, 0.0)
        self._command_ns: Optional[int] = None   # receive time of the last command
        self._timed_out = True
        self._bad_command = False
        cmd_type = TwistStamped if self._values['cmd_vel_stamped'] else Twist
        self.create_subscription(cmd_type, 'cmd_vel', self._on_command, 10)
        self._odom_pub = self.create_publisher(Odometry, 'odom', 10)
        self._truth_pub = self.create_publisher(Odometry, 'ground_truth', 10)
        self.create_service(Trigger, '~/reset', self._on_reset)
        if self.lockstep:
            self._clock_pub = self.create_publisher(
                ClockMsg, '/clock', QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
            self._wall = Clock(clock_type=ClockType.STEADY_TIME)
            self.create_timer(0.05, self._on_lockstep_watchdog, clock=self._wall)
            self._start_ns = conv.seconds_to_nanoseconds(self._values['clock_start'])
            self._audience_since: Optional[float] = None
        else:
            self._last_tick_ns: Optional[int] = None
            self._tick = 0
            self.create_timer(1.0 / self.settings.physics_rate, self._on_physics_timer)
        self.get_logger().info(
            f'{"lockstep" if self.lockstep else "real time"}, odometry at '
            f'{self.settings.odom_rate:g} Hz, {self.settings.substeps} integration steps each, '
            f'{len(self.settings.disturbances.events)} scheduled disturbances')

    # --- state ----------------------------------------------------------------------------

    def _reset_state(self) -> None:
        s = self.settings
        self.pose = s.initial_pose
        self.twist = Twist2D(s.initial_speed, 0.0)
        self._rng = np.random.default_rng(s.seed)
        self._step = 0                  # lockstep: odometry periods since the (re)start
        self._step_offset = 0           # lockstep: periods before the last reset
        self._origin_ns: Optional[int] = None   # real time: schedule origin on the clock
        self._sent: Optional[list] = None
        self._first_sent = 0.0          # lockstep: wall time the current step was sent
        self._last_sent = 0.0           # lockstep: wall time it was last (re)sent

    def run_time(self, stamp_ns: int) -> float:
        """Real time: return the schedule time [s] of stamp_ns (negative before the start)."""
        return (stamp_ns - self._origin_ns) / conv.NANOSECONDS

    def _odometry_messages(self, stamp_ns: int):
        s = self.settings
        measured_pose, measured_twist = s.noise.corrupt(self.pose, self.twist, self._rng)
        odom, truth = Odometry(), Odometry()
        frames = {'frame_id': self._values['frame_id'],
                  'child_frame_id': self._values['child_frame_id']}
        conv.fill_odometry(odom, stamp_ns=stamp_ns, pose=measured_pose, twist=measured_twist,
                           pose_variance=s.noise.pose_variance(VARIANCE_FLOOR),
                           twist_variance=s.noise.twist_variance(VARIANCE_FLOOR), **frames)
        conv.fill_odometry(truth, stamp_ns=stamp_ns, pose=self.pose, twist=self.twist,
                           pose_variance=(VARIANCE_FLOOR,) * 3,
                           twist_variance=(VARIANCE_FLOOR,) * 2, **frames)
        return odom, truth

    # --- lockstep -------------------------------------------------------------------------

    def _step_ns(self) -> int:
        return self._start_ns + (self._step_offset + self._step) * self._period_ns

    def _publish_step(self) -> None:
        stamp_ns = self._step_ns()
        clock = ClockMsg()
        conv.fill_clock(clock, stamp_ns)
        self._sent = [(self._clock_pub, clock), *zip((self._odom_pub, self._truth_pub),
                                                     self._odometry_messages(stamp_ns))]
        self._resend()
        self._first_sent = self._last_sent
        if self._steps is not None and self._step >= self._steps:
            self.finished = True
            self.get_logger().info(f'run complete after {self._step} steps')

    def _resend(self) -> None:
        for publisher, msg in self._sent:
            publisher.publish(msg)
        self._last_sent = time.monotonic()

    def _advance(self, command: Twist2D) -> None:
        s = self.settings
        self.pose, self.twist = plant_advance(
            self.pose, command, self._step / s.odom_rate, 1.0 / s.odom_rate, s.substeps,
            s.robot, s.disturbances)
        self._step += 1
        self._publish_step()

    def _on_lockstep_watchdog(self) -> None:
        if self._sent is None:
            audience = (self._odom_pub.get_subscription_count() >=
                        self._values['lockstep_subscribers'] and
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
            self.get_logger().warn(
                f'no command for step {self._step} within '
                f'{self._values["lockstep_timeout"]:g} s: stepping with zero velocity')
            self._advance(Twist2D(0.0, 0.0))
        elif now - self._last_sent > self._values['resend_period']:
            self._resend()

    # --- real time ------------------------------------------------------------------------

    def _on_physics_timer(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        if now_ns <= 0:
            return
        if self._origin_ns is None:
            self._origin_ns = now_ns + conv.seconds_to_nanoseconds(self._values['start_delay'])
        if self._last_tick_ns is not None:
            dt = (now_ns - self._last_tick_ns) / conv.NANOSECONDS
            stale = (self._command_ns is None or
                     now_ns - self._command_ns > self._values['cmd_timeout'] * conv.NANOSECONDS)
            if stale and not self._timed_out:
                self.get_logger().warn('no command within cmd_timeout: stopping the robot')
            self._timed_out = stale
            command = Twist2D(0.0, 0.0) if stale else self._command
            self.pose, self.twist = plant_advance(
                self.pose, command, max(self.run_time(self._last_tick_ns), 0.0), dt, 1,
                self.settings.robot, self.settings.disturbances)
        self._last_tick_ns = now_ns
        if self._tick % self.settings.substeps == 0:
            odom, truth = self._odometry_messages(now_ns)
            self._odom_pub.publish(odom)
            self._truth_pub.publish(truth)
        self._tick += 1

    # --- inputs ---------------------------------------------------------------------------

    def _on_command(self, msg) -> None:
        try:
            command = conv.twist_from_command(msg)
        except conv.MessageError as error:
            if not self._bad_command:
                self._bad_command = True
                self.get_logger().warn(f'ignoring command: {error} (said once)')
            return
        if self.lockstep:
            if self.finished or conv.command_stamp_nanoseconds(msg) != self._step_ns():
                return  # an answer to another step, or after the end
            self._advance(command)
            return
        if self._timed_out and self._command_ns is not None:
            self.get_logger().info('commands are arriving again')
        self._command = command
        self._command_ns = self.get_clock().now().nanoseconds

    def _on_reset(self, request, response):
        elapsed = self._step_offset + self._step
        self._reset_state()
        if self.lockstep:
            # time goes on (ROS time never runs backwards); the schedule restarts here
            self._step_offset, self.finished = elapsed + 1, False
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
    return run('simulator', Simulator, args)


if __name__ == '__main__':
    raise SystemExit(main())
