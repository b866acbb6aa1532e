"""
The controller's latest inputs, and what it decides from them before any law runs.

:class:`Inputs` keeps what the controller node has heard (the latest valid odometry, the
reference samples, the trajectory's span from its Path, the frame of the pose and of the
reference) and answers the questions the node asks each cycle, without ROS:

- :meth:`Inputs.answerable`: with the odometry trigger, can the pending odometry be
  answered now (:func:`.supervision.may_answer`)?
- :meth:`Inputs.overdue`: with the odometry trigger, has odometry stayed away longer than
  the input timeout, so that the watchdog must run a cycle?
- :meth:`Inputs.jumped_back`: did the clock jump back (a /clock reset, an NTP step)? Then
  every input is void;
- :meth:`Inputs.frames_differ`: are the pose and the reference in different frames?
- :meth:`Inputs.take_span`: a Path's first and last stamps; an empty Path cancels;
- :meth:`Inputs.preview`: the trajectory of the Path's stamped poses, for a law that looks
  ahead (made when first asked for, once per Path).
"""

from collections import deque
import math
from typing import Any, Deque, Optional, Sequence, Tuple

from .laws import Preview
from .supervision import may_answer
from .tracker import Odometry
from .trajectories import ReferenceSample, SampledReference, TimedPoint

BACKWARD_JUMP = 1e-3    # [s] the clock going back by more than this clears the inputs
REFERENCE_BUFFER = 64   # reference samples kept for reference_at (about 1 s at 50 Hz)
CANCELLED_SPAN = (-math.inf, -math.inf)   # an empty Path: every stamp lies past its end


def frames_differ(first: str, second: str) -> bool:
    """Return whether two frame ids are both known ('' is unknown) and not the same."""
    return bool(first) and bool(second) and first != second


