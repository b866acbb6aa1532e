"""
The reference of the scenario file, generated from the tables the loader reads.

Every key of a scenario file with its type and its default, section by section: the top
level (:data:`~..core.scenario.TOP_LEVEL`), the trajectory types, the controller (its keys
are the controller node's parameters, :func:`~..core.parameters.controller.scenario_keys`,
and every law's own, with their units and ranges), the sections that fill one dataclass
each (:data:`~..core.scenario.SECTIONS`) and the disturbance types. ``docs/scenarios.md``
holds it between ``<!-- scenario:reference -->`` and ``<!-- /scenario -->``, written by
``ddt parameters --write`` and held equal by the parameter files' test.
"""

from dataclasses import fields, MISSING
import math
from typing import Any, List, Optional

from ..core.laws import registry
from ..core.parameters.controller import law_spec, scenario_keys
from ..core.physics import SETTINGS as PHYSICS_SETTINGS
from ..core.scenario import DISTURBANCE_TYPES, REQUIRED, Scenario, SECTIONS, TOP_LEVEL
from ..core.schema import Spec
from ..core.trajectories import TRAJECTORY_TYPES

START = '<!-- scenario:reference -->'
END = '<!-- /scenario -->'
# what a default that is no plain value means
SAID = {None: "the reference's at t = 0"}


def _value(value: Any) -> str:
    """Return a default as the file would give it."""
    if value is REQUIRED or value is MISSING:
        return 'required'
    if value in SAID and not isinstance(value, (int, float)):
        return SAID[value]
    if isinstance(value, float) and math.isinf(value):
        return '`.inf`'
    if isinstance(value, bool):
        return f'`{str(value).lower()}`'
    if isinstance(value, str):
        return f'`{value}`' if value else "`''`"
    return f'`{value}`'


def _kind(annotation: Any) -> str:
    """Return a field's type in the words of the parameter tables."""
    name = getattr(annotation, '__name__', str(annotation))
    if 'TimedPoint' in str(annotation):
        return 'list of {x, y, t, yaw}'
    return {'float': 'float', 'int': 'int', 'str': 'string', 'bool': 'bool'}.get(
        name, 'float or none' if 'float' in str(annotation) else name)


def _dataclass_rows(cls, units: Optional[dict] = None) -> List[str]:
    """Return one row per field of ``cls``: key, type, default (and unit, given units)."""
    rows = []
    for f in fields(cls):
        row = f'| `{f.name}` | {_kind(f.type)} | {_value(f.default)} |'
        rows.append(row if units is None else f'{row} {units.get(f.name, "")} |')
    return rows


def _spec_row(spec: Spec) -> str:
    """Return a controller key's row: its parameter's type, default, unit and range."""
    said = '; '.join(part for part in ([spec.unit] if spec.unit else []) +
                     ([spec.constraints] if spec.constraints else []))
    return f'| `{spec.name}` | {spec.kind} | {_value(spec.default)} | {said} |'


HEAD = ['| key | type | default | unit, range |', '|---|---|---|---|']
PLAIN = ['| key | type | default |', '|---|---|---|']   # units: the example above


def _controller() -> List[str]:
    """Return the controller section's rows."""
    gains = ('| `gains`, `poles` or `lqr` | mapping | the real-base poles (`core/defaults.py`) '
             '| `gains: {k1, k2, k3, k4}`, `poles: {natural_frequency_x, damping_x, '
             'natural_frequency_y, damping_y}`, `lqr: {q_position_x, q_velocity_x, r_x, '
             'q_position_y, q_velocity_y, r_y}`; one of them |')
    rows = [_spec_row(law_spec()), gains]
    rows += [_spec_row(spec) for spec in scenario_keys().values()]
    rows += [_spec_row(spec) for spec in registry.law_specs()]
    return rows


def _trajectories() -> List[str]:
    """Return one table per trajectory type (``type: <name>``)."""
    lines = []
    for kind, cls in TRAJECTORY_TYPES.items():
        units = getattr(cls, 'UNITS', None)
        lines += ['', f'`type: {kind}`', '', *(HEAD if units else PLAIN),
                  *_dataclass_rows(cls, units)]
    return lines + ['', '`type: path_file`: `file`, a CSV of t, x, y, yaw (relative to the '
                    "scenario file), read as the points of `waypoints`, with that type's "
                    'limits.']


def _physics() -> List[str]:
    """Return the physics section's rows: its settings with their units and ranges."""
    section = SECTIONS['physics']
    defaults = {f.name: f.default for f in fields(section)}
    return [_spec_row(Spec(s.name, defaults[s.name], s.description, s.minimum, s.maximum,
                           s.choices, exclusive_minimum=s.exclusive_minimum, unit=s.unit))
            for s in PHYSICS_SETTINGS]


def scenario_reference() -> str:
    """Return the markdown reference of every key of a scenario file."""
    kinds = {f.name: _kind(f.type) for f in fields(Scenario)}
    lines = ['### Top level', '', *PLAIN]
    lines += [f'| `{key}` | {kinds[key]} | {_value(default)} |'
              for key, default in TOP_LEVEL.items()]
    lines += ['| `trajectory` | mapping | required: a `type` and its keys, below |',
              '', '### `trajectory`', *_trajectories(),
              '', '### `controller`', '', *HEAD, *_controller()]
    for name, cls in SECTIONS.items():
        table = [*HEAD, *_physics()] if name == 'physics' else [*PLAIN, *_dataclass_rows(cls)]
        lines += ['', f'### `{name}`', '', *table]
    lines += ['', '### `disturbances`: a list, each with its `type`']
    for kind, cls in DISTURBANCE_TYPES.items():
        lines += ['', f'`type: {kind}`', '', *PLAIN, *_dataclass_rows(cls)]
    return '\n'.join(lines)


def with_reference(text: str) -> str:
    """Return ``text`` with the reference between its markers replaced (if it has them)."""
    if START not in text:
        return text
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    return f'{head}{START}\n{scenario_reference()}\n{END}{tail}'
