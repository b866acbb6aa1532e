"""
The simulator node's parameters: the schema, and the robots they describe.

Without a scenario the parameters describe the robot: its geometry, its actuators and its
odometry and localization sources, each the twin of a scenario file key (the scenario
schema in docs/). With a scenario, those come from the file and only the run's plumbing
(lockstep, timeouts, frames, a fleet) is read from here.
"""

from dataclasses import dataclass, fields
import math
from typing import Callable, Dict, List, Optional, TYPE_CHECKING

from ..disturbance import DisturbanceSchedule, ModelUncertainty, OdometryNoise
from ..model import DiffDriveGeometry, Pose2D
from ..physics import check_model, PhysicsBase, PhysicsError, SETTINGS as PHYSICS_SETTINGS
from ..plant import Actuators
from ..robot import RobotSpec
from ..schema import ParameterError, Spec
from ..sensors import Localization, OdometrySource, SOURCES

if TYPE_CHECKING:     # the scenario module imports the controller's schema
    from ..scenario import Scenario

# The robot and the run are read once at start-up (read-only); the timeouts can change.
SPECS = (
    Spec('scenario', '', 'Scenario file or name; when set, robot, initial state, rates, '
         'duration, disturbances, noise and seed come from it (the parameters below that '
         'say "without a scenario" are then ignored).', read_only=True),
    Spec('initial_x', 0.0, 'Initial x [m] (without a scenario).', read_only=True, unit='m'),
    Spec('initial_y', 0.0, 'Initial y [m] (without a scenario).', read_only=True, unit='m'),
    Spec('initial_theta', 0.0, 'Initial heading [rad] (without a scenario).', read_only=True,
         unit='rad'),
    Spec('initial_speed', 0.0, 'Initial linear speed [m/s] (without a scenario).', read_only=True,
         unit='m/s'),
    Spec('wheel_radius', 0.033, 'Wheel radius r [m] (without a scenario).', 0.0, 10.0,
         read_only=True, exclusive_minimum=True, unit='m'),
    Spec('track_width', 0.160, 'Track width L [m] (without a scenario).', 0.0, 10.0,
         read_only=True, exclusive_minimum=True, unit='m'),
    Spec('max_wheel_speed', 1e3, 'Wheel speed limit [rad/s] (without a scenario).', 0.0,
         1e6, read_only=True, exclusive_minimum=True, unit='rad/s'),
    Spec('position_noise_std', 0.0, 'Odometry noise on x and y [m] (without a scenario).',
         0.0, 10.0, read_only=True, unit='m'),
    Spec('heading_noise_std', 0.0, 'Odometry noise on heading [rad] (without a scenario).',
         0.0, 10.0, read_only=True, unit='rad'),
    Spec('seed', 0, 'Noise generator seed (without a scenario).', 0, 2 ** 31 - 1,
         read_only=True),
    Spec('physics_rate', 200.0, 'Integration steps per second [Hz] (without a scenario); '
         'an integer multiple of odom_rate.', 0.1, 1e5, read_only=True, unit='Hz'),
    Spec('odom_rate', 50.0, 'Odometry messages per second [Hz] (with a scenario: its '
         'control_rate).', 0.1, 1e4, read_only=True, unit='Hz'),
    Spec('duration', 0.0, 'Lockstep: stop after this long [s], 0 for never (without a '
         'scenario).', 0.0, 1e7, read_only=True, unit='s'),
    Spec('lockstep', False, 'Own the clock and step only when the controller answers.',
         read_only=True),
    Spec('clock_start', 1.0, 'Lockstep: the first /clock value [s] (ROS time 0 means "no '
         'clock yet").', 0.0, 1e9, read_only=True, exclusive_minimum=True, unit='s'),
    Spec('lockstep_subscribers', 1, 'Lockstep: publish the first step only once odom has '
         'this many subscribers (the controller, plus any recorder or listener that must '
         'not miss the start).', 1, 1000, read_only=True),
    Spec('lockstep_clock_subscribers', 2, 'Lockstep: publish the first step only once /clock '
         'has this many subscribers (every node on sim time: by default the trajectory '
         'publisher and the controller), so none of them misses the first time.', 0, 1000,
         read_only=True),
    Spec('lockstep_wait_for', (), 'Lockstep: also wait until each node named here (a '
         'recorder started by hand: [recorder]; or /ns/name) has subscribed to odom; with '
         'subscribe_last [odom] it then hears every topic from the first step, and need '
         'not be counted in the two numbers above.', read_only=True),
    Spec('start_wait_for', (), 'Real time: start (time, odometry, everything published) '
         'only once each node named here has subscribed to odom: a recorder with '
         'subscribe_last [odom] then holds the run from its first message.', read_only=True),
    Spec('lockstep_settle', 0.5, 'Lockstep: once the subscribers are there, wait this long '
         '[s, wall time] before the first step, so that their other subscriptions match too.',
         0.0, 60.0, read_only=True, unit='s'),
    Spec('resend_period', 0.5, 'Lockstep: re-send an unanswered step after this long '
         '[s, wall time].', 0.0, 60.0, exclusive_minimum=True, unit='s'),
    Spec('lockstep_timeout', 5.0, 'Lockstep: take an unanswered step with zero velocity '
         'after this long [s, wall time].', 0.0, 600.0, exclusive_minimum=True, unit='s'),
    Spec('lockstep_max_timeouts', 3, 'Lockstep: once this many steps in a row went '
         'unanswered, the run has stalled (the controller is gone or answers another '
         'topic): say so and end with status 1 instead of stepping on; 0 to step on for '
         'ever.', 0, 10 ** 6),
    Spec('start_delay', 0.0, 'Real time: the disturbance schedule starts this long [s] after '
         'the first clock reading; give it the start_delay of the trajectory publisher so '
         'both count time from the same instant.', 0.0, 3600.0, read_only=True, unit='s'),
    Spec('cmd_timeout', 0.5, 'Real time: a command older than this [s] stops the robot.',
         0.0, 60.0, exclusive_minimum=True, unit='s'),
    Spec('cmd_vel_stamped', False, 'Subscribe to geometry_msgs/TwistStamped instead of '
         'Twist (required in lockstep).', read_only=True),
    Spec('frame_id', 'odom', 'Odometry frame (REP 105).', read_only=True),
    Spec('child_frame_id', 'base_link', 'Body frame (REP 105).', read_only=True),
    # --- a base like a real one (without a scenario; see the scenario schema) ---
    Spec('wheel_radius_scale', 1.0, 'Real over nominal wheel radius (slip, wear; without '
         'a scenario): the base moves this much faster than its encoders say.', 0.5, 2.0,
         read_only=True),
    Spec('track_width_scale', 1.0, 'Real over nominal track width (without a scenario).',
         0.5, 2.0, read_only=True),
    Spec('actuator_time_constant', 0.0, 'First-order lag of each wheel [s] (without a '
         'scenario).', 0.0, 10.0, read_only=True, unit='s'),
    Spec('actuator_dead_time', 0.0, 'Command dead time [s] (without a scenario).', 0.0,
         10.0, read_only=True, unit='s'),
    Spec('max_wheel_acceleration', 0.0, 'Wheel acceleration limit [rad/s^2], 0 for none '
         '(without a scenario).', 0.0, 1e6, read_only=True, unit='rad/s^2'),
    Spec('odometry_pose', 'truth', 'Odometry pose: truth (plus noise) or encoders '
         '(dead-reckoned; without a scenario).', choices=SOURCES, read_only=True),
    Spec('odometry_twist', 'truth', 'Odometry twist: truth (plus noise) or encoders '
         '(without a scenario).', choices=SOURCES, read_only=True),
    Spec('encoder_resolution', 0, 'Encoder ticks per wheel turn, 0 for exact (without a '
         'scenario).', 0, 10 ** 7, read_only=True),
    Spec('odometry_latency', 0.0, 'Odometry delivered this long after it was sampled [s] '
         '(without a scenario).', 0.0, 1.0, read_only=True, unit='s'),
    Spec('clock_offset', 0.0, 'The base clock minus the controller clock [s]; stamps carry '
         'it (without a scenario; lockstep: <= 0).', -10.0, 10.0, read_only=True, unit='s'),
    Spec('localization_rate', 0.0, 'Rate of the localization pose [Hz], 0 for none '
         '(without a scenario).', 0.0, 1000.0, read_only=True, unit='Hz'),
    Spec('localization_latency', 0.0, 'Latency of the localization pose [s] (without a '
         'scenario).', 0.0, 5.0, read_only=True, unit='s'),
    Spec('localization_position_std', 0.0, 'Localization noise on x and y [m] (without a '
         'scenario).', 0.0, 10.0, read_only=True, unit='m'),
    Spec('localization_heading_std', 0.0, 'Localization noise on heading [rad] (without a '
         'scenario).', 0.0, math.pi, read_only=True, unit='rad'),
    # --- a base with mass, torque and friction (without a scenario: its physics section) ---
    *(Spec(f'physics.{setting.name}', field.default, setting.description + ' (without a '
           'scenario)', setting.minimum, setting.maximum, setting.choices, read_only=True,
           exclusive_minimum=setting.exclusive_minimum, unit=setting.unit)
      for setting, field in zip(PHYSICS_SETTINGS, fields(PhysicsBase))),
    # --- a fleet (docs/nodes.md, "Several robots in one graph") ---
    Spec('robots', (), 'Host one base per namespace listed (robot1/odom, robot1/cmd_vel, '
         '...), stepping together in lockstep under one /clock; empty: one base on the '
         "node's own topics.", read_only=True),
    Spec('robot_scenarios', (), 'With robots: one scenario per robot, in order; empty: every '
         'robot runs scenario. The scenarios must share a control_rate (one clock).',
         read_only=True),
)


