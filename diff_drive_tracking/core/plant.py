"""
The real robot as the simulator moves it: nominal model plus the disturbance schedule.

One :func:`plant_step` advances the true pose by dt with the command held: the command goes
through the nominal wheel mapping and wheel limits, the wheels move the (possibly mis-sized)
real base, the active velocity offsets add on top, and the exact arc of eq. (1) is
integrated. Pose kicks due within the step are applied at its start.
"""

from typing import NamedTuple

from .disturbance import DisturbanceSchedule
from .model import DiffDriveGeometry, Pose2D, Twist2D, unicycle_step


class PlantStep(NamedTuple):
    """The result of one plant step."""

    pose: Pose2D      # true pose at t + dt
    twist: Twist2D    # true body twist during the step


def plant_step(pose: Pose2D, command: Twist2D, t: float, dt: float,
               geometry: DiffDriveGeometry, schedule: DisturbanceSchedule) -> PlantStep:
    """
    Advance the true robot from t to t + dt [s] under ``command``.

    :param pose: true pose at t
    :param command: the commanded body twist, held over the step
    :param t: time at the start of the step [s]
    :param dt: step length [s]
    :param geometry: the nominal geometry the command is converted with
    :param schedule: the disturbances and model uncertainty of the run
    :return: the true pose at t + dt and the twist the base performed
    """
    for kick in schedule.kicks(t, t + dt):
        pose = kick.apply(pose)
    realized = geometry.realized_twist(command, schedule.geometry(t, geometry))
    offset = schedule.velocity_offset(t)
    twist = Twist2D(realized.v + offset.v, realized.omega + offset.omega)
    return PlantStep(unicycle_step(pose, twist, dt), twist)


def plant_advance(pose: Pose2D, command: Twist2D, t: float, period: float, substeps: int,
                  geometry: DiffDriveGeometry, schedule: DisturbanceSchedule) -> PlantStep:
    """
    Advance the true robot over one command period in ``substeps`` equal plant steps.

    :return: the pose at t + period and the twist of the last plant step
    """
    h = period / substeps
    step = PlantStep(pose, Twist2D(0.0, 0.0))
    for j in range(substeps):
        step = plant_step(step.pose, command, t + j * h, h, geometry, schedule)
    return step
