"""
A family of scenarios: randomized cases nobody tuned for, to tune on and to judge by.

A controller tuned on one scenario fits that scenario: its pushes, its speed, its base.
:func:`family` draws ``count`` scenarios, each from its own seeded generator, over what a
robot meets in use:

- the trajectory: a circle (either way round) or a figure-eight of random size and speed,
  or a straight line from rest to rest, forwards or out and back in reverse;
- kicks: up to two pose kicks of 0.05 to 0.3 m (a collision, a localization correction)
  and a push along for half a second to a second;
- the base: wheels that slip (the real wheel radius 0.88 to 1.08 of the nominal, the track
  0.85 to 1.15), a speed lag of up to 0.1 s, and in a fifth of the cases a command dead
  time of up to 50 ms, none of which the controller is told of; odometry noise;
- the pose: in a fifth of the cases from a localization source at 5 to 20 Hz arriving up
  to 0.2 s late, over dead-reckoned encoder odometry;
- the start: in a third of the cases late (the reference has run 0.5 to 1.5 s before the
  first odometry), in a third off the reference by up to 0.5 m and turned by any angle.

The *lagging* family (``kind='lagging'``, members ``lagging_<seed>_<index>``) isolates
what a base's actuators do: the same trajectories, from rest on the reference, on a base
whose speed lags by 0.02 to 0.2 s after a dead time of 0 to 80 ms, neither of which the
controller is told of, with wheels up to 5 % off and odometry noise, and nothing else
(no kick, push or late pose).

The *physics* family (``kind='physics'``, members ``physics_<seed>_<index>``) puts the
same kinds of trajectory on bases with mass (``physics.engine: mujoco``): 1 to 30 kg on
the Burger-class model below 4 kg and on the heavy indoor one above, each wheel servo's
torque limit from 1.3 to 6 times what the base needs to accelerate at the controller's
limit (uphill on its slope), tyre friction 0.3 to 1.0, a floor sloped by up to 5 degrees
any way, a speed lag of up to 0.1 s and in half of the cases a dead time of up to 60 ms,
in a third of the cases a payload of 10 to 50 % of the chassis off its centre, and true
wheel radii each within 2 % of the nominal. The odometry is what a base driver reports,
4096-tick encoders integrated with the nominal geometry, whose heading drifts with the
wheels' difference (a tenth of a radian a minute); the pose is a localization source at 10
to 30 Hz, up to 50 ms late, with 0.5 to 2 mm of noise, over it, as a robot with a map or a
motion-capture system has. The trajectories stay within each base's limits (the Burger's
0.22 m/s).

Each scenario runs the controller's defaults (:data:`..core.defaults.REAL_BASE`) on a
TurtleBot-class base. The *training* family (:data:`TRAINING_SEED`) is what ``ddt tune
--family`` tunes on; the *held-out* family (:data:`HELD_OUT_SEED`) is drawn the same way with
another seed, and is the benchmark's ``robust`` suite. The same seed and count give the
same scenarios, run for run.
"""

import math
from typing import Dict, List, NamedTuple, Optional, Tuple

import numpy as np

from ..core.physics import MODELS
from ..core.scenario import Scenario, scenario_from_dict

TRAINING_SEED = 2025
HELD_OUT_SEED = 7919
LAGGING_SEED = 4111
FAMILY_STREAM = 25      # the generator [seed, FAMILY_STREAM, i] draws member i
LAGGING_STREAM = 26     # and [seed, LAGGING_STREAM, i] member i of the lagging family
PHYSICS_SEED = 6007
PHYSICS_STREAM = 27     # and [seed, PHYSICS_STREAM, i] member i of the physics family
PREFIXES = {'robust': 'family', 'lagging': 'lagging',
            'physics': 'physics'}   # the kinds and their members' names
