"""Unit tests of core/inputs.py: what the controller decides from its inputs alone."""

import math

from diff_drive_tracking.core.inputs import BACKWARD_JUMP, frames_differ, Inputs
from diff_drive_tracking.core.laws import MeasuredState
from diff_drive_tracking.core.model import Pose2D
from diff_drive_tracking.core.tracker import Odometry
from diff_drive_tracking.core.trajectories import Circle, TimedPoint
import numpy as np
import pytest


def odometry(stamp):
    """Return odometry of the core at ``stamp``."""
    return Odometry(stamp, MeasuredState(Pose2D(0.0, 0.0, 0.0), 0.1), 0.0)


def test_a_reference_sample_not_newer_than_the_latest_is_dropped():
    inputs = Inputs(buffer=3)
    for t in (1.0, 1.1, 1.1, 1.05, 1.2, 1.3):
        inputs.add_reference(Circle().sample(t))
    assert [float(s.t) for s in inputs.references] == [1.1, 1.2, 1.3]
    assert inputs.latest_reference == 1.3


def test_an_empty_path_cancels_and_a_new_span_is_news():
    inputs = Inputs()
    assert not inputs.cancelled and inputs.take_span((0.0, 10.0))
    assert not inputs.take_span((0.0, 10.0))                    # the same Path again
    assert inputs.take_span((None, None)) and inputs.cancelled
    assert (inputs.start_time, inputs.end_time) == (-math.inf, -math.inf)
    assert not inputs.take_span((None, None))


def test_the_preview_is_the_trajectory_of_the_paths_stamped_poses_made_once():
    inputs = Inputs()
    assert inputs.preview() is None                     # no Path yet
    circle = Circle()
    times = np.arange(0.0, 10.01, 0.1)
    poses = [TimedPoint(float(t), float(s.x), float(s.y), float(s.heading))
             for t, s in zip(times, (circle.sample(t) for t in times))]
    inputs.take_path(poses)
    preview = inputs.preview()
    assert inputs.preview() is preview and (preview.start, preview.end) == (0.0, 10.0)
    between = preview.sample(np.array([3.05, 6.71]))
    truth = circle.sample(np.array([3.05, 6.71]))
    np.testing.assert_allclose(between.x, truth.x, atol=1e-5)
    np.testing.assert_allclose(between.y, truth.y, atol=1e-5)
    inputs.take_path(list(poses))
    assert inputs.preview() is preview                  # the same poses: the same preview
    inputs.take_path(poses[:50])
    assert inputs.preview() is not preview and inputs.preview().end == pytest.approx(4.9)


@pytest.mark.parametrize('poses', [
    [],
    [TimedPoint(1.0, 0.0, 0.0, 0.0)],
    [TimedPoint(1.0, 0.0, 0.0, 0.0), TimedPoint(1.0, 1.0, 0.0, 0.0)],   # no time between
])
def test_poses_that_make_no_trajectory_give_no_preview(poses):
    inputs = Inputs()
    inputs.take_path(poses)
    assert inputs.preview() is None


def test_pending_odometry_waits_for_its_reference_and_the_path():
    inputs = Inputs()
    inputs.take_odometry(odometry(2.0), 2_000_000_000)
    inputs.pending_since = 2.0
    assert not inputs.answerable(2.0, 0.5, follows_path=False)   # no Path, no reference
    assert inputs.answerable(2.0, 0.5, follows_path=True)        # a plan is there in full
    inputs.take_span((0.0, 10.0))
    inputs.add_reference(Circle().sample(1.98))
    assert not inputs.answerable(2.0, 0.5, follows_path=False)   # older than the odometry
    assert inputs.answerable(2.51, 0.5, follows_path=False)      # waited past the timeout
    inputs.add_reference(Circle().sample(2.0))
    assert inputs.answerable(2.0, 0.5, follows_path=False)


def test_odometry_is_overdue_after_the_timeout_counted_from_the_first_clock():
    inputs = Inputs()
    inputs.clock_start = 1.0
    assert not inputs.overdue(1.5, 0.5) and inputs.overdue(1.51, 0.5)
    inputs.take_odometry(odometry(3.0), 3_000_000_000)
    assert not inputs.overdue(3.5, 0.5) and inputs.overdue(3.5001, 0.5)