@dataclass(frozen=True)
class Settings:
    """The simulated robot and run, from a scenario or from the parameters."""

    robot: RobotSpec
    odom_rate: float
    duration: float


def settings_from(values: Dict, scenario: str = '',
                  load: Optional[Callable[[str], 'Scenario']] = None) -> Settings:
    """
    Build the settings from a scenario (``scenario``, else the parameter) or the parameters.

    :param load: loads a scenario by file or name (the boundary's ``load_scenario``)
    """
    scenario = scenario or values['scenario']
    if scenario:
        s = load(scenario)
        return Settings(s.robot_spec(), s.control_rate, s.duration)
    ratio = values['physics_rate'] / values['odom_rate']
    if ratio < 1.0 or abs(ratio - round(ratio)) > 1e-9:
        msg = (f"parameter 'physics_rate' must be an integer multiple of odom_rate "
               f'({values["odom_rate"]:g} Hz), got {values["physics_rate"]:g}')
        raise ParameterError(msg)
    events = ()
    if values['wheel_radius_scale'] != 1.0 or values['track_width_scale'] != 1.0:
        events = (ModelUncertainty(0.0, wheel_radius_scale=values['wheel_radius_scale'],
                                   track_width_scale=values['track_width_scale']),)
    try:
        robot = RobotSpec(
            geometry=DiffDriveGeometry(values['wheel_radius'], values['track_width'],
                                       values['max_wheel_speed']),
            schedule=DisturbanceSchedule(events),
            noise=OdometryNoise(position_std=values['position_noise_std'],
                                heading_std=values['heading_noise_std']),
            period=1.0 / values['odom_rate'],
            substeps=int(round(ratio)),
            initial_pose=Pose2D(values['initial_x'], values['initial_y'],
                                values['initial_theta']),
            initial_speed=values['initial_speed'], seed=values['seed'],
            actuators=Actuators(values['actuator_time_constant'],
                                values['actuator_dead_time'],
                                values['max_wheel_acceleration'] or math.inf),
            odometry=OdometrySource(values['odometry_pose'], values['odometry_twist'],
                                    values['encoder_resolution'],
                                    latency=values['odometry_latency'],
                                    clock_offset=values['clock_offset']),
            localization=Localization(values['localization_rate'],
                                      values['localization_latency'],
                                      values['localization_position_std'],
                                      values['localization_heading_std']),
            physics=PhysicsBase(**{setting.name: values[f'physics.{setting.name}']
                                   for setting in PHYSICS_SETTINGS}))
        check_model(robot.physics, robot.geometry)
    except PhysicsError as error:
        name, why = str(error).split(' ', 1)
        raise ParameterError(f"parameter 'physics.{name}' {why}") from None
    except ValueError as error:
        raise ParameterError(f'simulator parameters: {error}') from None
    return Settings(robot, values['odom_rate'], values['duration'])


def fleet_settings(values: Dict, load: Callable[[str], 'Scenario']) -> List[Settings]:
    """Return the settings of each hosted base: one, or one per entry of ``robots``."""
    robots, scenarios = values['robots'], values['robot_scenarios']
    if not robots:
        if scenarios:
            raise ParameterError("parameter 'robot_scenarios' needs 'robots'")
        return [settings_from(values, load=load)]
    if len(set(robots)) != len(robots):
        raise ParameterError(f"parameter 'robots' names a robot twice: {list(robots)}")
    if scenarios and len(scenarios) != len(robots):
        msg = (f"parameter 'robot_scenarios' must give one scenario per robot "
               f'({len(robots)}), got {len(scenarios)}')
        raise ParameterError(msg)
    fleet = [settings_from(values, scenario, load) for scenario in
             (scenarios or [''] * len(robots))]
    rates = sorted({s.odom_rate for s in fleet})
    if len(rates) > 1:
        msg = (f'a fleet shares one clock and steps together: every robot needs the same '
               f'control rate, got {", ".join(f"{r:g}" for r in rates)} Hz')
        raise ParameterError(msg)
    return fleet
