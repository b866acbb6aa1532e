"""
The tracking laws, each one a :class:`~.base.TrackingLaw` in a module of its own.

- :mod:`.base`: the interface (state, reference and memory in; command and memory out) and
  :class:`Law`, the name of a registered law;
- :mod:`.registry`: :class:`~.registry.LawPlugin` (a law, its parameters, batch form and
  tuning space) and the registry the node, the scenario file, ``ddt`` and the studies read;
- :mod:`.feedforward_feedback`: the paper's law, eqs. (9)-(16), in its three variants
  ``ff``, ``fb`` and ``ff_fb``;
- :mod:`.kanayama`: Kanayama et al. 1990, the classic stable tracking law (``kanayama``);
- :mod:`.pure_pursuit`: pure pursuit on the timed reference (``pure_pursuit``);
- :mod:`.mpc`: linear time-varying MPC about the reference, solved by OSQP (``mpc``);
- :mod:`.rpp`: Nav2's Regulated Pure Pursuit on the reference's path (``rpp``);
- :mod:`.looped`: the batch form of a law without one (its scalar step, run by run);
- :mod:`.limits`: the limits every law's command goes through.

A new law is a module that builds a :class:`~.registry.LawPlugin` and registers it (here
for the package's own, by an entry point or :func:`~.registry.registered` for others):
the supervision, the tracker, the nodes and the studies then run it unchanged.
:func:`make_law` builds the law a :class:`ControllerConfig` selects.
"""

from . import feedforward_feedback, kanayama, mpc, pure_pursuit, registry, rpp
from .base import (Law, LawStep, MeasuredState, PAPER_LAWS, Preview, TrackingLaw)
from .feedforward_feedback import (control_input, control_step, ControllerConfig,
                                   ControlOutput, FeedforwardFeedback, Gains,
                                   measured_state_vector)
from .kanayama import Kanayama
from .mpc import Mpc
from .pure_pursuit import PurePursuit
from .registry import LAW_LABELS
from .rpp import RegulatedPurePursuit

for _plugin in (*feedforward_feedback.PLUGINS, kanayama.PLUGIN, pure_pursuit.PLUGIN,
                mpc.PLUGIN, rpp.PLUGIN):
    registry.register(_plugin)
registry.load_entry_points()


def make_law(config: ControllerConfig) -> TrackingLaw:
    """Return the tracking law that ``config.law`` names, configured by ``config``."""
    return registry.plugin(config.law).make(config)


__all__ = ['control_input', 'control_step', 'ControllerConfig', 'ControlOutput',
           'FeedforwardFeedback', 'Gains', 'Kanayama', 'Law', 'LAW_LABELS', 'LawStep',
           'make_law', 'measured_state_vector', 'MeasuredState', 'Mpc', 'PAPER_LAWS',
           'Preview', 'PurePursuit', 'RegulatedPurePursuit', 'registry', 'TrackingLaw']
