"""
A scenario: everything that defines one tracking experiment, validated as a whole.

:func:`scenario_from_dict` turns the plain mapping read from a scenario file into a
:class:`Scenario`. Every mistake (an unknown key, a wrong type, an out-of-range value, a
missing field) raises :class:`ScenarioError` with one line naming the source, the key path
and what is allowed, e.g.
``scenario 'paper_circle.yaml': disturbances[1].start must be >= 0 s, got -2.0``.
The schema itself is documented in docs/scenarios.md.
"""

from dataclasses import asdict, dataclass, fields, MISSING, replace
import math
from typing import Any, Dict, Mapping, Optional, Tuple

from .defaults import REAL_BASE, REAL_BASE_POLES
from .disturbance import (DisturbanceSchedule, ModelUncertainty, OdometryNoise, PoseKick,
                          Push, VelocityDisturbance)
from .estimation import EstimatorConfig
from .laws import ControllerConfig, Gains, Law, registry
from .model import DiffDriveGeometry, Pose2D
from .parameters.controller import RENAMED
from .physics import check_model, PhysicsBase, PhysicsError, unsupported_events
from .plant import Actuators
from .robot import RobotSpec
from .schema import ParameterError, specs_of
from .sensors import Localization, OdometrySource
from .trajectories import TimedPoint, Trajectory, TRAJECTORY_TYPES, Waypoints


class ScenarioError(ValueError):
    """A scenario that cannot be run as written."""


# Bounds of what a scenario may ask for; the nodes accept no more (docs/scenarios.md).
MAX_MAGNITUDE = 1e6           # any number of the file: metres, seconds, gains, ...
MAX_SEED = 2 ** 63 - 1        # a ROS int64 parameter (the simulator node's seed)
MAX_CONTROL_RATE = 1000.0     # [Hz] the controller node's control_rate limit
MAX_PHYSICS_RATE = 100_000.0  # [Hz]
MAX_PLANT_STEPS = 10_000_000  # duration x physics_rate: about 1 GB of run records
# the keys where .inf is meant: no limit, or for the rest of the run
UNBOUNDED_KEYS = ('max_wheel_speed', 'max_wheel_acceleration', 'end')


@dataclass(frozen=True)
class InitialState:
    """The robot's state at t = 0; a field left out takes the reference's value."""

    x: Optional[float] = None        # [m]
    y: Optional[float] = None        # [m]
    theta: Optional[float] = None    # [rad]
    speed: Optional[float] = None    # [m/s]


@dataclass(frozen=True)
class Poles:
    """Closed-loop poles per axis (see Gains.from_poles)."""

    natural_frequency_x: float       # [rad/s]
    damping_x: float
    natural_frequency_y: float       # [rad/s]
    damping_y: float


@dataclass(frozen=True)
class LqrWeights:
    """Weights of the continuous LQR per axis (see Gains.from_lqr)."""

    q_position_x: float              # [1/m^2]
    q_velocity_x: float              # [s^2/m^2]
    r_x: float                       # [s^4/m^2]
    q_position_y: float
    q_velocity_y: float
    r_y: float


@dataclass(frozen=True)
class Scenario:
    """One fully specified experiment."""

    name: str
    trajectory: Trajectory
    duration: float                  # [s]
    control_rate: float              # [Hz]
    physics_rate: float              # [Hz], an integer multiple of control_rate
    initial: InitialState
    controller: ControllerConfig
    robot: DiffDriveGeometry
    disturbances: DisturbanceSchedule
    noise: OdometryNoise
    seed: int
    description: str = ''
    actuators: Actuators = Actuators()
    odometry: OdometrySource = OdometrySource()
    localization: Localization = Localization()
    physics: PhysicsBase = PhysicsBase()

    @property
    def control_period(self) -> float:
        """Return the control period [s]."""
        return 1.0 / self.control_rate

    @property
    def substeps(self) -> int:
        """Return the number of plant steps per control period."""
        return int(round(self.physics_rate / self.control_rate))

    def initial_pose(self) -> Pose2D:
        """Return the robot's initial pose, filled in from the reference at t = 0."""
        start = self.trajectory.sample(0.0)
        i = self.initial
        return Pose2D(start.x if i.x is None else i.x,
                      start.y if i.y is None else i.y,
                      float(start.heading) if i.theta is None else i.theta)

    def initial_speed(self) -> float:
        """Return the robot's initial speed [m/s], the reference's unless given."""
        if self.initial.speed is None:
            return float(self.trajectory.sample(0.0).speed)
        return self.initial.speed

    def robot_spec(self) -> RobotSpec:
        """Return the simulated base of this scenario (plant, actuators, sensors)."""
        return RobotSpec(self.robot, self.disturbances, self.noise, self.control_period,
                         self.substeps, self.initial_pose(), self.initial_speed(), self.seed,
                         self.actuators, self.odometry, self.localization,
                         physics=self.physics)

    def with_settings(self, **values) -> 'Scenario':
        """Return the same scenario with controller keys (law or estimator ones) replaced."""
        c = self.controller
        estimator = {k: v for k, v in values.items() if k in _ESTIMATOR_KEYS}
        law = {k: v for k, v in values.items() if k not in _ESTIMATOR_KEYS}
        return replace(self, controller=replace(c, estimator=replace(c.estimator, **estimator),
                                                **law))

    def with_law(self, law: Law) -> 'Scenario':
        """Return the same scenario run with another variant of eq. (12)."""
        return replace(self, controller=replace(self.controller, law=Law(law)))


