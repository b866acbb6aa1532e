"""
A simulated base as a whole: the plant, its actuators, its sensors and their timing.

:class:`SimulatedRobot` is the one implementation behind the offline runner and the
simulator node. It integrates the true state (:func:`.plant.plant_step`) on a fixed physics
grid, splitting a step wherever something happens inside it: a command takes effect (it was
sent ``dead_time`` earlier), the odometry is sampled (every period), the localization
source is sampled (at its own rate). Each sample becomes a reading with the time it
describes, its header stamp (on the base's clock for odometry) and the time it is
delivered; :meth:`SimulatedRobot.deliveries` hands out those that have arrived.

With the default, ideal base (no latency, no dead time, ideal actuators, odometry from the
truth) every reading is delivered when it is sampled and every command acts at once: the
paper's model, step for step as the runner did before these features existed. With a
physics engine (``RobotSpec.physics``, :mod:`.physics`) the same timing holds on the
engine's fixed steps: commands act and samples are taken at grid points.
"""

import bisect
from dataclasses import dataclass
import math
from typing import List, NamedTuple, Optional, Tuple, Union

import numpy as np

from .disturbance import DisturbanceSchedule, OdometryNoise
from .model import DiffDriveGeometry, Pose2D, Twist2D
from .physics import MujocoPlant, PhysicsBase
from .plant import Actuators, initial_plant_state, plant_step, PlantState
from .sensors import EncoderOdometry, Localization, OdometrySource

VARIANCE_FLOOR = 1e-9   # reported variance of a channel without noise
TIME_EPS = 1e-12        # [s] two instants closer than this are the same instant
SAME_ULPS = 4           # or closer than this many ulps of their value (long runs)


class OdometryReading(NamedTuple):
    """One odometry message as the base sends it."""

    sample_time: float                       # [s] run time it describes
    stamp: float                             # [s] header stamp, on the base's clock
    delivery: float                          # [s] run time it arrives
    pose: Pose2D
    twist: Twist2D
    pose_variance: Tuple[float, float, float]
    twist_variance: Tuple[float, float]
    truth: PlantState                        # the true state at sample_time


class PoseFix(NamedTuple):
    """One localization message."""

    sample_time: float                       # [s] run time it describes
    stamp: float                             # [s] header stamp
    delivery: float                          # [s] run time it arrives
    pose: Pose2D
    variance: Tuple[float, float, float]


Reading = Union[OdometryReading, PoseFix]


def _delivery(reading: Reading) -> float:
    return reading.delivery


@dataclass(frozen=True)
class RobotSpec:
    """Everything that defines a simulated base and its sensors."""

    geometry: DiffDriveGeometry
    schedule: DisturbanceSchedule
    noise: OdometryNoise
    period: float                            # [s] odometry period
    substeps: int                            # physics steps per period
    initial_pose: Pose2D
    initial_speed: float                     # [m/s]
    seed: int
    actuators: Actuators = Actuators()
    odometry: OdometrySource = OdometrySource()
    localization: Localization = Localization()
    schedule_start: float = 0.0              # [s] run time at which the schedule's t = 0
    physics: PhysicsBase = PhysicsBase()     # the kinematic plant, or a physics engine's


