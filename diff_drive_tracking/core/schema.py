"""
A parameter as data: one :class:`Spec` row per parameter, and one check of a value.

The rows are the one source of each parameter's name, type (that of its default),
default, unit, range or choices, whether it may change at run time, and a one-line
description. Everything else is derived from them: the ROS declarations and descriptors
(:mod:`..nodes.parameters`), the shipped parameter files and the README's tables
(:mod:`..boundary.parameter_files`), and the mapping to the core's configuration
(:mod:`.parameters.controller`). :func:`validated` is the one check of a value, used at
start-up, by the set-parameters callbacks and for the scenario file's controller section,
so a value is refused the same way wherever it comes from. A float parameter accepts an
integer and stores it as a float.

A configuration dataclass can hold its rows itself: each field made by :func:`parameter`
carries its description, range and unit, :func:`specs_of` gives its rows under a prefix
(``kanayama.kx``), and :func:`check_fields` checks an instance against them, so the
default, the range and the name are stated once, in the field.
"""

from dataclasses import dataclass, field, fields
import math
import numbers
from typing import Any, Optional, Tuple


class ParameterError(ValueError):
    """A parameter value the node cannot run with."""


@dataclass(frozen=True)
class Spec:
    """One parameter: its default fixes its type (float, int, bool, str, or a tuple of str)."""

    name: str
    default: Any
    description: str
    minimum: Optional[float] = None      # inclusive
    maximum: Optional[float] = None      # inclusive
    choices: Tuple[str, ...] = ()
    read_only: bool = False              # False: it may change at run time
    exclusive_minimum: bool = False      # minimum itself not allowed (e.g. rates > 0)
    unit: str = ''                       # SI, REP 103: m, s, rad and what they make

    @property
    def kind(self) -> str:
        """Return the type's name as a parameter file and a table give it."""
        if isinstance(self.default, tuple):
            return 'string[]'
        return {bool: 'bool', int: 'int', float: 'float', str: 'string'}[type(self.default)]

    @property
    def constraints(self) -> str:
        """Return the range and the choices in words (empty if neither)."""
        said = []
        if self.minimum is not None or self.maximum is not None:
            low = '-inf' if self.minimum is None else f'{self.minimum:g}'
            high = 'inf' if self.maximum is None else f'{self.maximum:g}'
            bracket = '(' if self.exclusive_minimum else '['
            said.append(f'range {bracket}{low}, {high}]')
        if self.choices:
            said.append('one of ' + ', '.join(choice or "''" for choice in self.choices))
        return '; '.join(said)


def validated(spec: Spec, value: Any) -> Any:
    """
    Return ``value`` checked against ``spec`` and converted to its type.

    :raises ParameterError: naming the parameter, what is allowed and what was given
    """
    kind = type(spec.default)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if kind is tuple and isinstance(value, (list, tuple)) and \
            all(isinstance(item, str) for item in value):
        value = tuple(value)
    if type(value) is not kind:
        kind_name = 'list of strings' if kind is tuple else kind.__name__
        msg = (f'parameter {spec.name!r} must be of type {kind_name}, '
               f'got {value!r} ({type(value).__name__})')
        raise ParameterError(msg)
    if kind is float and math.isnan(value):
        msg = f'parameter {spec.name!r} must be a number, got nan'
        raise ParameterError(msg)
    if spec.minimum is not None and (value < spec.minimum or
                                     (spec.exclusive_minimum and value == spec.minimum)):
        relation = '>' if spec.exclusive_minimum else '>='
        msg = f'parameter {spec.name!r} must be {relation} {spec.minimum:g}, got {value!r}'
        raise ParameterError(msg)
    if spec.maximum is not None and value > spec.maximum:
        msg = f'parameter {spec.name!r} must be <= {spec.maximum:g}, got {value!r}'
        raise ParameterError(msg)
    if spec.choices and value not in spec.choices:
        msg = (f'parameter {spec.name!r} must be one of {", ".join(spec.choices)}, '
               f'got {value!r}')
        raise ParameterError(msg)
    return value


def parameter(default: Any, description: str, minimum: Optional[float] = None,
              maximum: Optional[float] = None, *, exclusive_minimum: bool = False,
              unit: str = '', choices: Tuple[str, ...] = (), read_only: bool = False,
              group: str = ''):
    """
    Return a dataclass field whose default and row (:class:`Spec`) are stated here.

    :param group: the namespace of its parameter on the node (``estimator``:
        ``estimator.scale_drift``), empty for none
    """
    row = {'description': description, 'minimum': minimum, 'maximum': maximum,
           'exclusive_minimum': exclusive_minimum, 'unit': unit, 'choices': choices,
           'read_only': read_only}
    return field(default=default, metadata={'spec': row, 'group': group})


def specs_of(cls, prefix: str = '') -> Tuple[Spec, ...]:
    """
    Return the rows of the :func:`parameter` fields of ``cls``.

    Each is named ``prefix.group.field`` with the empty parts left out: ``kanayama.kx``
    (prefix ``kanayama``), ``estimator.scale_drift`` (group ``estimator``), ``min_speed``.
    """
    return tuple(Spec('.'.join(part for part in (prefix, f.metadata['group'], f.name)
                               if part), f.default, **f.metadata['spec'])
                 for f in fields(cls) if 'spec' in f.metadata)


def check_fields(instance, prefix: str = '') -> None:
    """
    Check each :func:`parameter` field of a frozen dataclass against its row.

    Any real number given for a float field (an integer, a numpy float) is stored as that
    float.

    :raises ParameterError: naming the parameter, what is allowed and what was given
    """
    for spec in specs_of(type(instance), prefix):
        name = spec.name.rsplit('.', 1)[-1]
        value = getattr(instance, name)
        if isinstance(spec.default, float) and isinstance(value, numbers.Real) and \
                not isinstance(value, bool):
            value = float(value)
        object.__setattr__(instance, name, validated(spec, value))