DISTURBANCE_TYPES = {
    'velocity': VelocityDisturbance,
    'pose_kick': PoseKick,
    'model_uncertainty': ModelUncertainty,
    'push': Push,
}
# the sections that fill one dataclass each, its fields their keys (docs/scenarios.md's
# reference is made from these tables, :mod:`..boundary.scenario_reference`)
SECTIONS = {
    'initial': InitialState, 'robot': DiffDriveGeometry, 'actuators': Actuators,
    'odometry': OdometrySource, 'localization': Localization, 'noise': OdometryNoise,
    'physics': PhysicsBase,
}
# the top-level keys that are one value each, and their defaults (REQUIRED: none)
REQUIRED = object()
TOP_LEVEL = {'name': REQUIRED, 'description': '', 'duration': REQUIRED,
             'control_rate': REQUIRED, 'physics_rate': 'control_rate', 'seed': 0}
_TOP_KEYS = ('name', 'description', 'trajectory', 'duration', 'control_rate', 'physics_rate',
             'initial', 'controller', 'robot', 'actuators', 'odometry', 'localization',
             'physics', 'disturbances', 'noise', 'seed')   # every key of those and the rest
_REQUIRED_TOP = (*(key for key, default in TOP_LEVEL.items() if default is REQUIRED),
                 'trajectory')


@dataclass(frozen=True)
class _Where:
    """The source and key path of the value being read, for error messages."""

    source: str
    path: str = ''

    def key(self, name: str) -> '_Where':
        return replace(self, path=f'{self.path}.{name}' if self.path else name)

    def index(self, i: int) -> '_Where':
        return replace(self, path=f'{self.path}[{i}]')

    def fail(self, what: str) -> ScenarioError:
        where = f'{self.path} ' if self.path else ''
        return ScenarioError(f'scenario {self.source!r}: {where}{what}')


def _check_keys(data: Mapping[str, Any], where: _Where, allowed: Tuple[str, ...]) -> None:
    unknown = sorted(str(key) for key in set(data) - set(allowed))
    if unknown and unknown[0] in RENAMED_KEYS:
        raise where.key(unknown[0]).fail(
            f'is a name of before; did you mean {RENAMED_KEYS[unknown[0]]!r}? (CHANGELOG)')
    if unknown:
        raise where.key(unknown[0]).fail(
            f'is not a known key (allowed here: {", ".join(allowed)})')


def _mapping(value: Any, where: _Where) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise where.fail(f'must be a mapping, got {type(value).__name__}')
    return value


def _as_text_hint(value: Any) -> str:
    """Say why a number came as a string: quoted, or an exponent YAML 1.1 does not read."""
    if not isinstance(value, str):
        return ''
    try:
        float(value)
    except ValueError:
        return ''
    return (' (a string: quoted, or an exponent without a sign, which YAML reads as text; '
            'write 1.0e+12, not 1.0e12)')


def _number(value: Any, where: _Where) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise where.fail(f'must be a number, got {value!r}{_as_text_hint(value)}')
    key = where.path.rsplit('.', 1)[-1]
    if value == math.inf and key in UNBOUNDED_KEYS:
        return math.inf
    if not math.isfinite(value):
        allowed = ', '.join(UNBOUNDED_KEYS)
        raise where.fail(f'must be a finite number, got {value!r} (.inf is allowed only '
                         f'for {allowed})')
    if abs(value) > MAX_MAGNITUDE:
        raise where.fail(f'must be within +-{MAX_MAGNITUDE:g}, got {value!r}')
    return float(value)


