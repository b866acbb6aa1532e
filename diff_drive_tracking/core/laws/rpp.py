"""
Nav2's Regulated Pure Pursuit: follow the reference's path, not its clock.

S. Macenski, S. Singh, F. Martin, J. Gines, "Regulated Pure Pursuit for Robot Path
Tracking", Autonomous Robots 47 (2023), and its implementation in Nav2
(``nav2_regulated_pure_pursuit_controller``). The law sees the trajectory as a path: the
reference's positions over its whole span (:class:`~.base.Preview`), resampled every
PATH_SPACING metres, as a planner would publish it. Each cycle:

1. the path is pruned to the pose nearest the robot, searched for no further along the path
   than SEARCH_DISTANCE from the last one (progress is never lost to a crossing), and cut
   at the first pose more than LOCAL_EXTENT from the robot (Nav2's local costmap);
2. the lookahead distance is |v| ``rpp.lookahead_time``, clamped to
   [``rpp.min_lookahead_dist``, ``rpp.max_lookahead_dist``] (velocity-scaled), or
   ``rpp.lookahead_dist`` when velocity scaling is off;
3. the carrot is where the path first leaves the circle of that radius about the robot
   (interpolated on the segment that crosses it), or the path's last pose;
4. kappa = 2 y_c / (x_c^2 + y_c^2), with the carrot (x_c, y_c) in the robot's frame;
5. rotate to heading: with the carrot (the goal) within the goal tolerance, the robot turns
   on the spot to the goal's yaw, and once it got there it keeps doing so (Nav2's stateful
   default); with the carrot more than ``rpp.rotate_to_heading_min_angle`` off the robot's
   heading it turns on the spot towards it. Turning on the spot is at
   ``rpp.rotate_to_heading_angular_vel``, its change bounded by ``rpp.max_angular_accel``,
   and slowed so as to stop at the angle, sqrt(2 alpha |angle|);
6. otherwise the speed is ``rpp.desired_linear_vel`` regulated: by curvature below the
   radius ``rpp.regulated_linear_scaling_min_radius`` (v (1 - |R - R_min| / R_min)), never
   below ``rpp.regulated_linear_scaling_min_speed``; then on approach, where less than
   ``rpp.approach_velocity_scaling_dist`` of path is left, by the distance to its last pose
   over that distance, never below ``rpp.min_approach_linear_velocity``; omega = v kappa.

The goal checker that ends a Nav2 run (its SimpleGoalChecker) is part of the law here: at
rest within ``rpp.goal_tolerance`` of the last pose and ``rpp.yaw_goal_tolerance`` of its
yaw, the law commands zero for good.

The parameters default to Nav2's (Jazzy) values, with two exceptions said here once: the
lookahead is velocity-scaled (Nav2's switch is off by default; velocity scaling is the
adaptive lookahead its paper describes), and the goal tolerance is this package's 5 cm
(Nav2's goal checker takes 25 cm), so that a run is judged at its end as every law's is.
Nav2's proximity regulation (slowing near obstacles by the costmap's cost) and its
collision check have no costmap to read here and are left out; its reversing
(``allow_reversing``, off by default) is taken as it is, with rotate to heading off.

The command goes through the limits every law shares (:func:`.limits.limit_command`);
Nav2 leaves the acceleration to a velocity smoother, and the shared limit is that.
"""

from dataclasses import dataclass
import math
from typing import NamedTuple, Optional, Tuple

import numpy as np

from . import registry
from .base import LawStep, MeasuredState, Preview, TrackingLaw
from .feedforward_feedback import ControllerConfig
from .limits import limit_command
from ..model import wrap_angle
from ..schema import check_fields, parameter, ParameterError
from ..trajectories import ReferenceSample