LAGGING_TIME_CONSTANT = (0.02, 0.2)   # [s] the lagging family's lag
LAGGING_DEAD_TIME = (0.0, 0.08)       # [s] and dead time
CONTROL_RATE = 50.0     # [Hz]
PHYSICS_RATE = 200.0    # [Hz]
LIMITS = {'max_linear_speed': 0.3, 'max_angular_speed': 2.84,
          'max_linear_acceleration': 1.0}
ROBOT = {'wheel_radius': 0.033, 'track_width': 0.160, 'max_wheel_speed': 12.0}
SPEEDS = (0.08, 0.25)   # [m/s] the trajectories' cruise or mean speed
GRAVITY = 9.81          # [m/s^2]


class PhysicsClass(NamedTuple):
    """A class of base in the physics family: the model, its geometry, limits and speeds."""

    model: str
    masses: Tuple[float, float]    # [kg] the chassis masses drawn for it
    robot: Dict[str, float]        # the nominal geometry
    limits: Dict[str, float]       # the controller's
    speeds: Tuple[float, float]    # [m/s] the trajectories' cruise or mean speed
    payload_reach: float           # [m] how far off its centre a payload sits at most


PHYSICS_CLASSES = (
    PhysicsClass('burger', (1.0, 4.0),
                 {'wheel_radius': 0.033, 'track_width': 0.160, 'max_wheel_speed': 6.67},
                 {'max_linear_speed': 0.22, 'max_angular_speed': 2.84,
                  'max_linear_acceleration': 1.0}, (0.05, 0.11), 0.04),
    PhysicsClass('heavy', (4.0, 30.0),
                 {'wheel_radius': 0.08, 'track_width': 0.40, 'max_wheel_speed': 12.0},
                 {'max_linear_speed': 0.7, 'max_angular_speed': 2.0,
                  'max_linear_acceleration': 1.0}, (0.1, 0.35), 0.12),
)
PHYSICS_MASS = (1.0, 30.0)          # [kg] the chassis, drawn log-uniform
PHYSICS_TORQUE_MARGIN = (1.3, 6.0)  # the torque limit over what the base needs, log-uniform
PHYSICS_FRICTION = (0.3, 1.0)
PHYSICS_SLOPE = 5.0                 # [deg] at most
PHYSICS_RADIUS_SPREAD = 0.02        # each true wheel radius within this of the nominal
PHYSICS_RATE_MUJOCO = 1000.0        # [Hz] the engine's step
PHYSICS_FIX_RATE = (10.0, 30.0)     # [Hz] the localization's rate,
PHYSICS_FIX_LATENCY = (0.0, 0.05)   # [s] its latency
PHYSICS_FIX_STD = (0.0005, 0.002)   # [m, rad] and its noise


def _trajectory(rng: np.random.Generator, speeds: Tuple[float, float] = SPEEDS
                ) -> Tuple[Dict[str, object], float]:
    """Draw a trajectory and the duration that shows it: (trajectory, duration [s])."""
    kind = rng.choice(['circle', 'figure_eight', 'line', 'reverse'], p=[0.3, 0.3, 0.2, 0.2])
    speed = float(rng.uniform(*speeds))         # [m/s] cruise or mean speed
    if kind == 'circle':
        radius = float(rng.uniform(0.4, 2.0))
        return {'type': 'circle', 'radius': radius, 'period': 2.0 * math.pi * radius / speed,
                'direction': str(rng.choice(['ccw', 'cw']))}, 30.0
    if kind == 'figure_eight':
        a = float(rng.uniform(0.6, 1.6))
        b = a * float(rng.uniform(0.3, 0.7))
        # one lap is about 2 pi sqrt((a^2 + 4 b^2) / 2) long
        length = 2.0 * math.pi * math.sqrt((a * a + 4.0 * b * b) / 2.0)
        return {'type': 'figure_eight', 'amplitude_x': a, 'amplitude_y': b,
                'period': length / speed}, 30.0
    length = float(rng.uniform(1.5, 4.0))
    profile = 'trapezoid' if kind == 'line' else 'reverse'
    legs = 1 if kind == 'line' else 2
    duration = legs * (length / speed + speed / 0.5) + 6.0
    return {'type': 'line', 'profile': profile, 'speed': speed, 'length': length,
            'max_acceleration': 0.5, 'heading': float(rng.uniform(-math.pi, math.pi))}, \
        min(duration, 60.0)


