"""
The real robot as the simulator moves it: nominal model, actuators, disturbance schedule.

One :func:`plant_step` advances the true state by dt with the command held: the command
goes through the nominal wheel mapping and wheel limits to wheel-rate targets; the wheels
follow them through the actuator dynamics (:class:`Actuators`: a first-order lag and a
wheel acceleration limit; the command dead time is applied by the caller, which knows when
each command was sent); the wheels move the (possibly mis-sized) real base, the active
velocity offsets add on top, and the exact arc of eq. (1) is integrated. Pose kicks due
within the step are applied at its start. The wheel angles are integrated as well: they are
what a wheel encoder counts.

With the default, ideal actuators the wheels take their targets at once, the paper's
kinematic model.
"""

from dataclasses import dataclass
import math
from typing import NamedTuple, Optional, Tuple

from .disturbance import DisturbanceSchedule
from .model import DiffDriveGeometry, Pose2D, Twist2D, unicycle_step


@dataclass(frozen=True)
class Actuators:
    """How the wheels follow their commanded rates; the defaults are ideal (at once)."""

    time_constant: float = 0.0                 # [s] first-order lag of each wheel's rate
    dead_time: float = 0.0                     # [s] from sending a command to its effect
    max_wheel_acceleration: float = math.inf   # [rad/s^2] per wheel

    def __post_init__(self):
        for name, limit in (('time_constant', 10.0), ('dead_time', 10.0)):
            value = getattr(self, name)
            if not (0.0 <= value <= limit):
                msg = f'{name} must be in [0, {limit:g}] s, got {value!r}'
                raise ValueError(msg)
        if not self.max_wheel_acceleration > 0.0:
            msg = (f'max_wheel_acceleration must be > 0 rad/s^2 (inf for no limit), got '
                   f'{self.max_wheel_acceleration!r}')
            raise ValueError(msg)

    @property
    def ideal(self) -> bool:
        """Return whether the wheels take their targets at once (no lag, no limit)."""
        return self.time_constant == 0.0 and self.max_wheel_acceleration == math.inf


def wheel_response(rate: float, target: float, dt: float,
                   actuators: Actuators) -> Tuple[float, float]:
    """
    Return a wheel's rate at the end of a step and its mean over the step [rad/s].

    The first-order lag is solved exactly (rate -> target with time constant tau; the mean
    is the exact integral over dt divided by dt); the acceleration limit then caps the
    change to max_wheel_acceleration dt, the wheel ramping linearly.

    :param rate: the wheel's rate at the start of the step [rad/s]
    :param target: the rate it is commanded to [rad/s]
    :param dt: the step [s], > 0
    :param actuators: lag and acceleration limit
    """
    tau = actuators.time_constant
    if tau > 0.0:
        decay = math.exp(-dt / tau)
        end = target + (rate - target) * decay
        mean = target + (rate - target) * tau / dt * (1.0 - decay)
    else:
        end = mean = target
    step = actuators.max_wheel_acceleration * dt
    if abs(end - rate) > step:
        end = rate + math.copysign(step, end - rate)
        mean = 0.5 * (rate + end)
    return end, mean


class PlantState(NamedTuple):
    """The true state of the simulated base."""

    pose: Pose2D
    twist: Twist2D                  # true body twist during the last step
    wheels: Tuple[float, float]     # [rad/s] wheel rates (left, right) now
    angles: Tuple[float, float]     # [rad] wheel angles (left, right), what encoders count
    efforts: Optional[Tuple[float, float]] = None   # [N m] wheel torques (a physics base's)


def initial_plant_state(pose: Pose2D, speed: float,
                        geometry: DiffDriveGeometry) -> PlantState:
    """Return the state of a base at ``pose`` moving straight at ``speed`` [m/s]."""
    wheels = geometry.wheel_speeds(Twist2D(speed, 0.0))
    return PlantState(pose, Twist2D(speed, 0.0), wheels, (0.0, 0.0))


def plant_step(state: PlantState, command: Twist2D, t: float, dt: float,
               geometry: DiffDriveGeometry, schedule: DisturbanceSchedule,
               actuators: Actuators = Actuators(), t_end: Optional[float] = None
               ) -> PlantState:
    """
    Advance the true robot from t to t + dt [s] under ``command``.

    :param state: true state at t
    :param command: the commanded body twist acting on the wheels, held over the step
    :param t: time at the start of the step [s]
    :param dt: step length [s], > 0
    :param geometry: the nominal geometry the command is converted with
    :param schedule: the disturbances and model uncertainty of the run
    :param actuators: the wheels' dynamics (ideal by default)
    :param t_end: the start of the next step [s], where it is not exactly t + dt in floats
        (a grid time): the kicks of [t, t_end) act in this step, so that consecutive steps
        share no kick
    :return: the true state at t + dt
    """
    pose = state.pose
    for kick in schedule.kicks(t, t + dt if t_end is None else t_end):
        pose = kick.apply(pose)
    targets = geometry.limit_wheel_speeds(*geometry.wheel_speeds(command))
    if actuators.ideal:
        wheels = means = targets
    else:
        (left, left_mean), (right, right_mean) = (
            wheel_response(rate, target, dt, actuators)
            for rate, target in zip(state.wheels, targets))
        wheels, means = (left, right), (left_mean, right_mean)
    realized = schedule.geometry(t, geometry).body_twist(*means)
    offset = schedule.velocity_offset(t)
    twist = Twist2D(realized.v + offset.v, realized.omega + offset.omega)
    angles = (state.angles[0] + means[0] * dt, state.angles[1] + means[1] * dt)
    return PlantState(unicycle_step(pose, twist, dt), twist, wheels, angles)
