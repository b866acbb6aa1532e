"""
One cycle of the controller node without ROS: hold, follow the plan, or track the stream.

:func:`controller_cycle` is what the node does each control period (or for each odometry
message) once it has read its clock: it voids the inputs when the clock jumped back, holds
the robot when pose and reference are in different frames, runs the plan's phases
(:class:`.plan.PlanPhases`) when it follows a plan, and otherwise one
:meth:`.tracker.Tracker.step` on the reference stream, at rest after the end sending the
final zero once; a tracking cycle whose reference asks more than the limits or the base
is said once (:class:`.demand.DemandCheck`). The node publishes what it returns and logs
what it says.
"""

from typing import Callable, List, Optional, Tuple

from .inputs import Inputs
from .model import Twist2D
from .plan import Phase, PlanPhases, Said
from .supervision import Status
from .tracker import CycleOutput, Tracker


def controller_cycle(tracker: Tracker, inputs: Inputs, phases: PlanPhases, now: float,
                     dt: Optional[float], *, follows_path: bool,
                     frames_differ: Callable[[], bool], tolerance: float,
                     once_at_rest: bool) -> Tuple[Optional[CycleOutput], List[Said]]:
    """
    Run one cycle at ``now`` [s]; return its output (None: send nothing) and what to say.

    :param follows_path: the reference is a planner's plan (else the reference stream)
    :param frames_differ: asked (only when there is something to track) whether pose and
        reference are in different frames
    :param tolerance: the goal tolerance [m], for the final word on a plan
    :param once_at_rest: at rest after the stream's end, send the zero once and then
        nothing (a timer-triggered node; an odometry-triggered one answers every message)
    """
    said: List[Said] = []
    jump = inputs.jumped_back(now)
    if jump is not None:
        tracker.reset()
        said.append(Said('warn', f'the clock jumped back by {jump:.3f} s: dropping odometry '
                                 'and reference, commanding zero'))
    idle = follows_path and phases.phase is Phase.IDLE
    if not idle and frames_differ():
        return tracker.hold(now, Status.FRAME_MISMATCH), said
    if follows_path:
        out, plan_said = phases.cycle(tracker, now, inputs.odometry, dt, tolerance)
        if plan_said is not None:
            said.append(plan_said)
        _check_demand(tracker, inputs, now, out, said)
        return out, said    # None when idle: one zero was sent when it stopped
    out = tracker.step(now, inputs.odometry, inputs.references, inputs.end_time, dt=dt,
                       start_time=inputs.start_time,
                       trajectory_known=inputs.end_time is not None, preview=inputs.preview)
    _check_demand(tracker, inputs, now, out, said)
    if once_at_rest and out.status is Status.FINISHED and out.command == (0.0, 0.0):
        if inputs.rested:
            return None, said   # after the end, at rest: one zero was sent, nothing more
        inputs.rested = True
    return out, said


def _check_demand(tracker: Tracker, inputs: Inputs, now: float, out: Optional[CycleOutput],
                  said: List[Said]) -> None:
    """Say once when a tracking cycle's reference asks more than the limits or the base."""
    if out is None or out.status is not Status.TRACKING or out.reference is None:
        return
    odometry = inputs.odometry
    reported = Twist2D(odometry.state.v, odometry.omega)
    for text in tracker.demand.check(now, out.reference, out.command, reported,
                                     tracker.config):
        said.append(Said('warn', text))