def member(seed: int, index: int, kind: str = 'robust') -> Scenario:
    """Return member ``index`` of the family of ``seed`` (see the module doc)."""
    name = member_name(seed, index, kind)
    return scenario_from_dict(document(seed, index, kind), source=name)


def member_name(seed: int, index: int, kind: str = 'robust') -> str:
    """Return the name of member ``index`` of the family of ``seed`` (and ``kind``)."""
    return f'{PREFIXES[kind]}_{seed}_{index:03d}'


def parse_name(name: str) -> Optional[Tuple]:
    """
    Return the member a name names, None for any other name.

    :return: (seed, index) of the robust family, (seed, index, kind) of the others
    """
    parts = name.split('_')
    kinds = {prefix: kind for kind, prefix in PREFIXES.items()}
    if len(parts) != 3 or parts[0] not in kinds or not all(p.isdigit() for p in parts[1:]):
        return None
    kind = kinds[parts[0]]
    return (int(parts[1]), int(parts[2])) + (() if kind == 'robust' else (kind,))


def document(seed: int, index: int, kind: str = 'robust') -> Dict[str, object]:
    """Return member ``index`` of the family of ``seed`` as a scenario file's mapping."""
    if kind == 'lagging':
        return _lagging_document(seed, index)
    if kind == 'physics':
        return _physics_document(seed, index)
    if kind != 'robust':
        msg = f'a family is one of {", ".join(PREFIXES)}, got {kind!r}'
        raise ValueError(msg)
    rng = np.random.default_rng([seed, FAMILY_STREAM, index])
    trajectory, duration = _trajectory(rng)
    disturbances = _robust_disturbances(rng, duration)
    actuators: Dict[str, float] = {'time_constant': float(rng.uniform(0.0, 0.1))}
    if rng.uniform() < 0.2:
        actuators['dead_time'] = float(rng.uniform(0.01, 0.05))
    controller: Dict[str, object] = {'law': 'ff_fb', **LIMITS}
    data: Dict[str, object] = {}
    if rng.uniform() < 0.2:
        controller['pose_source'] = 'localization'
        data['odometry'] = {'pose': 'encoders', 'twist': 'encoders',
                            'encoder_resolution': 4096}
        data['localization'] = {'rate': float(rng.uniform(5.0, 20.0)),
                                'latency': float(rng.uniform(0.0, 0.2)),
                                'position_std': 0.003, 'heading_std': 0.003}
    initial = _robust_start(rng, trajectory)
    noise = {'position_std': float(rng.uniform(0.0005, 0.003)),
             'heading_std': float(rng.uniform(0.0005, 0.003))}
    name = member_name(seed, index)
    data.update({
        'name': name, 'description': f'member {index} of the scenario family of seed {seed}',
        'trajectory': trajectory, 'duration': duration, 'control_rate': CONTROL_RATE,
        'physics_rate': PHYSICS_RATE, 'controller': controller, 'robot': dict(ROBOT),
        'actuators': actuators, 'disturbances': disturbances, 'noise': noise,
        'seed': int(rng.integers(0, 2 ** 31 - 1))})
    offset = {key: initial.pop(key) for key in ('offset_x', 'offset_y', 'turn')
              if key in initial}
    if offset:
        # off the reference's start: its pose moved and turned
        start_pose = scenario_from_dict({**data, 'initial': {}},
                                        source=name).initial_pose()
        initial.update(x=start_pose.x + offset['offset_x'],
                       y=start_pose.y + offset['offset_y'],
                       theta=start_pose.theta + offset['turn'])
    data['initial'] = initial
    return data