class Inputs:
    """What the controller has heard lately (see the module doc)."""

    def __init__(self, buffer: int = REFERENCE_BUFFER):
        self.odometry: Optional[Odometry] = None
        self.odometry_ns: Optional[int] = None      # its stamp, as the message gave it
        self.references: Deque[ReferenceSample] = deque(maxlen=buffer)
        self.start_time: Optional[float] = None     # [s] the Path's first stamp
        self.end_time: Optional[float] = None       # [s] its last; None: no Path yet
        self.frames = {'pose': '', 'reference': ''}  # frame_id of each, '' if unknown
        self.pending = False        # odometry trigger: odometry waiting for its answer
        self.pending_since = 0.0    # [s] since when, on the node clock
        self.answered: Optional[Tuple[int, Any]] = None   # (odometry stamp ns, answer)
        self.rested = False         # stream: at rest after the end, the final zero sent
        self.clock_start: Optional[float] = None    # [s] the first clock reading
        self._last_now: Optional[float] = None      # [s] the clock at the last cycle
        self._path: Tuple[TimedPoint, ...] = ()     # the Path's poses, for the preview
        self._preview: Optional[Preview] = None     # made of them when first asked for

    def take_odometry(self, odometry: Odometry, stamp_ns: int,
                      pose_frame: Optional[str] = None) -> None:
        """Keep the latest valid odometry (stamped ``stamp_ns``; the pose's frame if given)."""
        self.odometry, self.odometry_ns = odometry, stamp_ns
        if pose_frame is not None:
            self.frames['pose'] = pose_frame

    def take_frame(self, which: str, frame: str) -> None:
        """Note the frame_id of the ``'pose'`` or the ``'reference'``."""
        self.frames[which] = frame

    def await_answer(self, now: float) -> None:
        """Odometry trigger: the latest odometry waits for its answer (since ``now`` [s])."""
        if not self.pending:
            self.pending, self.pending_since = True, now

    def answer_now(self, now: float, timeout: float, *, follows_path: bool) -> bool:
        """Return whether to answer the pending odometry now (then it is no longer pending)."""
        if not self.answerable(now, timeout, follows_path=follows_path):
            return False
        self.pending = False
        return True

    def answered_with(self, answer: Any) -> None:
        """Keep the answer to the latest odometry, to send again for a resend of it."""
        self.answered = (self.odometry_ns, answer)

    def answer_to(self, stamp_ns: int) -> Optional[Any]:
        """Return the answer already sent to the odometry stamped ``stamp_ns``, if any."""
        if self.answered is not None and self.answered[0] == stamp_ns:
            return self.answered[1]
        return None

    def clock_read(self, now: float) -> None:
        """Note a clock reading [s]: the first one is where missing odometry counts from."""
        if self.clock_start is None:
            self.clock_start = now

    def restart(self) -> None:
        """Start tracking afresh (an activation): nothing answered, not at rest."""
        self.answered, self.rested = None, False

    def add_reference(self, sample: ReferenceSample) -> None:
        """Keep a reference sample; one not newer than the latest is dropped."""
        if not self.references or sample.t > self.references[-1].t:
            self.references.append(sample)

    def take_span(self, span: Tuple[Optional[float], Optional[float]]) -> bool:
        """
        Take a Path's (first, last) stamps; (None, None), an empty Path, cancels.

        :return: whether the span changed (a new trajectory)
        """
        if span == (None, None):
            span = CANCELLED_SPAN
        changed = span != (self.start_time, self.end_time)
        self.start_time, self.end_time = span
        if changed:
            self.rested = False     # a new trajectory: commands again
        return changed

    def take_path(self, points: Sequence[TimedPoint]) -> None:
        """Keep a Path's stamped poses for :meth:`preview` (the same poses: no change)."""
        points = tuple(points)
        if points != self._path:
            self._path, self._preview = points, None

    def preview(self) -> Optional[Preview]:
        """
        Return the trajectory through the Path's stamped poses (None without a usable Path).

        A Path whose poses make no trajectory (too few, stamps that do not increase) gives
        None, and the law looks ahead from the reference stream's latest sample instead.
        """
        if self._preview is None and len(self._path) >= 2:
            try:
                reference = SampledReference(self._path)
            except (ValueError, ArithmeticError):
                self._path = ()
                return None
            self._preview = Preview(reference.sample, reference.start, reference.end)
        return self._preview

    @property
    def cancelled(self) -> bool:
        """Return whether the last Path was empty (a cancel)."""
        return (self.start_time, self.end_time) == CANCELLED_SPAN

    @property
    def latest_reference(self) -> Optional[float]:
        """Return the latest reference sample's stamp [s], None if none."""
        return self.references[-1].t if self.references else None

    def answerable(self, now: float, timeout: float, *, follows_path: bool) -> bool:
        """
        Return whether the pending odometry can be answered at ``now`` [s].

        A followed plan is known in full (or not at all): nothing to wait for. A reference
        stream is tracked only with its Path, so the answer waits for the Path too.
        """
        latest = self.latest_reference
        if follows_path:
            latest = math.inf
        elif self.end_time is None:
            latest = None
        return may_answer(self.odometry.stamp, latest, now - self.pending_since, timeout,
                          self.start_time, self.end_time)

    def overdue(self, now: float, timeout: float) -> bool:
        """
        Return whether odometry is missing or stale for longer than ``timeout`` [s].

        Missing counts from the first clock reading, so that a zero from the watchdog is
        never stamped with the lockstep simulator's first step, which it would take for an
        answer.
        """
        last = self.odometry.stamp if self.odometry is not None else self.clock_start
        return now - last > timeout

    def jumped_back(self, now: float) -> Optional[float]:
        """
        Note the clock at a cycle; if it went back, void the inputs and return by how much.

        :return: the jump [s] when the clock went back by more than BACKWARD_JUMP, else None
        """
        jump = None
        if self._last_now is not None and now < self._last_now - BACKWARD_JUMP:
            jump = self._last_now - now
            self.odometry, self.odometry_ns, self.answered = None, None, None
            self.references.clear()
        self._last_now = now
        return jump

    def frames_differ(self) -> bool:
        """Return whether the pose and the reference are in known, different frames."""
        return frames_differ(self.frames['pose'], self.frames['reference'])

    def frame_mismatch(self, pose_source: str) -> str:
        """Return what to say when the frames differ (``pose_source``: where the pose is from)."""
        pose, reference = self.frames['pose'], self.frames['reference']
        return (f'the pose ({pose_source}) is in frame {pose!r}, the reference in '
                f'{reference!r}: refusing to track (give both in one frame: the frame_id '
                'parameter of the trajectory publisher, a plan in the frame of the odometry, '
                'or pose_source localization for a map-frame plan)')
