"""
The tracking laws, each one a :class:`~.base.TrackingLaw`.

- :mod:`.base`: the interface (state, reference and memory in; command and memory out);
- :mod:`.feedforward_feedback`: the paper's law, eqs. (9)-(16), in its three variants
  ``ff``, ``fb`` and ``ff_fb`` (:class:`Law`);
- :mod:`.kanayama`: Kanayama et al. 1990, the classic stable tracking law (``kanayama``);
- :mod:`.pure_pursuit`: pure pursuit on the timed reference (``pure_pursuit``);
- :mod:`.mpc`: linear time-varying MPC about the reference, solved by OSQP (``mpc``);
- :mod:`.rpp`: Nav2's Regulated Pure Pursuit on the reference's path (``rpp``);
- :mod:`.limits`: the limits every law's command goes through.

:func:`make_law` builds the law a :class:`ControllerConfig` selects. A new law gets a
module here, a member of :class:`Law` and an entry in ``_FACTORIES``; the supervision, the
tracker and the nodes then run it unchanged.
"""

from typing import Callable, Dict

from .base import (Law, LAW_LABELS, LawStep, MeasuredState, PAPER_LAWS, Preview,
                   TrackingLaw)
from .feedforward_feedback import (control_input, control_step, ControllerConfig,
                                   ControlOutput, FeedforwardFeedback, Gains,
                                   measured_state_vector)
from .kanayama import Kanayama
from .mpc import Mpc
from .pure_pursuit import PurePursuit
from .rpp import RegulatedPurePursuit

_FACTORIES: Dict[Law, Callable[[ControllerConfig], TrackingLaw]] = {
    Law.FF: FeedforwardFeedback,
    Law.FB: FeedforwardFeedback,
    Law.FF_FB: FeedforwardFeedback,
    Law.KANAYAMA: Kanayama,
    Law.PURE_PURSUIT: PurePursuit,
    Law.MPC: Mpc,
    Law.RPP: RegulatedPurePursuit,
}


def make_law(config: ControllerConfig) -> TrackingLaw:
    """Return the tracking law that ``config.law`` names, configured by ``config``."""
    return _FACTORIES[config.law](config)


__all__ = ['control_input', 'control_step', 'ControllerConfig', 'ControlOutput',
           'FeedforwardFeedback', 'Gains', 'Kanayama', 'Law', 'LAW_LABELS', 'LawStep',
           'make_law', 'measured_state_vector', 'MeasuredState', 'Mpc', 'PAPER_LAWS',
           'Preview', 'PurePursuit', 'RegulatedPurePursuit', 'TrackingLaw']