PATH_SPACING = 0.05     # [m] between the poses of the path (a planner's 5 cm grid)
FINE_STEP = 0.01        # [s] the reference is sampled this finely before resampling
MAX_FINE = 200_000      # samples at most (a long run is sampled more coarsely)
SEARCH_DISTANCE = 1.5   # [m] Nav2's max_robot_pose_search_dist (half its 3 m local costmap)
LOCAL_EXTENT = 1.5      # [m] the path is cut where it first leaves this far from the robot
MIN_CARROT = 0.001      # [m^2] a carrot nearer than sqrt of this gives no curvature
REST = 0.01             # [m/s] slower than this the robot is at rest (goal check)


@dataclass(frozen=True)
class RppParameters:
    """Nav2's parameters of Regulated Pure Pursuit, by Nav2's names (``rpp.*``)."""

    desired_linear_vel: float = parameter(
        0.5,
        'The speed it drives the path at [m/s] (Nav2 desired_linear_vel); it does not '
        'keep the clock.',
        0.0, 20.0, exclusive_minimum=True, unit='m/s')
    lookahead_dist: float = parameter(
        0.6,
        'Lookahead distance without velocity scaling [m].',
        0.0, 10.0, exclusive_minimum=True, unit='m')
    min_lookahead_dist: float = parameter(
        0.3,
        'Floor of the velocity-scaled lookahead [m].',
        0.0, 10.0, exclusive_minimum=True, unit='m')
    max_lookahead_dist: float = parameter(
        0.9,
        'Ceiling of the velocity-scaled lookahead [m].',
        0.0, 10.0, exclusive_minimum=True, unit='m')
    lookahead_time: float = parameter(
        1.5,
        'The lookahead is the speed times this [s].',
        0.0, 10.0, exclusive_minimum=True, unit='s')
    use_velocity_scaled_lookahead_dist: bool = parameter(
        True,
        "Scale the lookahead with the speed (Nav2's default is off; on is the adaptive "
        'lookahead of its paper).')
    rotate_to_heading_angular_vel: float = parameter(
        1.8,
        'Yaw rate of a turn on the spot [rad/s].',
        0.0, 50.0, exclusive_minimum=True, unit='rad/s')
    use_rotate_to_heading: bool = parameter(
        True,
        'Turn on the spot towards a path far off the heading, and to the goal yaw at '
        'the goal.')
    rotate_to_heading_min_angle: float = parameter(
        0.785,
        'A carrot further off the heading than this [rad] is turned to on the spot.',
        0.0, 3.1416, unit='rad')
    max_angular_accel: float = parameter(
        3.2,
        'Bound of the yaw acceleration of a turn on the spot [rad/s^2].',
        0.0, 100.0, exclusive_minimum=True, unit='rad/s^2')
    use_regulated_linear_velocity_scaling: bool = parameter(
        True,
        'Slow down on tight curves.')
    regulated_linear_scaling_min_radius: float = parameter(
        0.9,
        'Curves tighter than this radius [m] are taken slower.',
        0.0, 100.0, exclusive_minimum=True, unit='m')
    regulated_linear_scaling_min_speed: float = parameter(
        0.25,
        'The curvature regulation slows down to no less than this [m/s].',
        0.0, 20.0, unit='m/s')
    approach_velocity_scaling_dist: float = parameter(
        0.6,
        'With less path left than this [m] the speed scales with the distance to the '
        'goal.',
        0.0, 100.0, unit='m')
    min_approach_linear_velocity: float = parameter(
        0.05,
        'Floor of the approach speed [m/s].',
        0.0, 20.0, unit='m/s')
    allow_reversing: bool = parameter(
        False,
        'Drive backwards to a carrot behind the robot (needs rpp.use_rotate_to_heading '
        'false).')
    goal_tolerance: float = parameter(
        0.05,
        "The goal checker's distance [m] (Nav2's xy_goal_tolerance is 0.25); within it "
        'the robot turns to the goal yaw.',
        0.0, 100.0, exclusive_minimum=True, unit='m')
    yaw_goal_tolerance: float = parameter(
        0.25,
        "The goal checker's yaw tolerance [rad]; then the law stops for good.",
        0.0, 3.1416, exclusive_minimum=True, unit='rad')

    def __post_init__(self):
        check_fields(self, 'rpp')
        if self.min_lookahead_dist > self.max_lookahead_dist:
            msg = (f'rpp.min_lookahead_dist ({self.min_lookahead_dist!r} m) must not exceed '
                   f'rpp.max_lookahead_dist ({self.max_lookahead_dist!r} m)')
            raise ParameterError(msg)
        if self.allow_reversing and self.use_rotate_to_heading:
            msg = ('rpp.allow_reversing and rpp.use_rotate_to_heading cannot both be true '
                   '(as in Nav2): a carrot behind the robot is either driven to backwards or '
                   'turned to')
            raise ParameterError(msg)


