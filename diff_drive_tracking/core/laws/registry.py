"""
The laws the controller can run, each one a :class:`LawPlugin`, and the registry of them.

A law is one module: its :class:`~.base.TrackingLaw`, the dataclass of its own parameters
(each field made with :func:`..schema.parameter`, so its default, range, unit and
description are stated once), its batch form and its tuning space, gathered in one
:class:`LawPlugin` that the module hands to :func:`register`. Everything else comes from
the registry: the ``law`` parameter's choices, the node's declarations and parameter
files (a law's parameters are namespaced by its name, as Nav2 namespaces a controller
plugin's: ``kanayama.kx``, ``mpc.horizon``), the scenario file's keys, ``ddt``'s choices
and ``ddt tune``'s spaces.

The package's laws register when :mod:`diff_drive_tracking.core.laws` is imported; an
installed package adds its own through the entry point group ``diff_drive_tracking.laws``
(each entry a LawPlugin), and a test through :func:`registered`.
"""

import contextlib
from dataclasses import dataclass
from importlib import metadata
from typing import Any, Callable, Dict, Iterator, Mapping, Optional, Tuple

import numpy as np

from .base import Law, TrackingLaw
from ..schema import Spec, specs_of

ENTRY_POINTS = 'diff_drive_tracking.laws'
BUILT_IN = tuple(Law)    # the package's own laws: never unregistered


def geometric(low: float, high: float, count: int) -> Tuple[float, ...]:
    """Return ``count`` values from ``low`` to ``high`` in equal ratios (a search's grid)."""
    return tuple(float(v) for v in np.geomspace(low, high, count))


@dataclass(frozen=True)
class TuningSpace:
    """
    How ``ddt tune`` searches a law's parameters (:mod:`...studies.tune`).

    The point a search moves is the law's :attr:`LawPlugin.tuned` parameters, in order.
    The grid varies two values (``second`` ``(None,)`` for one) that ``point`` turns into a
    point; the local search scales the entries ``moves`` names together; the optimizer
    samples ``box`` (name, low, high) on a log scale and ``from_box`` makes the point.
    """

    name: str
    first: Tuple[float, ...]
    second: Tuple[Optional[float], ...]
    point: Callable[..., Tuple[float, ...]]
    moves: Tuple[Tuple[int, ...], ...]
    box: Tuple[Tuple[str, float, float], ...]
    from_box: Callable[..., Tuple[float, ...]]


def each_alone(name: str, first: Tuple[float, ...], second: Tuple[float, ...], third: float,
               box: Tuple[Tuple[str, float, float], ...]) -> TuningSpace:
    """
    Return the space of three parameters set as they are (the MPC's weights, RPP's).

    The grid varies the first two with the third at ``third``; the local search and the
    optimizer move each of the three alone.
    """
    return TuningSpace(name, first, second, lambda a, b: (a, b, third), ((0,), (1,), (2,)),
                       box, lambda *point: point)


@dataclass(frozen=True)
class LawPlugin:
    """One law: how to build it, its own parameters, its batch form and its search space."""

    name: str          # the value of the law parameter, and its parameters' namespace
    label: str         # how tables, figures and bags name it
    description: str   # what it is, in a few words (the law parameter's description)
    make: Callable[[Any], TrackingLaw]    # ControllerConfig -> the law
    parameters: Optional[type] = None     # frozen dataclass of its own parameters
    # the array form over N runs (start_batch, step_batch, gains of a config); None: the
    # scalar step run by run (:mod:`.looped`)
    batch: Optional[Tuple[Callable, Callable, Callable]] = None
    tuned: Tuple[str, ...] = ()           # parameters a batch's runs and a search may vary
    space: Optional[TuningSpace] = None   # None: the law has no gains (or the paper's)

    def specs(self) -> Tuple[Spec, ...]:
        """Return the rows of its own parameters, named ``<law>.<field>``."""
        return specs_of(self.parameters, self.name) if self.parameters else ()

    def defaults(self):
        """Return the law's parameters, each at its default; None for a law without any."""
        return self.parameters() if self.parameters else None


_PLUGINS: Dict[str, LawPlugin] = {}


def register(plugin: LawPlugin) -> None:
    """Add ``plugin`` to the registry; ValueError if its name is taken by another."""
    known = _PLUGINS.get(plugin.name)
    if known is not None and known is not plugin:
        msg = f'a law named {plugin.name!r} is registered already'
        raise ValueError(msg)
    if not plugin.name.isidentifier() or plugin.name != plugin.name.lower():
        msg = f'a law name is a lower-case identifier (a parameter namespace), got {plugin.name!r}'
        raise ValueError(msg)
    Law._named(plugin.name)
    _PLUGINS[plugin.name] = plugin


def unregister(name: str) -> None:
    """Remove a law that :func:`register` added (the package's own stay)."""
    if name in BUILT_IN:
        msg = f"law {name!r} is one of the package's own"
        raise ValueError(msg)
    _PLUGINS.pop(name, None)
    Law._known.pop(name, None)


@contextlib.contextmanager
def registered(plugin: LawPlugin) -> Iterator[LawPlugin]:
    """Register ``plugin`` for the ``with`` block (a test's law)."""
    register(plugin)
    try:
        yield plugin
    finally:
        unregister(plugin.name)


def plugin(law: str) -> LawPlugin:
    """Return the plugin of ``law``; ValueError if no such law is registered."""
    try:
        return _PLUGINS[str(Law(law))]
    except KeyError:
        msg = f'law {law!r} has no plugin registered'
        raise ValueError(msg) from None


def plugins() -> Tuple[LawPlugin, ...]:
    """Return every registered law's plugin, the package's first, in the order of Law."""
    return tuple(_PLUGINS[str(law)] for law in Law if str(law) in _PLUGINS)


def law_specs() -> Tuple[Spec, ...]:
    """Return the rows of every registered law's own parameters."""
    return tuple(spec for p in plugins() for spec in p.specs())


def load_entry_points() -> None:
    """Register the laws installed packages offer (entry points diff_drive_tracking.laws)."""
    for entry in metadata.entry_points(group=ENTRY_POINTS):
        register(entry.load())


class _Labels(Mapping):
    """Law -> label, read from the registry (a law registered later has its label too)."""

    def __getitem__(self, law) -> str:
        return plugin(law).label

    def __iter__(self):
        return iter(Law)

    def __len__(self) -> int:
        return len(plugins())


LAW_LABELS = _Labels()
