"""
One control cycle of the controller node, without ROS: supervision plus the law.

:class:`Tracker` keeps what persists between cycles (the law's memory, for the paper's law
the speed integrator of eq. 16; the last command; the running RMSE) and turns the latest
inputs into one command, the same way for every law of :mod:`.laws`:

1. :func:`.supervision.input_status` decides whether to track;
2. if tracking, the reference is taken at the odometry stamp
   (:func:`.supervision.reference_at`) and the configured law
   (:func:`.laws.make_law`) runs one step;
3. at the end of the trajectory :func:`.supervision.ramp_to_rest` brings the robot to
   rest; on any other status the command is zero and the law starts afresh from the
   measured state when tracking resumes.
"""

from dataclasses import dataclass, field
from typing import Any, NamedTuple, Optional, Sequence

from .laws import ControllerConfig, make_law, MeasuredState
from .metrics import error_components, ErrorComponents, RunningRmse
from .model import Twist2D
from .supervision import input_status, ramp_to_rest, reference_at, Status
from .trajectories import ReferenceSample


class Odometry(NamedTuple):
    """A valid odometry sample."""

    stamp: float            # [s]
    state: MeasuredState


class CycleOutput(NamedTuple):
    """What one cycle decided."""

    command: Twist2D
    status: Status
    error: Optional[ErrorComponents]    # None unless tracking


@dataclass
class Tracker:
    """The controller's state between cycles."""

    config: ControllerConfig
    period: float                   # [s] nominal control period
    timeout: float                  # [s] input timeout
    memory: Optional[Any] = None    # the law's memory; None until tracking (re)starts
    command: Twist2D = Twist2D(0.0, 0.0)
    last_stamp: Optional[float] = None
    rmse: RunningRmse = field(default_factory=RunningRmse)

    def step(self, now: float, odometry: Optional[Odometry],
             references: Sequence[ReferenceSample], end_time: Optional[float], *,
             dt: Optional[float] = None, start_time: Optional[float] = None) -> CycleOutput:
        """
        Run one cycle and return the command to publish.

        :param now: the controller clock [s]
        :param odometry: the latest valid odometry, None if none yet
        :param references: received reference samples, oldest first
        :param end_time: the last reference stamp [s] if known
        :param start_time: the first reference stamp [s] if known
        :param dt: integration step [s]; None uses the odometry stamp difference when it is
            in (0, timeout], else the nominal period
        :return: the command, the status and, when tracking, the error at the stamp
        """
        reference_stamp = references[-1].t if references else None
        status = input_status(now, odometry.stamp if odometry else None, reference_stamp,
                              self.timeout, end_time, start_time)
        if dt is None:
            dt = self.period
            if odometry is not None and self.last_stamp is not None:
                delta = odometry.stamp - self.last_stamp
                if 0.0 < delta <= self.timeout:
                    dt = delta
        if odometry is not None:
            self.last_stamp = odometry.stamp
        error = None
        if status is Status.TRACKING:
            reference = reference_at(references, odometry.stamp)
            law = make_law(self.config)
            if self.memory is None:
                # the law starts from the measured state (the paper's: its speed)
                self.memory = law.start(odometry.state)
            out = law.step(odometry.state, reference, self.memory, dt)
            self.memory = out.memory
            self.command = out.command
            pose = odometry.state.pose
            error = error_components(pose.x, pose.y, pose.theta, reference.x, reference.y,
                                     reference.heading)
            self.rmse.add(float(error.x), float(error.y))
        elif status is Status.FINISHED:
            self.command = ramp_to_rest(self.command.v, self.config.max_linear_acceleration,
                                        dt)
            self.memory = None
        else:
            self.command = Twist2D(0.0, 0.0)
            self.memory = None
        return CycleOutput(self.command, status, error)