class SimulatedRobot:
    """The true base, moved by commands and sampled by its sensors (see module doc)."""

    def __init__(self, spec: RobotSpec):
        self.spec = spec
        self.t = 0.0                 # [s] run time the state belongs to
        self.plant: Optional[MujocoPlant] = None    # the physics engine's, if it moves it
        if spec.physics.physical:
            self.plant = MujocoPlant(spec.physics, spec.geometry, spec.period / spec.substeps,
                                     spec.initial_pose, spec.initial_speed, spec.actuators,
                                     spec.schedule.scales_at_start())
        else:
            self._state = initial_plant_state(spec.initial_pose, spec.initial_speed,
                                              spec.geometry)
        self._h = spec.period / spec.substeps
        self._grid = 1               # index of the next physics grid point
        self._effective: List[float] = []      # when each queued command takes effect
        self._commands: List[Twist2D] = []
        self._next_odometry = 0      # index of the next odometry sample
        self._next_fix = 0           # index of the next localization sample
        self._outbox: List[Reading] = []
        self.last_sample: Optional[OdometryReading] = None   # the newest odometry sampled
        # one generator per source, so switching one on leaves the others' draws alone
        self._rng_noise = np.random.default_rng(spec.seed)
        self._rng_timing = np.random.default_rng([spec.seed, 1])
        self._rng_encoders = np.random.default_rng([spec.seed, 2])
        self._rng_localization = np.random.default_rng([spec.seed, 3])
        self._encoders = EncoderOdometry(spec.odometry, spec.geometry, spec.initial_pose,
                                         self.state.angles)

    # --- commands -------------------------------------------------------------------------

    def command(self, sent: float, twist: Twist2D) -> None:
        """
        Queue a command sent at run time ``sent`` [s]; it acts after the dead time.

        The instant it acts is put on the physics grid when it is that grid point in all
        but rounding (a dead time of whole periods): sent + dead_time in floats is off a
        sample instant by an ulp, and instants taken from each other would drift apart.
        """
        effective = self._on_grid(sent + self.spec.actuators.dead_time)
        # a later command replaces any queued one that would act after it
        index = bisect.bisect_left(self._effective, effective)
        del self._effective[index:], self._commands[index:]
        self._effective.append(effective)
        self._commands.append(twist)

    def active_command(self, t: float) -> Optional[Twist2D]:
        """Return the command acting at run time t [s], None before the first."""
        index = bisect.bisect_right(self._effective, t + TIME_EPS) - 1
        if index < 0:
            return None
        if index > 0:
            # what has acted is history: keep the queue short
            del self._effective[:index], self._commands[:index]
        return self._commands[0]

    # --- time -----------------------------------------------------------------------------

    def _grid_time(self, index: int) -> float:
        # the same arithmetic as period k plus substep j, so ideal runs keep their numbers
        k, j = divmod(index, self.spec.substeps)
        return k * self.spec.period + j * self._h

    def _on_grid(self, t: float) -> float:
        """Return the physics grid point that ``t`` [s] is in all but rounding, else t."""
        grid = self._grid_time(int(round(t / self._h)))
        return grid if abs(grid - t) <= max(TIME_EPS, SAME_ULPS * math.ulp(t)) else t

    def _odometry_time(self, index: int) -> float:
        return index * self.spec.period

    def _fix_time(self, index: int) -> float:
        return index / self.spec.localization.rate

    def advance_to(self, t_end: float) -> None:
        """Integrate the true state up to run time ``t_end`` [s], sampling on the way."""
        if self.plant is not None:
            self._advance_physics(t_end)
            return
        spec = self.spec
        grid_next = self._grid_time(self._grid)
        while True:
            t = self.t
            # instants up to `after` are now: a sample due by then is taken here, and only
            # later instants are candidates for the next one (one comparison for both, so
            # none falls between them and is never reached)
            after = t + TIME_EPS
            self._sample_due(after)
            if t >= t_end - TIME_EPS:
                return
            # the next instant anything happens: a grid point, an odometry or localization
            # sample, a command taking effect, or the end
            candidates = [grid_next, self._odometry_time(self._next_odometry)]
            if spec.localization.enabled:
                candidates.append(self._fix_time(self._next_fix))
            index = bisect.bisect_right(self._effective, after)
            if index < len(self._effective):
                candidates.append(self._effective[index])
            t_next = t_end
            for candidate in candidates:
                if after < candidate < t_next:
                    t_next = candidate
            command = self.active_command(t)
            if command is None:
                # no command yet: the wheels keep their rates
                command = spec.geometry.body_twist(*self.state.wheels)
            whole = t_next == grid_next and t == self._grid_time(self._grid - 1)
            # a whole grid step is exactly period / substeps, as the ideal runner had it
            dt = self._h if whole else t_next - t
            start = spec.schedule_start
            self._state = plant_step(self._state, command, t - start, dt, spec.geometry,
                                     spec.schedule, spec.actuators, t_end=t_next - start)
            self.t = t_next
            while grid_next <= t_next + TIME_EPS:
                self._grid += 1
                grid_next = self._grid_time(self._grid)

    def _advance_physics(self, t_end: float) -> None:
        """
        Step the physics engine over the grid points up to ``t_end`` [s], sampling on the way.

        The engine takes whole steps only: a command acts from the first grid point at or
        after the instant it takes effect, a sample is taken at the first grid point at or
        after its instant, and the base stops at the last grid point before ``t_end`` when
        that falls between two.
        """
        spec, plant = self.spec, self.plant
        start = spec.schedule_start
        while True:
            after = self.t + TIME_EPS
            self._sample_due(after)
            grid_next = self._grid_time(self._grid)
            if self.t >= t_end - TIME_EPS or grid_next > t_end + TIME_EPS:
                return
            for kick in spec.schedule.kicks(self.t - start, grid_next - start):
                plant.kick(kick.x, kick.y, kick.theta)
            plant.step(self.active_command(self.t),
                       spec.schedule.push_force(self.t - start))
            self.t = grid_next
            self._grid += 1

    @property
    def state(self) -> PlantState:
        """Return the true state now (of the physics engine, when it moves the base)."""
        return self._state if self.plant is None else self.plant.state

    # --- sensors --------------------------------------------------------------------------

    def _sample_due(self, after: float) -> None:
        """Take every sample due at or before ``after`` [s], the present instant."""
        sampled = False
        if self._odometry_time(self._next_odometry) <= after:
            self.last_sample = self._sample_odometry()
            self._outbox.append(self.last_sample)
            self._next_odometry += 1
            sampled = True
        if self.spec.localization.enabled and self._fix_time(self._next_fix) <= after:
            loc = self.spec.localization
            self._outbox.append(PoseFix(
                self.t, self.t, self.t + loc.latency,
                loc.measure(self.state.pose, self._rng_localization),
                loc.variance(VARIANCE_FLOOR)))
            self._next_fix += 1
            sampled = True
        if sampled:
            self._outbox.sort(key=_delivery)

    def _sample_odometry(self) -> OdometryReading:
        spec, source = self.spec, self.spec.odometry
        pose, twist = self.state.pose, self.state.twist
        if source.uses_encoders:
            if self._next_odometry == 0:
                encoder_pose = spec.initial_pose
                encoder_twist = spec.geometry.body_twist(*self.state.wheels)
            else:
                encoder_pose, encoder_twist = self._encoders.read(
                    self.state.angles, spec.period, self._rng_encoders)
            pose = encoder_pose if source.pose == 'encoders' else pose
            twist = encoder_twist if source.twist == 'encoders' else twist
        measured_pose, measured_twist = spec.noise.corrupt(pose, twist, self._rng_noise)
        delay = source.delivery_delay(self._rng_timing, spec.period)
        return OdometryReading(self.t, self.t + source.clock_offset, self.t + delay,
                               measured_pose, measured_twist,
                               spec.noise.pose_variance(VARIANCE_FLOOR),
                               spec.noise.twist_variance(VARIANCE_FLOOR), self.state)

    def deliveries(self, t: float) -> List[Reading]:
        """Return the readings delivered by run time t [s], oldest delivery first."""
        count = 0
        while count < len(self._outbox) and self._outbox[count].delivery <= t + TIME_EPS:
            count += 1
        due, self._outbox = self._outbox[:count], self._outbox[count:]
        return due
