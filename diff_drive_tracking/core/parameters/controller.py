"""
The controller node's parameters: the schema, and the mapping to the core's configuration.

:func:`specs` is the one table of the controller's parameters (the node's own and every
registered law's, :mod:`..laws.registry`). :func:`settings_from` turns
parameter values into the core's configuration (:class:`~..laws.ControllerConfig` with its
:class:`~..estimation.EstimatorConfig` and :class:`~..model.DiffDriveGeometry`, plus the
node's own settings), and :func:`values_from` turns a configuration back into parameter
values (what the studies give the node to run a scenario). :func:`plan_limits` gives the
time law's limits for untimed plans (:class:`~..plan.PlanLimits`).
"""

from dataclasses import dataclass, fields, replace
from typing import Any, Dict, Tuple

from ..defaults import REAL_BASE, REAL_BASE_POLES
from ..estimation import EstimatorConfig
from ..laws import ControllerConfig, Gains, Law, registry
from ..model import DiffDriveGeometry
from ..plan import PlanLimits
from ..schema import ParameterError, Spec, specs_of

MIN_VISUALIZATION_RATE = 0.1   # [Hz] below it (but 0, off) rclpy's timer cannot be made
RELIABILITIES = ('best_effort', 'reliable')   # QoS reliability of the odometry readers
LQR_WEIGHTS = ('q_position_x', 'q_velocity_x', 'r_x', 'q_position_y', 'q_velocity_y', 'r_y')

# the names of the peer laws' parameters before they were namespaced by their law (the
# CHANGELOG, 0.2.0): a file or a scenario that gives one is told the new name
RENAMED = {
    'kanayama_kx': 'kanayama.kx', 'kanayama_ky': 'kanayama.ky', 'kanayama_kth': 'kanayama.kth',
    'lookahead_time': 'pure_pursuit.lookahead_time',
    'min_lookahead': 'pure_pursuit.min_lookahead',
    **{f'mpc_{name}': f'mpc.{name}' for name in (
        'horizon', 'step', 'position_weight', 'heading_weight', 'speed_weight',
        'yaw_rate_weight')},
    **{f'rpp_{name}': f'rpp.{name}' for name in (
        'desired_linear_vel', 'lookahead_dist', 'min_lookahead_dist', 'max_lookahead_dist',
        'lookahead_time', 'use_velocity_scaled_lookahead_dist',
        'rotate_to_heading_angular_vel', 'use_rotate_to_heading',
        'rotate_to_heading_min_angle', 'max_angular_accel',
        'use_regulated_linear_velocity_scaling', 'regulated_linear_scaling_min_radius',
        'regulated_linear_scaling_min_speed', 'approach_velocity_scaling_dist',
        'min_approach_linear_velocity', 'allow_reversing', 'goal_tolerance',
        'yaw_goal_tolerance')},
}


def law_spec() -> Spec:
    """Return the row of the ``law`` parameter: one of the registered laws."""
    said = '; '.join(f'{p.name} ({p.description})' for p in registry.plugins())
    return Spec('law', 'ff_fb', f"Which law runs: {said}. Each law's own parameters are "
                '<law>.<name>.', choices=tuple(law.value for law in Law))


def specs() -> Tuple[Spec, ...]:
    """Return the controller's parameters: the law, the node's own, every law's own."""
    return (law_spec(), *_NODE_SPECS, *registry.law_specs())


def _node_rows(cls) -> Dict[str, Spec]:
    """Return the rows of a configuration's fields, at the node's defaults (REAL_BASE)."""
    return {spec.name: replace(spec, default=REAL_BASE.get(spec.name, spec.default))
            for spec in specs_of(cls)}


# the rows whose default, range and meaning the core's dataclasses state
_FIELD = {**_node_rows(ControllerConfig), **_node_rows(EstimatorConfig)}