def _integer(value: Any, where: _Where, bound: float = MAX_MAGNITUDE) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise where.fail(f'must be an integer, got {value!r}{_as_text_hint(value)}')
    if abs(value) > bound:
        raise where.fail(f'must be within +-{bound:g}, got {value!r}')
    return value


def _convert(expected: Any, value: Any, where: _Where) -> Any:
    """Check ``value`` against a dataclass field type and return it converted."""
    if expected in (float, Optional[float]):
        if value is None and expected is not float:
            return None
        return _number(value, where)
    if expected is int:
        return _integer(value, where)
    if expected is bool:
        if not isinstance(value, bool):
            raise where.fail(f'must be true or false, got {value!r}')
        return value
    if expected is str:
        if not isinstance(value, str):
            raise where.fail(f'must be a string, got {value!r}')
        return value
    raise where.fail(f'has an unsupported type {expected!r}')  # pragma: no cover


def _build(cls: type, data: Any, where: _Where, *, skip: Tuple[str, ...] = (),
           given: Optional[Mapping[str, Any]] = None,
           keys: Optional[Mapping[str, str]] = None) -> Any:
    """
    Construct the frozen dataclass ``cls`` from a mapping, with located errors.

    :param skip: keys read elsewhere: allowed in ``data``, not converted here
    :param given: field values built elsewhere (nested values), passed on as they are;
        they are no keys of the file
    :param keys: the key of a field in the file where it is not the field's name
        (``estimator.scale_drift``)
    """
    data = _mapping(data, where)
    given = dict(given or {})
    key_of = dict(keys or {})
    wanted = [f for f in fields(cls) if f.name not in skip and f.name not in given]
    names = {key_of.get(f.name, f.name): f.name for f in wanted}
    _check_keys(data, where, tuple(names) + skip)
    kwargs = {}
    for key, name in names.items():
        f = next(f for f in wanted if f.name == name)
        if key not in data:
            if f.default is MISSING and f.default_factory is MISSING:
                raise where.key(key).fail('is required')
            continue
        kwargs[name] = _convert(f.type, data[key], where.key(key))
    kwargs.update(given)
    try:
        return cls(**kwargs)
    except ValueError as error:
        # the value types say 'name must be ...', the checks of a parameter field say
        # "parameter 'group.name' must be ...": locate it under this section
        text = str(error)
        if isinstance(error, ParameterError):
            parameter, rest = text.split("'")[1], text.split("' ", 1)[1]
            text = f"{parameter.rsplit('.', 1)[-1]} {rest}"
        name, said = (text.split(' ', 1) + [''])[:2]
        key = key_of.get(name, name)
        if key in names:
            raise where.key(key).fail(said) from None
        raise where.fail(text) from None


def _points(data: Any, where: _Where) -> Tuple[TimedPoint, ...]:
    """Read waypoints: a list of {x, y, t (optional), yaw (optional)}, all timed or none."""
    if not isinstance(data, list):
        raise where.fail(f'must be a list of {{x, y, t, yaw}} mappings, got {data!r}')
    points = []
    for i, item in enumerate(data):
        at = where.index(i)
        item = _mapping(item, at)
        _check_keys(item, at, ('x', 'y', 't', 'yaw'))
        for key in ('x', 'y'):
            if key not in item:
                raise at.key(key).fail('is required')
            if item[key] is None:
                raise at.key(key).fail('must be a number, got None')
        values = {key: _number(item[key], at.key(key)) if item.get(key) is not None else None
                  for key in ('t', 'x', 'y', 'yaw')}
        for key, value in values.items():
            if value is not None and not math.isfinite(value):
                raise at.key(key).fail(f'must be a finite number, got {value!r}')
        points.append(TimedPoint(values['t'], values['x'], values['y'], values['yaw']))
    stamped = [p.t is not None for p in points]
    if any(stamped) and not all(stamped):
        first = stamped.index(not stamped[0])
        raise where.index(first).key('t').fail(
            'must be given on every point or on none (untimed points get a time law)')
    return tuple(points)


def _trajectory(data: Any, where: _Where) -> Trajectory:
    data = _mapping(data, where)
    kind = data.get('type')
    if not isinstance(kind, str) or kind not in TRAJECTORY_TYPES:
        allowed = ', '.join(TRAJECTORY_TYPES)
        raise where.key('type').fail(f'must be one of {allowed}, path_file, got {kind!r}')
    if kind == 'waypoints':
        if 'points' not in data:
            raise where.key('points').fail('is required')
        points = _points(data['points'], where.key('points'))
        return _build(Waypoints, data, where, skip=('type', 'points', 'file'),
                      given={'points': points})
    return _build(TRAJECTORY_TYPES[kind], data, where, skip=('type',))