def test_a_clock_jump_back_voids_the_inputs():
    inputs = Inputs()
    inputs.take_odometry(odometry(5.0), 5_000_000_000)
    inputs.add_reference(Circle().sample(5.0))
    inputs.answered = (5_000_000_000, 'answer')
    assert inputs.jumped_back(5.0) is None
    assert inputs.jumped_back(5.0 - BACKWARD_JUMP) is None         # within the tolerance
    assert inputs.odometry is not None
    assert inputs.jumped_back(2.0) == pytest.approx(3.0 - BACKWARD_JUMP)
    assert (inputs.odometry, inputs.odometry_ns, inputs.answered) == (None, None, None)
    assert not inputs.references


def test_frames_differ_only_when_both_are_known():
    assert not frames_differ('', 'map') and not frames_differ('odom', '')
    assert not frames_differ('odom', 'odom') and frames_differ('odom', 'map')
    inputs = Inputs()
    inputs.frames.update(pose='odom', reference='map')
    assert inputs.frames_differ()
    said = inputs.frame_mismatch('odometry')
    assert said.startswith("the pose (odometry) is in frame 'odom', the reference in 'map'")


# --- controller_cycle: hold, plan or stream ------------------------------------------------

def cycle_parts():
    """Return a tracker, inputs with a 10 s trajectory's Path, and idle plan phases."""
    from diff_drive_tracking.core.laws import ControllerConfig
    from diff_drive_tracking.core.plan import PlanFollower, PlanPhases
    from diff_drive_tracking.core.tracker import Tracker
    inputs = Inputs()
    inputs.take_span((0.0, 10.0))
    return Tracker(ControllerConfig(), 0.02, 0.5), inputs, PlanPhases(PlanFollower())


def test_a_cycle_after_the_end_sends_the_zero_once_then_nothing():
    from diff_drive_tracking.core.cycle import controller_cycle
    from diff_drive_tracking.core.supervision import Status
    tracker, inputs, phases = cycle_parts()
    inputs.take_odometry(odometry(10.5), 10_500_000_000)
    inputs.add_reference(Circle().sample(10.0))
    kwargs = {'follows_path': False, 'frames_differ': lambda: False, 'tolerance': 0.05}
    out, said = controller_cycle(tracker, inputs, phases, 10.5, 0.02, once_at_rest=True,
                                 **kwargs)
    assert out.status is Status.FINISHED and out.command == (0.0, 0.0) and said == []
    assert controller_cycle(tracker, inputs, phases, 10.52, 0.02, once_at_rest=True,
                            **kwargs) == (None, [])
    out, _ = controller_cycle(tracker, inputs, phases, 10.54, 0.02, once_at_rest=False,
                              **kwargs)
    assert out.status is Status.FINISHED     # odometry trigger: every message answered
    inputs.take_span((0.0, 20.0))            # a new trajectory: commands again
    assert not inputs.rested


def test_a_cycle_holds_on_differing_frames_and_an_idle_plan_sends_nothing():
    from diff_drive_tracking.core.cycle import controller_cycle
    from diff_drive_tracking.core.supervision import Status
    tracker, inputs, phases = cycle_parts()
    asked = []

    def differ():
        asked.append(True)
        return True
    out, _ = controller_cycle(tracker, inputs, phases, 1.0, 0.02, follows_path=False,
                              frames_differ=differ, tolerance=0.05, once_at_rest=True)
    assert out.status is Status.FRAME_MISMATCH and out.command == (0.0, 0.0)
    asked.clear()
    assert controller_cycle(tracker, inputs, phases, 1.02, 0.02, follows_path=True,
                            frames_differ=differ, tolerance=0.05,
                            once_at_rest=True) == (None, [])
    assert asked == []                       # idle: nothing to hold


def test_a_cycle_after_the_clock_jumped_back_starts_afresh_and_says_so():
    from diff_drive_tracking.core.cycle import controller_cycle
    from diff_drive_tracking.core.plan import Said
    tracker, inputs, phases = cycle_parts()
    inputs.take_odometry(odometry(5.0), 5_000_000_000)
    kwargs = {'follows_path': False, 'frames_differ': lambda: False, 'tolerance': 0.05,
              'once_at_rest': True}
    controller_cycle(tracker, inputs, phases, 5.0, 0.02, **kwargs)
    tracker.memory, tracker.last_stamp = 'old', 5.0
    out, said = controller_cycle(tracker, inputs, phases, 1.0, 0.02, **kwargs)
    assert said == [Said('warn', 'the clock jumped back by 4.000 s: dropping odometry and '
                                 'reference, commanding zero')]
    assert tracker.memory is None and tracker.last_stamp is None and inputs.odometry is None
    assert out.command == (0.0, 0.0)