def _robust_disturbances(rng: np.random.Generator, duration: float) -> List[Dict[str, object]]:
    """Return a wrong model, zero to two kicks and maybe a push, drawn from ``rng``."""
    disturbances: List[Dict[str, object]] = [
        {'type': 'model_uncertainty', 'start': 0.0,
         'wheel_radius_scale': float(rng.uniform(0.88, 1.08)),
         'track_width_scale': float(rng.uniform(0.85, 1.15))}]
    for _ in range(int(rng.integers(0, 3))):
        size, bearing = float(rng.uniform(0.05, 0.3)), float(rng.uniform(-math.pi, math.pi))
        disturbances.append({'type': 'pose_kick',
                             'time': float(rng.uniform(0.2, 0.6)) * duration,
                             'x': size * math.cos(bearing), 'y': size * math.sin(bearing),
                             'theta': float(rng.uniform(-0.3, 0.3))})
    if rng.uniform() < 0.5:
        disturbances.append({'type': 'velocity', 'start': float(rng.uniform(0.2, 0.6)) * duration,
                             'duration': float(rng.uniform(0.5, 1.0)),
                             'linear': float(rng.uniform(-0.1, 0.1)),
                             'angular': float(rng.uniform(-0.5, 0.5))})
    return disturbances


def _robust_start(rng: np.random.Generator, trajectory: Dict[str, object]) -> Dict[str, float]:
    """
    Return how the robot starts: on the reference, late, or off it (offset and turn).

    A late start sets the trajectory's phase: the reference has run 0.5 to 1.5 s when the
    robot starts where it began.
    """
    initial: Dict[str, float] = {'speed': 0.0}
    start = rng.uniform()
    if start < 1.0 / 3.0 and trajectory['type'] != 'line':
        # the phase moves the reference ahead, the robot stays at phase 0
        late = float(rng.uniform(0.5, 1.5))
        sample = scenario_from_dict({'name': 'x', 'trajectory': trajectory, 'duration': 1.0,
                                     'control_rate': CONTROL_RATE},
                                    source='family').trajectory.sample(0.0)
        # phi = phase + w t turns the way of ``direction``: the phase goes that way too
        turn = -1.0 if trajectory.get('direction') == 'cw' else 1.0
        trajectory['phase'] = turn * 2.0 * math.pi * late / trajectory['period']
        initial.update(x=float(sample.x), y=float(sample.y), theta=float(sample.heading))
    elif start < 2.0 / 3.0:
        distance = float(rng.uniform(0.1, 0.5))
        bearing = float(rng.uniform(-math.pi, math.pi))
        initial.update(offset_x=distance * math.cos(bearing),
                       offset_y=distance * math.sin(bearing),
                       turn=float(rng.uniform(-math.pi, math.pi)))
    return initial


def _lagging_document(seed: int, index: int) -> Dict[str, object]:
    """Return member ``index`` of the lagging family of ``seed`` (see the module doc)."""
    rng = np.random.default_rng([seed, LAGGING_STREAM, index])
    trajectory, duration = _trajectory(rng)
    name = member_name(seed, index, 'lagging')
    return {
        'name': name, 'description': f'member {index} of the lagging family of seed {seed}',
        'trajectory': trajectory, 'duration': duration, 'control_rate': CONTROL_RATE,
        'physics_rate': PHYSICS_RATE, 'controller': {'law': 'ff_fb', **LIMITS},
        'robot': dict(ROBOT),
        'actuators': {'time_constant': float(rng.uniform(*LAGGING_TIME_CONSTANT)),
                      'dead_time': float(rng.uniform(*LAGGING_DEAD_TIME))},
        'disturbances': [{'type': 'model_uncertainty', 'start': 0.0,
                          'wheel_radius_scale': float(rng.uniform(0.95, 1.05)),
                          'track_width_scale': float(rng.uniform(0.95, 1.05))}],
        'noise': {'position_std': float(rng.uniform(0.0005, 0.002)),
                  'heading_std': float(rng.uniform(0.0005, 0.002))},
        'initial': {'speed': 0.0},
        'seed': int(rng.integers(0, 2 ** 31 - 1))}