_NODE_SPECS = (
    Spec('gain_source', 'poles', 'Take K (eq. 13) from the poles (natural_frequency_*, '
         'damping_*), from k1..k4 directly, or from the continuous LQR of each axis '
         '(lqr_*).', choices=('poles', 'gains', 'lqr')),
    Spec('natural_frequency_x', REAL_BASE_POLES['natural_frequency_x'], 'Closed-loop '
         'natural frequency of the x axis [rad/s]; too high amplifies odometry noise and '
         'saturates the base.', 0.0, 50.0, exclusive_minimum=True, unit='rad/s'),
    Spec('damping_x', REAL_BASE_POLES['damping_x'], 'Damping ratio of the x axis; below '
         'about 0.5 the error overshoots.', 0.0, 10.0, exclusive_minimum=True),
    Spec('natural_frequency_y', REAL_BASE_POLES['natural_frequency_y'], 'Closed-loop '
         'natural frequency of the y axis [rad/s].', 0.0, 50.0, exclusive_minimum=True,
         unit='rad/s'),
    Spec('damping_y', REAL_BASE_POLES['damping_y'], 'Damping ratio of the y axis.', 0.0,
         10.0, exclusive_minimum=True),
    Spec('k1', 4.0, 'Gain on the x position error [1/s^2] (gain_source gains).', 0.0, 1e4,
         exclusive_minimum=True, unit='1/s^2'),
    Spec('k2', 4.0, 'Gain on the x velocity error [1/s] (gain_source gains).', 0.0, 1e3,
         exclusive_minimum=True, unit='1/s'),
    Spec('k3', 4.0, 'Gain on the y position error [1/s^2] (gain_source gains).', 0.0, 1e4,
         exclusive_minimum=True, unit='1/s^2'),
    Spec('k4', 4.0, 'Gain on the y velocity error [1/s] (gain_source gains).', 0.0, 1e3,
         exclusive_minimum=True, unit='1/s'),
    Spec('lqr_q_position_x', 4.0, 'LQR weight of the x position error [1/m^2] (gain_source '
         'lqr): k1 = sqrt(q_position / r).', 0.0, 1e8, exclusive_minimum=True, unit='1/m^2'),
    Spec('lqr_q_velocity_x', 0.0, 'LQR weight of the x velocity error [s^2/m^2]: '
         'k2 = sqrt(q_velocity / r + 2 k1); 0 gives damping 0.71.', 0.0, 1e8, unit='s^2/m^2'),
    Spec('lqr_r_x', 1.0, 'LQR weight of the x acceleration [s^4/m^2]; larger is gentler.',
         0.0, 1e8, exclusive_minimum=True, unit='s^4/m^2'),
    Spec('lqr_q_position_y', 4.0, 'LQR weight of the y position error [1/m^2].', 0.0, 1e8,
         exclusive_minimum=True, unit='1/m^2'),
    Spec('lqr_q_velocity_y', 0.0, 'LQR weight of the y velocity error [s^2/m^2].', 0.0,
         1e8, unit='s^2/m^2'),
    Spec('lqr_r_y', 1.0, 'LQR weight of the y acceleration [s^4/m^2].', 0.0, 1e8,
         exclusive_minimum=True, unit='s^4/m^2'),
    *(_FIELD[name] for name in ('min_speed', 'max_linear_speed', 'max_angular_speed',
                                'max_linear_acceleration')),
    Spec('control_rate', 50.0, 'Control cycles per second [Hz] (timer trigger; also the '
         'watchdog rate).', 0.1, 1000.0, read_only=True, unit='Hz'),
    Spec('trigger', 'timer', 'timer: one cycle per control period; odometry: one cycle per '
         'odometry message (lockstep simulation).', choices=('timer', 'odometry'),
         read_only=True),
    Spec('input_timeout', 0.5, 'Odometry or reference older than this [s] stops the robot.',
         0.0, 60.0, exclusive_minimum=True, unit='s'),
    Spec('cmd_vel_stamped', False, 'Publish geometry_msgs/TwistStamped (ros2_control '
         'diff_drive_controller on Jazzy) instead of Twist.', read_only=True),
    Spec('base_frame_id', 'base_link', 'frame_id of stamped commands (REP 105).'),
    Spec('odometry_reliability', 'best_effort', 'QoS reliability of the odom and '
         'localization subscriptions: best_effort hears reliable and best-effort (sensor '
         'data) publishers alike; reliable hears only reliable ones.',
         choices=RELIABILITIES, read_only=True),
    # --- a real base (docs/real_base.md) ---
    *(_FIELD[name] for name in ('speed_source', 'pose_source', 'latency_compensation',
                                'actuator_dead_time', 'actuator_time_constant',
                                'actuator_identification', 'integral_time',
                                'integral_limit', 'integral_band', 'saturation',
                                'turn_gain', 'direction')),
    Spec('wheel_radius', 0.033, 'Wheel radius of the base [m], for the wheel limit.', 0.0,
         10.0, exclusive_minimum=True, unit='m'),
    Spec('track_width', 0.160, 'Distance between the wheels [m], for the wheel limit.', 0.0,
         10.0, exclusive_minimum=True, unit='m'),
    Spec('max_wheel_speed', 0.0, 'Wheel speed limit of the base [rad/s]; 0 for none. '
         'With saturation curvature the command is scaled to stay within it.', 0.0, 1e4,
         unit='rad/s'),
    # --- the speed-scale filter (speed_source estimate, pose_source localization) ---
    *(_FIELD[f'estimator.{name}'] for name in ('scale_drift', 'initial_scale_std',
                                               'pose_std', 'heading_std', 'twist_std',
                                               'slip_std')),
    # --- following any Path (docs/following_a_path.md) ---
    Spec('reference_source', 'stream', 'path: follow the nav_msgs/Path on "plan" (stamped '
         "poses by their stamps, all-zero stamps timed from the robot's state, volatile and "
         'transient-local publishers alike); stream: reference/odom plus reference/accel '
         'from our trajectory publisher.', choices=('stream', 'path'), read_only=True),
    Spec('goal_tolerance', 0.05, 'Path: the robot at rest within this of the last pose [m] '
         'has reached the goal; the final error is logged either way.', 0.0, 100.0,
         exclusive_minimum=True, unit='m'),
    Spec('path.max_speed', 0.2, 'Path: speed limit of the time law for untimed plans '
         '[m/s].', 0.0, 20.0, exclusive_minimum=True, unit='m/s'),
    Spec('path.max_acceleration', 0.5, 'Path: tangential acceleration of the time law '
         '[m/s^2].', 0.0, 50.0, exclusive_minimum=True, unit='m/s^2'),
    Spec('path.max_lateral_acceleration', 0.5, 'Path: v^2 kappa limit of the time law '
         '[m/s^2]; too high and curves are taken too fast to track.', 0.0, 50.0,
         exclusive_minimum=True, unit='m/s^2'),
    Spec('path.max_angular_speed', 1.5, 'Path: v kappa limit of the time law [rad/s].', 0.0,
         50.0, exclusive_minimum=True, unit='rad/s'),
    Spec('path.blend_time', 1.0, 'Path: a new plan mid-run takes over from the old one '
         'over this long [s], so the command does not jump; 0 switches at once.', 0.0,
         60.0, unit='s'),
    _FIELD['estimator.gate'],
    # --- what the standard tools show (docs/nodes.md, "See it live") ---
    Spec('visualization_rate', 10.0, 'driven_path and tracking_markers per second [Hz, node '
         'clock]; 0 switches both off, else at least 0.1.', 0.0, 100.0, read_only=True, unit='Hz'),
    Spec('driven_path_length', 1000, 'Poses kept in driven_path; the oldest go first.', 1,
         100_000, read_only=True),
    Spec('diagnostics_period', 1.0, 'Period of the status on /diagnostics [s, node clock].',
         0.01, 3600.0, read_only=True, unit='s'),
    _FIELD['estimator.max_dead_reckoning'],
)