_ESTIMATOR_KEYS = tuple(f.name for f in fields(EstimatorConfig))
# the filter's keys are named as on the node: estimator.scale_drift (or a mapping
# estimator: {scale_drift: ...}); the rest of the estimator's are flat there too
FILTER_KEYS = {spec.name.split('.', 1)[1]: spec.name for spec in specs_of(EstimatorConfig)
               if spec.name.startswith('estimator.')}
# the filter's keys as a scenario gave them before they took the node's names
RENAMED_KEYS = {**RENAMED, **FILTER_KEYS}


def _controller(data: Any, where: _Where) -> ControllerConfig:
    # what the file leaves out is the real-base default (core.defaults)
    data = {**REAL_BASE, **_mapping(data, where)}
    if sum(key in data for key in ('gains', 'poles', 'lqr')) > 1:
        raise where.fail('gives more than one of gains, poles and lqr; give one of them')
    law = data.pop('law', Law.FF_FB.value)
    if law not in Law:
        allowed = ', '.join(m.value for m in Law)
        raise where.key('law').fail(f'must be one of {allowed}, got {law!r}')
    own = _law_parameters(data, Law(law), where)
    # the file gives no gains: the real-base poles (core.defaults)
    gains = Gains.from_poles(**REAL_BASE_POLES)
    if 'gains' in data:
        gains = _build(Gains, data.pop('gains'), where.key('gains'))
    elif 'poles' in data:
        poles = _build(Poles, data.pop('poles'), where.key('poles'))
        try:
            gains = Gains.from_poles(poles.natural_frequency_x, poles.damping_x,
                                     poles.natural_frequency_y, poles.damping_y)
        except ValueError as error:
            raise where.key('poles').fail(f'give no stable gains: {error}') from None
    elif 'lqr' in data:
        weights = _build(LqrWeights, data.pop('lqr'), where.key('lqr'))
        try:
            gains = Gains.from_lqr(**asdict(weights))
        except ValueError as error:
            raise where.key('lqr').fail(f'give no gains: {error}') from None
    estimator = _build(EstimatorConfig, _estimator_keys(data, where), where, keys=FILTER_KEYS)
    given = {'law': Law(law), 'estimator': estimator, 'geometry': DiffDriveGeometry(),
             'gains': gains, 'parameters': own}
    config = _build(ControllerConfig, data, where, given=given,
                    skip=('law', 'gains', 'poles', 'lqr'))
    return config


def _namespace(data: Dict[str, Any], name: str, where: _Where) -> Dict[str, Any]:
    """Take the keys of namespace ``name`` out of ``data``: ``name.key`` or ``name: {key}``."""
    nested = data.pop(name, None)
    given = {} if nested is None else dict(_mapping(nested, where.key(name)))
    prefix = f'{name}.'
    for key in [k for k in data if isinstance(k, str) and k.startswith(prefix)]:
        given[key[len(prefix):]] = data.pop(key)
    return given


def _estimator_keys(data: Dict[str, Any], where: _Where) -> Dict[str, Any]:
    """Take the estimator's keys out of ``data``: flat ones, and the filter's namespace."""
    taken = {key: data.pop(key) for key in _ESTIMATOR_KEYS
             if key in data and key not in FILTER_KEYS}
    taken.update({f'estimator.{key}': value
                  for key, value in _namespace(data, 'estimator', where).items()})
    return taken


def _law_parameters(data: Dict[str, Any], law: Law, where: _Where):
    """
    Take the law's own parameters out of ``data`` and return them (None: it has none).

    They are keys by their node names (``kanayama.kx: 5.0``) or a mapping under the law's
    name (``kanayama: {kx: 5.0}``); another law's are refused, since they would not act.
    """
    given = _namespace(data, str(law), where)
    for key in [k for k in data if isinstance(k, str)]:
        other = key.split('.', 1)[0]
        if other in Law and registry.plugin(other).parameters is not None:
            raise where.key(key).fail(f'is a parameter of law {other}, not of {law}, '
                                      'which this controller runs')
    own = registry.plugin(law).parameters
    if own is None:
        if given:
            raise where.key(str(law)).fail(f'law {law} has no parameters of its own')
        return None
    return _build(own, given, where.key(str(law)))