class RppPath(NamedTuple):
    """The path a preview makes: poses every PATH_SPACING metres and the goal's yaw."""

    x: np.ndarray           # [m]
    y: np.ndarray           # [m]
    length: np.ndarray      # [m] the path's length up to each pose
    goal_yaw: float         # [rad]


class RppMemory(NamedTuple):
    """What the law keeps between periods."""

    v: float                    # [m/s] the last commanded speed
    omega: float = 0.0          # [rad/s] the last commanded yaw rate
    saturated: bool = False     # a limit cut the last command
    source: Optional[Preview] = None    # the preview the path was made of
    path: Optional[RppPath] = None
    index: int = 0              # the pose nearest the robot (the path before it is pruned)
    at_goal: bool = False       # the carrot came within the goal tolerance (stateful)
    done: bool = False          # the goal checker said the goal is reached


def path_of(preview: Preview) -> RppPath:
    """Return the path of ``preview``'s positions over its span, resampled by length."""
    count = int(min(MAX_FINE, max(2, math.ceil((preview.end - preview.start) / FINE_STEP) + 1)))
    times = np.linspace(preview.start, preview.end, count)
    sampled = preview.sample(times)
    x = np.broadcast_to(np.asarray(sampled.x, dtype=float), times.shape)
    y = np.broadcast_to(np.asarray(sampled.y, dtype=float), times.shape)
    goal_yaw = float(np.broadcast_to(np.asarray(sampled.heading, dtype=float),
                                     times.shape)[-1])     # at preview.end, the last time
    step = np.hypot(np.diff(x), np.diff(y))
    keep = np.concatenate(([True], step > 0.0))
    x, y = x[keep], y[keep]
    length = np.concatenate(([0.0], np.cumsum(step[step > 0.0])))
    if length[-1] == 0.0:      # at rest: the one pose kept
        return RppPath(x, y, length, goal_yaw)
    # every PATH_SPACING, and the end (a pose within rounding of the end is the end: no
    # second pose on it)
    at = np.append(np.arange(0.0, length[-1] - 1e-6 * PATH_SPACING, PATH_SPACING), length[-1])
    return RppPath(np.interp(at, length, x), np.interp(at, length, y), at, goal_yaw)


def prune(path: RppPath, index: int, x: float, y: float) -> int:
    """Return the pose nearest (x, y) from ``index`` on, within SEARCH_DISTANCE of path."""
    upper = int(np.searchsorted(path.length, path.length[index] + SEARCH_DISTANCE,
                                side='right'))       # past index: the distance is >= 0
    near = np.hypot(path.x[index:upper] - x, path.y[index:upper] - y)
    return index + int(np.argmin(near))