def _fields_from(cls, values: Dict[str, Any]) -> Dict[str, Any]:
    """Return the parameter fields of ``cls`` (:data:`_FIELD`) from parameter values."""
    return {spec.name.rsplit('.', 1)[-1]: values[spec.name] for spec in specs_of(cls)}


def _values_of(instance) -> Dict[str, Any]:
    """Return the parameter values of a configuration's parameter fields."""
    return {spec.name: getattr(instance, spec.name.rsplit('.', 1)[-1])
            for spec in specs_of(type(instance))}


@dataclass(frozen=True)
class Views:
    """What the node shows besides its command: its views and its diagnostics."""

    visualization_rate: float    # [Hz] driven_path and tracking_markers; 0: off
    driven_path_length: int      # poses kept in driven_path
    diagnostics_period: float    # [s] the status on /diagnostics


@dataclass(frozen=True)
class Settings:
    """The controller node's parameters as one typed object."""

    law: ControllerConfig
    control_rate: float
    trigger: str
    input_timeout: float
    cmd_vel_stamped: bool
    base_frame_id: str
    follows_path: bool            # reference_source path: follow a plan
    plan: PlanLimits              # the time law of untimed plans
    blend_time: float             # [s] a new plan takes over in this long
    goal_tolerance: float         # [m] at rest within it: the goal
    odometry_reliability: str     # QoS of the odometry readers
    views: Views


def law_parameters(law: str, values: Dict[str, Any]):
    """Return the own parameters of ``law`` from parameter values (None if it has none)."""
    own = registry.plugin(law).parameters
    if own is None:
        return None
    prefix = f'{law}.'
    return own(**{f.name: values[prefix + f.name] for f in fields(own)
                  if prefix + f.name in values})