def _disturbances(data: Any, where: _Where) -> DisturbanceSchedule:
    if data is None:
        return DisturbanceSchedule()
    if not isinstance(data, list):
        raise where.fail(f'must be a list, got {type(data).__name__}')
    events = []
    for i, item in enumerate(data):
        at = where.index(i)
        item = _mapping(item, at)
        kind = item.get('type')
        if not isinstance(kind, str) or kind not in DISTURBANCE_TYPES:
            allowed = ', '.join(DISTURBANCE_TYPES)
            raise at.key('type').fail(f'must be one of {allowed}, got {kind!r}')
        events.append(_build(DISTURBANCE_TYPES[kind], item, at, skip=('type',)))
    return DisturbanceSchedule(tuple(events))


def _positive(value: float, where: _Where, unit: str) -> float:
    if not value > 0.0 or value == math.inf:
        raise where.fail(f'must be > 0 {unit}, got {value!r}')
    return value


def _timing(data: Mapping, where: '_Where') -> Tuple[float, float, float]:
    """Return the duration [s] and the control and physics rates [Hz], checked together."""
    duration = _positive(_number(data['duration'], where.key('duration')),
                         where.key('duration'), 's')
    control_rate = _positive(_number(data['control_rate'], where.key('control_rate')),
                             where.key('control_rate'), 'Hz')
    physics_rate = _positive(_number(data.get('physics_rate', control_rate),
                                     where.key('physics_rate')), where.key('physics_rate'), 'Hz')
    if control_rate > MAX_CONTROL_RATE:
        raise where.key('control_rate').fail(
            f"must be <= {MAX_CONTROL_RATE:g} Hz (the controller node's limit), "
            f'got {control_rate!r}')
    if physics_rate > MAX_PHYSICS_RATE:
        raise where.key('physics_rate').fail(
            f'must be <= {MAX_PHYSICS_RATE:g} Hz, got {physics_rate!r}')
    if duration * physics_rate > MAX_PLANT_STEPS:
        raise where.key('duration').fail(
            f'x physics_rate gives {duration * physics_rate:.3g} plant steps, more than '
            f'the {MAX_PLANT_STEPS:.0e} a run may take; shorten it or lower the rate')
    ratio = physics_rate / control_rate
    if ratio < 1.0 or abs(ratio - round(ratio)) > 1e-9:
        raise where.key('physics_rate').fail(
            f'must be an integer multiple of control_rate ({control_rate} Hz), '
            f'got {physics_rate}')
    return duration, control_rate, physics_rate


def _section(data: Mapping[str, Any], name: str, where: _Where) -> Any:
    """Return the dataclass of one section of :data:`SECTIONS`, its defaults if absent."""
    return _build(SECTIONS[name], data.get(name, {}), where.key(name))


def scenario_from_dict(data: Any, *, source: str) -> Scenario:
    """
    Validate a scenario mapping and return the :class:`Scenario`.

    :param data: the mapping as read from a scenario file
    :param source: the file name (or other origin) to name in error messages
    :return: the scenario
    :raises ScenarioError: naming the source, the key and what is allowed
    """
    where = _Where(source)
    data = _mapping(data, where)
    _check_keys(data, where, _TOP_KEYS)
    for key in _REQUIRED_TOP:
        if key not in data:
            raise where.key(key).fail('is required')
    name = _convert(str, data['name'], where.key('name'))
    description = _convert(str, data.get('description', TOP_LEVEL['description']),
                           where.key('description'))
    duration, control_rate, physics_rate = _timing(data, where)
    seed = _integer(data.get('seed', TOP_LEVEL['seed']), where.key('seed'), MAX_SEED)
    if seed < 0:
        raise where.key('seed').fail(f'must be >= 0, got {seed}')
    robot = _section(data, 'robot', where)
    controller = replace(_controller(data.get('controller', {}), where.key('controller')),
                         geometry=robot)
    physics = _section(data, 'physics', where)
    disturbances = _disturbances(data.get('disturbances'), where.key('disturbances'))
    refused = unsupported_events(physics, disturbances.events)
    if refused is not None:
        raise where.key('disturbances').index(refused[0]).key('type').fail(refused[1])
    try:
        check_model(physics, robot)
    except PhysicsError as error:
        name, why = str(error).split(' ', 1)
        raise where.key('physics').key(name).fail(why) from None
    return Scenario(
        name=name,
        description=description,
        trajectory=_trajectory(data['trajectory'], where.key('trajectory')),
        duration=duration,
        control_rate=control_rate,
        physics_rate=physics_rate,
        initial=_section(data, 'initial', where),
        controller=controller,
        robot=robot,
        disturbances=disturbances,
        physics=physics,
        noise=_section(data, 'noise', where),
        seed=seed,
        actuators=_section(data, 'actuators', where),
        odometry=_section(data, 'odometry', where),
        localization=_section(data, 'localization', where),
    )