def _physics_document(seed: int, index: int) -> Dict[str, object]:
    """Return member ``index`` of the physics family of ``seed`` (see the module doc)."""
    rng = np.random.default_rng([seed, PHYSICS_STREAM, index])
    mass = float(math.exp(rng.uniform(*np.log(PHYSICS_MASS))))
    base = next(c for c in PHYSICS_CLASSES if c.masses[0] <= mass <= c.masses[1])
    trajectory, duration = _trajectory(rng, base.speeds)
    slope = math.radians(float(rng.uniform(0.0, PHYSICS_SLOPE)))
    physics: Dict[str, object] = {
        'engine': 'mujoco', 'model': base.model, 'mass': mass,
        'friction': float(rng.uniform(*PHYSICS_FRICTION)),
        'slope': slope, 'slope_heading': float(rng.uniform(-math.pi, math.pi))}
    loaded = mass
    if rng.uniform() < 1.0 / 3.0:
        payload = mass * float(rng.uniform(0.1, 0.5))
        bearing = float(rng.uniform(-math.pi, math.pi))
        reach = base.payload_reach * float(rng.uniform(0.3, 1.0))
        physics.update(payload=payload, payload_x=reach * math.cos(bearing),
                       payload_y=reach * math.sin(bearing))
        loaded += payload
    radius = base.robot['wheel_radius']
    physics.update({side: radius * float(rng.uniform(1.0 - PHYSICS_RADIUS_SPREAD,
                                                     1.0 + PHYSICS_RADIUS_SPREAD))
                    for side in ('wheel_radius_left', 'wheel_radius_right')})
    # what each wheel needs to accelerate the base at the controller's limit uphill: its
    # half of the mass and the wheel's own inertia about the axle, the motor's armature and
    # the tyre's as a disc's (the model's sphere has 0.4 m r^2: the need errs high)
    acceleration = base.limits['max_linear_acceleration']
    model = MODELS[base.model]
    total = loaded + 2.0 * model.wheel_mass
    inertia = model.armature + 0.5 * model.wheel_mass * radius ** 2
    need = (0.5 * total * radius * (acceleration + GRAVITY * math.sin(slope)) +
            inertia * acceleration / radius)
    physics['torque_limit'] = need * float(math.exp(rng.uniform(*np.log(
        PHYSICS_TORQUE_MARGIN))))
    actuators: Dict[str, float] = {'time_constant': float(rng.uniform(0.0, 0.1))}
    if rng.uniform() < 0.5:
        actuators['dead_time'] = float(rng.uniform(0.0, 0.06))
    fix_std = float(rng.uniform(*PHYSICS_FIX_STD))
    localization = {'rate': float(rng.uniform(*PHYSICS_FIX_RATE)),
                    'latency': float(rng.uniform(*PHYSICS_FIX_LATENCY)),
                    'position_std': fix_std, 'heading_std': fix_std}
    name = member_name(seed, index, 'physics')
    return {
        'name': name, 'description': f'member {index} of the physics family of seed {seed}',
        'trajectory': trajectory, 'duration': duration, 'control_rate': CONTROL_RATE,
        'physics_rate': PHYSICS_RATE_MUJOCO,
        'controller': {'law': 'ff_fb', 'pose_source': 'localization', **base.limits},
        'robot': dict(base.robot), 'actuators': actuators, 'physics': physics,
        'odometry': {'pose': 'encoders', 'twist': 'encoders', 'encoder_resolution': 4096},
        'localization': localization,
        'initial': {'speed': 0.0},
        'seed': int(rng.integers(0, 2 ** 31 - 1))}


def family(count: int, seed: int = TRAINING_SEED, kind: str = 'robust') -> List[Scenario]:
    """Return the first ``count`` members of the family of ``seed`` (and ``kind``)."""
    if count < 1:
        msg = f'a family needs count >= 1 scenarios, got {count!r}'
        raise ValueError(msg)
    return [member(seed, index, kind) for index in range(count)]