def local_path(path: RppPath, index: int, x: float, y: float, theta: float
               ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return the path from ``index`` in the robot's frame, cut where it leaves LOCAL_EXTENT.

    :return: x and y of the poses in the robot's frame [m], and their path length [m]
    """
    nearest = math.hypot(path.x[index] - x, path.y[index] - y)
    upper = int(np.searchsorted(path.length, path.length[index] + LOCAL_EXTENT + nearest +
                                2.0 * PATH_SPACING, side='right'))
    dx, dy = path.x[index:upper] - x, path.y[index:upper] - y
    c, s = math.cos(theta), math.sin(theta)
    local_x, local_y = c * dx + s * dy, -s * dx + c * dy
    outside = np.flatnonzero(np.hypot(local_x, local_y) > LOCAL_EXTENT)
    end = int(outside[0]) if len(outside) else len(local_x)
    end = max(end, 1)
    return local_x[:end], local_y[:end], path.length[index:index + end]


def circle_crossing(x1: float, y1: float, x2: float, y2: float,
                    radius: float) -> Tuple[float, float]:
    """Return where the segment from inside the circle (x1, y1) to outside it crosses it."""
    dx, dy = x2 - x1, y2 - y1
    a = dx * dx + dy * dy
    b = 2.0 * (x1 * dx + y1 * dy)
    c = x1 * x1 + y1 * y1 - radius * radius
    tau = (-b + math.sqrt(max(b * b - 4.0 * a * c, 0.0))) / (2.0 * a)
    return x1 + tau * dx, y1 + tau * dy


def carrot(local_x: np.ndarray, local_y: np.ndarray, lookahead: float) -> Tuple[float, float]:
    """Return the lookahead point in the robot's frame (the last pose if none is as far)."""
    beyond = np.flatnonzero(np.hypot(local_x, local_y) >= lookahead)
    if not len(beyond):
        return float(local_x[-1]), float(local_y[-1])
    i = int(beyond[0])
    if i == 0:
        return float(local_x[0]), float(local_y[0])
    return circle_crossing(float(local_x[i - 1]), float(local_y[i - 1]), float(local_x[i]),
                           float(local_y[i]), lookahead)


def curvature(x: float, y: float) -> float:
    """Return kappa = 2 y / (x^2 + y^2) of the arc to the carrot [1/m] (0 on the robot)."""
    distance2 = x * x + y * y
    return 2.0 * y / distance2 if distance2 > MIN_CARROT else 0.0


def rotate_to(angle: float, omega_now: float, config: ControllerConfig, dt: float) -> float:
    """Return the yaw rate that turns on the spot by ``angle`` [rad] (Nav2's rotateToHeading)."""
    c = config
    sign = 1.0 if angle > 0.0 else -1.0
    omega = sign * c.parameters.rotate_to_heading_angular_vel
    step = c.parameters.max_angular_accel * dt
    omega = min(max(omega, omega_now - step), omega_now + step)
    stop = math.sqrt(2.0 * c.parameters.max_angular_accel * abs(angle))
    return sign * stop if abs(omega) > stop else omega


def regulated_speed(config: ControllerConfig, kappa: float, remaining: float,
                    goal_distance: float) -> float:
    """Return the speed after the curvature and approach regulation (Nav2's applyConstraints)."""
    c = config
    v = c.parameters.desired_linear_vel
    if c.parameters.use_regulated_linear_velocity_scaling and kappa != 0.0:
        radius = abs(1.0 / kappa)
        if radius < c.parameters.regulated_linear_scaling_min_radius:
            minimum = c.parameters.regulated_linear_scaling_min_radius
            v *= 1.0 - abs(radius - minimum) / minimum
    v = max(v, c.parameters.regulated_linear_scaling_min_speed)
    if remaining < c.parameters.approach_velocity_scaling_dist:
        approach = v * goal_distance / c.parameters.approach_velocity_scaling_dist
        v = min(v, max(approach, c.parameters.min_approach_linear_velocity))
    return min(abs(v), c.parameters.desired_linear_vel)


@dataclass(frozen=True)
class RegulatedPurePursuit(TrackingLaw):
    """Regulated Pure Pursuit as a :class:`~.base.TrackingLaw` (parameters in ``config``)."""

    config: ControllerConfig

    previews = True

    def start(self, measured: MeasuredState) -> RppMemory:
        """Start from the measured speed, at the path's start."""
        return RppMemory(measured.v)

    def lookahead(self, speed: float) -> float:
        """Return the lookahead distance at the measured speed [m]."""
        c = self.config
        if not c.parameters.use_velocity_scaled_lookahead_dist:
            return c.parameters.lookahead_dist
        return min(max(abs(speed) * c.parameters.lookahead_time, c.parameters.min_lookahead_dist),
                   c.parameters.max_lookahead_dist)

    def twist(self, measured: MeasuredState, path: RppPath, memory: RppMemory,
              dt: float) -> Tuple[float, float, int, bool, bool]:
        """Return (v, omega) before the limits, the pruned index and the goal flags."""
        c = self.config
        x, y, theta = measured.pose
        index = prune(path, memory.index, x, y)
        local_x, local_y, length = local_path(path, index, x, y, theta)
        goal_x, goal_y = carrot(local_x, local_y, self.lookahead(measured.v))
        kappa = curvature(goal_x, goal_y)
        sign = 1.0
        if c.parameters.allow_reversing and goal_x < 0.0:
            sign = -1.0
        at_goal = memory.at_goal
        p = c.parameters
        if p.use_rotate_to_heading and math.hypot(goal_x, goal_y) < p.goal_tolerance:
            at_goal = True
        last = index + len(local_x) - 1 == len(path.x) - 1
        if at_goal and c.parameters.use_rotate_to_heading:
            angle = wrap_angle(path.goal_yaw - theta)
            done = last and abs(angle) <= c.parameters.yaw_goal_tolerance and \
                abs(measured.v) <= REST
            if done:
                return 0.0, 0.0, index, at_goal, True
            return 0.0, rotate_to(angle, memory.omega, c, dt), index, at_goal, False
        # (Nav2 turns the angle by pi when reversing; reversing excludes rotating to the
        # heading here as there, so the angle is never read then)
        angle = math.atan2(goal_y, goal_x)
        if p.use_rotate_to_heading and abs(angle) > p.rotate_to_heading_min_angle:
            return 0.0, rotate_to(angle, memory.omega, c, dt), index, at_goal, False
        remaining = float(length[-1] - length[0]) if last else math.inf
        v = sign * regulated_speed(c, kappa, remaining, math.hypot(local_x[-1], local_y[-1]))
        done = not c.parameters.use_rotate_to_heading and last and \
            math.hypot(local_x[-1], local_y[-1]) < c.parameters.goal_tolerance
        return v, v * kappa, index, at_goal, done

    def step(self, measured: MeasuredState, reference: ReferenceSample, memory: RppMemory,
             dt: float, preview: Optional[Preview] = None) -> LawStep:
        """Return the regulated pursuit of the path's carrot, within the shared limits."""
        if not (all(map(math.isfinite, measured.pose)) and math.isfinite(measured.v) and
                math.isfinite(memory.v) and math.isfinite(memory.omega)):
            msg = 'Regulated Pure Pursuit got a non-finite value in the state or memory'
            raise ValueError(msg)
        if not dt > 0.0:
            msg = f'dt must be > 0 s, got {dt!r}'
            raise ValueError(msg)
        preview = preview or Preview.of_sample(reference)
        if memory.source is not preview:
            # a new path (another trajectory, a new plan): from its start, goal not reached
            memory = RppMemory(memory.v, memory.omega, source=preview, path=path_of(preview))
        if memory.done:
            v, omega, index, at_goal, done = 0.0, 0.0, memory.index, True, True
        else:
            v, omega, index, at_goal, done = self.twist(measured, memory.path, memory, dt)
        c = self.config
        command, cut = limit_command(v, omega, memory.v, dt, c.max_linear_speed,
                                     c.max_angular_speed, c.max_linear_acceleration,
                                     c.saturation, c.geometry)
        return LawStep(command, memory._replace(v=command.v, omega=command.omega,
                                                saturated=cut, index=index,
                                                at_goal=at_goal, done=done))


PLUGIN = registry.LawPlugin(
    'rpp', 'RPP', "Nav2's Regulated Pure Pursuit: follows the path and not the clock",
    RegulatedPurePursuit, RppParameters,
    tuned=('desired_linear_vel', 'lookahead_time', 'min_lookahead_dist'),
    space=registry.each_alone(
        'rpp', registry.geometric(0.05, 1.0, 9), registry.geometric(0.3, 3.0, 7), 0.3,
        (('desired_linear_vel', 0.05, 1.0), ('lookahead_time', 0.2, 4.0),
         ('min_lookahead_dist', 0.05, 0.9))))
