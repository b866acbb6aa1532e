"""
The interface every tracking law implements.

A law turns what the controller knows into one command, and keeps whatever it must
remember from one control period to the next (an integrator, a filter state) in a value
of its own, its *memory*. The memory goes in and comes out explicitly, so a law object
holds only its configuration and a step is a pure function:

    step(measured state, reference at the same instant, memory, dt) -> (command, new memory)

:meth:`TrackingLaw.start` gives the memory with which tracking starts, and starts again
after any pause (a stale input, the end of a trajectory). Everything around the law (which
inputs are fresh, the reference at the odometry stamp, ramping to rest at the end) is the
supervision's (:mod:`..supervision`, :mod:`..tracker`), written once for every law.

A law that looks ahead (a predictive law over a horizon, a path follower that needs the
whole path) says so with :attr:`TrackingLaw.previews`, and its step is then also given a
:class:`Preview`: the reference as a function of time over the trajectory's span. Offline
it is the trajectory itself; in the controller node the reference built from the Path it
receives, or the plan it follows. Without one (a caller that has only the present sample)
:meth:`Preview.of_sample` extrapolates the sample, exact to the jerk.
"""

import abc
from typing import Any, Callable, Dict, Iterator, NamedTuple, Optional

import numpy as np

from ..model import Pose2D, Twist2D
from ..trajectories import ReferenceSample


class _Laws(type):
    """The class of :class:`Law`: iterating it gives every registered law, in order."""

    def __iter__(cls) -> Iterator['Law']:
        return iter(tuple(cls._known.values()))

    def __len__(cls) -> int:
        return len(cls._known)

    def __contains__(cls, name: object) -> bool:
        return isinstance(name, str) and name in cls._known


class Law(str, metaclass=_Laws):
    """
    The name of a tracking law that the registry knows (:mod:`.registry`).

    ``Law('kanayama')`` is the one object of that name (``is`` compares laws), and an
    unknown name raises ValueError. The paper's three variants and the package's peers
    have attributes (``Law.FF_FB``); a law registered later is known by its name only.
    """

    _known: Dict[str, 'Law'] = {}

    def __new__(cls, name: str) -> 'Law':
        """Return the law of ``name``; ValueError if no law of that name is registered."""
        try:
            return cls._known[str(name)]
        except KeyError:
            known = ', '.join(cls._known)
            msg = f'{name!r} is not a known law (known: {known})'
            raise ValueError(msg) from None

    @classmethod
    def _named(cls, name: str) -> 'Law':
        """Return the law of ``name``, made known if it is new (the registry's)."""
        if name not in cls._known:
            cls._known[name] = str.__new__(cls, name)
        return cls._known[name]

    def __reduce__(self):
        return Law, (str(self),)

    def __repr__(self) -> str:
        return f'Law({str(self)!r})'

    @property
    def value(self) -> str:
        """Return the law's name as a parameter gives it."""
        return str(self)

    @property
    def uses_feedforward(self) -> bool:
        """Return whether u_inv of eq. (12) is part of U (the paper's variants only)."""
        return self in _FEEDFORWARD

    @property
    def uses_feedback(self) -> bool:
        """Return whether K (X_d - X) of eq. (12) is part of U (the paper's variants)."""
        return self in _FEEDBACK


for _attribute, _name in (('FF', 'ff'), ('FB', 'fb'), ('FF_FB', 'ff_fb'),
                          ('KANAYAMA', 'kanayama'), ('PURE_PURSUIT', 'pure_pursuit'),
                          ('MPC', 'mpc'), ('RPP', 'rpp')):
    # the package's own laws, in the order the tables give them; their plugins register
    # when the laws package is imported
    setattr(Law, _attribute, Law._named(_name))

PAPER_LAWS = (Law.FF, Law.FB, Law.FF_FB)   # the paper's comparison, Table 1
_FEEDFORWARD = frozenset((Law.FF, Law.FF_FB))   # looked up every cycle: a set, built once
_FEEDBACK = frozenset((Law.FB, Law.FF_FB))


PREVIEW_SPAN = 5.0   # [s] how far :meth:`Preview.of_sample` extrapolates one sample


class Preview(NamedTuple):
    """The reference ahead (and behind): ``sample`` of times within [start, end] [s]."""

    sample: Callable[[np.ndarray], ReferenceSample]   # array of times -> array fields
    start: float    # [s] the trajectory's first instant
    end: float      # [s] its last (the reference stands still after it)

    @classmethod
    def of_sample(cls, reference: ReferenceSample, span: float = PREVIEW_SPAN) -> 'Preview':
        """Return the preview of one sample: it moved along by its own derivatives."""
        t0 = float(reference.t)
        return cls(lambda times: reference.shifted(np.asarray(times, dtype=float) - t0),
                   t0, t0 + span)


class MeasuredState(NamedTuple):
    """What the controller knows of the robot: pose and speed from odometry."""

    pose: Pose2D
    v: float      # [m/s] measured linear speed along the body x axis


class LawStep(NamedTuple):
    """One step of a law: the command to hold for the next period and the new memory."""

    command: Twist2D   # (v, omega) to send, within the law's limits
    memory: Any        # handed back to the law at its next step


class TrackingLaw(abc.ABC):
    """A tracking law: (measured state, reference, memory, dt) -> (command, memory)."""

    previews = False    # the step needs a Preview of the reference ahead

    @abc.abstractmethod
    def start(self, measured: MeasuredState) -> Any:
        """Return the memory with which tracking (re)starts from the measured state."""

    @abc.abstractmethod
    def step(self, measured: MeasuredState, reference: ReferenceSample, memory: Any,
             dt: float, preview: Optional[Preview] = None) -> LawStep:
        """
        Run one control period.

        :param measured: the robot's pose and speed at the sampling instant
        :param reference: the reference at the same instant (scalar sample)
        :param memory: what the previous step (or :meth:`start`) returned
        :param dt: the control period [s], > 0
        :param preview: the reference over the trajectory (laws with :attr:`previews`;
            None: extrapolated from ``reference``)
        :return: the command and the new memory
        :raises ValueError: on a non-finite input or a non-positive dt
        """