def own_values(config: ControllerConfig) -> Dict[str, Any]:
    """Return every law's own parameters as values: the config's law's, the rest defaults."""
    values = {}
    for plugin in registry.plugins():
        if plugin.parameters is None:
            continue
        own = config.parameters if plugin.name == config.law else plugin.defaults()
        values.update({f'{plugin.name}.{f.name}': getattr(own, f.name)
                       for f in fields(own)})
    return values


def settings_from(values: Dict) -> Settings:
    """Build the typed settings from parameter values; ParameterError if inconsistent."""
    try:
        estimator = EstimatorConfig(**_fields_from(EstimatorConfig, values))
        geometry = DiffDriveGeometry(values['wheel_radius'], values['track_width'],
                                     values['max_wheel_speed'] or float('inf'))
        if values['gain_source'] == 'poles':
            gains = Gains.from_poles(values['natural_frequency_x'], values['damping_x'],
                                     values['natural_frequency_y'], values['damping_y'])
        elif values['gain_source'] == 'lqr':
            gains = Gains.from_lqr(*(values[f'lqr_{name}'] for name in LQR_WEIGHTS))
        else:
            gains = Gains(values['k1'], values['k2'], values['k3'], values['k4'])
        law = ControllerConfig(law=Law(values['law']), gains=gains, geometry=geometry,
                               parameters=law_parameters(values['law'], values),
                               estimator=estimator,
                               **_fields_from(ControllerConfig, values))
        for plugin in registry.plugins():    # the others' too: a change of law takes them
            law_parameters(plugin.name, values)
    except ValueError as error:
        raise ParameterError(str(error)) from None
    if 0.0 < values['visualization_rate'] < MIN_VISUALIZATION_RATE:
        msg = (f"parameter 'visualization_rate' must be 0 (off) or >= "
               f"{MIN_VISUALIZATION_RATE:g}, got {values['visualization_rate']!r}")
        raise ParameterError(msg)
    return Settings(law, values['control_rate'], values['trigger'], values['input_timeout'],
                    values['cmd_vel_stamped'], values['base_frame_id'],
                    follows_path=values['reference_source'] == 'path',
                    plan=plan_limits(values), blend_time=values['path.blend_time'],
                    goal_tolerance=values['goal_tolerance'],
                    odometry_reliability=values['odometry_reliability'],
                    views=Views(values['visualization_rate'], values['driven_path_length'],
                                values['diagnostics_period']))


def plan_limits(values: Dict) -> PlanLimits:
    """Return the time law's limits for untimed plans from the parameter values."""
    return PlanLimits(values['path.max_speed'], values['path.max_acceleration'],
                      values['path.max_lateral_acceleration'], values['path.max_angular_speed'])


def values_from(config: ControllerConfig) -> Dict[str, Any]:
    """
    Return the parameter values that make the node run ``config`` (settings_from's inverse).

    The gains are given as k1..k4 (``gain_source`` gains); the node's own settings (rate,
    trigger, topics' QoS, views) are not part of ``config`` and are left to the caller.
    """
    c = config
    wheel_limit = c.geometry.max_wheel_speed
    return {
        'law': c.law.value, 'gain_source': 'gains',
        'k1': c.gains.k1, 'k2': c.gains.k2, 'k3': c.gains.k3, 'k4': c.gains.k4,
        **_values_of(c), **own_values(c),
        'wheel_radius': c.geometry.wheel_radius, 'track_width': c.geometry.track_width,
        'max_wheel_speed': 0.0 if wheel_limit == float('inf') else wheel_limit,
        **_values_of(c.estimator),
    }


# parameters that are not keys of a scenario's controller section: how the gains are given
# (the section has gains, poles or lqr maps), the base's geometry (its robot section), and
# the node's own plumbing
_NOT_SCENARIO_KEYS = ('law', 'gain_source', 'k1', 'k2', 'k3', 'k4', 'wheel_radius',
                      'track_width', 'max_wheel_speed')


def scenario_keys() -> Dict[str, Spec]:
    """
    Return the scenario file's controller keys and the parameter each is.

    Each key is the node's name of the parameter (``estimator.scale_drift``); a law's own
    parameters (``kanayama.kx``) are keys too, checked by the law's parameters themselves,
    and not listed here.
    """
    own = {spec.name for spec in registry.law_specs()}
    known = values_from(ControllerConfig())
    return {spec.name: spec for spec in specs()
            if spec.name in known and spec.name not in own and
            spec.name not in _NOT_SCENARIO_KEYS}
