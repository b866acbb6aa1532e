"""
ROS parameters declared from a node's schema, with descriptors and one validation path.

Each node's parameters are :class:`~..core.parameters.Spec` rows (the ROS-free schema of
:mod:`..core.parameters`). :func:`declare` declares them with a ParameterDescriptor (the
range and choices in its ``additional_constraints``) and returns their values;
:func:`validated` checks one value against its row, and is used both at start-up and by
the nodes' set-parameters callbacks, so a value refused at start-up is refused the same way
at run time. A float parameter accepts an integer (``-p k1:=3``) and stores it as a float.
"""

from dataclasses import dataclass
import difflib
import math
from typing import Any, Dict, Iterable, List, Optional, Sequence

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..core.parameters.controller import RENAMED
from ..core.schema import ParameterError, Spec, validated

__all__ = ['as_declared', 'declare', 'descriptor', 'overrides', 'ParameterError', 'read',
           'refuse_unknown', 'result', 'Spec', 'updated', 'validated']


def descriptor(spec: Spec) -> ParameterDescriptor:
    """
    Return the descriptor of ``spec`` that ``ros2 param describe`` shows.

    The type is fixed (``dynamic_typing`` off) and a numeric range goes in as a
    FloatingPointRange or IntegerRange, so rcl refuses a value outside it and
    rqt_reconfigure draws a slider. A range is inclusive in ROS: a strict minimum (a rate
    that must exceed 0) is refused by :func:`validated` on top of it. An integer given for a
    float parameter is taken as the float it stands for (see :func:`declare`).
    """
    described = ParameterDescriptor(description=spec.description, read_only=spec.read_only,
                                    additional_constraints=spec.constraints)
    if isinstance(spec.default, tuple):
        # an empty default has no type of its own: say it is a string array
        described.type = ParameterType.PARAMETER_STRING_ARRAY
    else:
        described.type = Parameter.Type.from_parameter_value(spec.default).value
    if spec.minimum is None and spec.maximum is None or isinstance(spec.default, bool):
        return described
    low = -math.inf if spec.minimum is None else spec.minimum
    high = math.inf if spec.maximum is None else spec.maximum
    if isinstance(spec.default, float):
        described.floating_point_range = [FloatingPointRange(
            from_value=float(low), to_value=float(high), step=0.0)]
    elif isinstance(spec.default, int):
        described.integer_range = [IntegerRange(
            from_value=int(max(low, -2**63)), to_value=int(min(high, 2**63 - 1)), step=1)]
    return described


def as_declared(specs: Sequence[Spec], changes: List[Parameter]) -> List[Parameter]:
    """
    Return ``changes`` with an integer for a float parameter turned into that float.

    ``ros2 param set /controller k1 3`` sends an integer; rclpy's pre-set callback hook
    (:func:`declare` installs this) lets the node take it as 3.0 instead of refusing the
    type, as the command line's ``-p k1:=3`` is taken at start-up.
    """
    floats = {spec.name for spec in specs if isinstance(spec.default, float)}
    return [Parameter(change.name, value=float(change.value))
            if change.name in floats and change.type_ == Parameter.Type.INTEGER else change
            for change in changes]


# parameters every rclpy node may be given besides its own
ROS_PARAMETERS = ('use_sim_time', 'start_type_description_service')
ROS_PARAMETER_PREFIXES = ('qos_overrides.',)


def refuse_unknown(node: Node, specs: Sequence[Spec]) -> None:
    """
    Refuse overrides (``-p``, ``--params-file``, parameter_overrides) the node does not own.

    rclpy keeps an override of an undeclared name without a word, so a misspelt
    ``max_linear_sped:=0.1`` would leave the limit at its default. The overrides are the
    node's ``_parameter_overrides`` (rclpy has no public accessor for them).

    :raises ParameterError: naming the unknown parameter and the closest known name
    """
    known = [spec.name for spec in specs]
    for name in sorted(getattr(node, '_parameter_overrides', {})):
        if name in known or name in ROS_PARAMETERS or name.startswith(ROS_PARAMETER_PREFIXES):
            continue
        close = difflib.get_close_matches(name, known, n=1)
        if RENAMED.get(name) in known:
            close = [RENAMED[name]]    # a name of before (CHANGELOG)
        hint = f'; did you mean {close[0]!r}?' if close else ''
        msg = f'parameter {name!r} is not a parameter of node {node.get_name()!r}{hint}'
        raise ParameterError(msg)


def declare(node: Node, specs: Sequence[Spec], *, check: bool = True) -> Dict[str, Any]:
    """
    Declare every parameter of ``specs`` on ``node`` and return the validated values.

    :param check: False (a managed node, which checks them on configure with :func:`read`):
        refuse nothing now, and return the values as given
    :raises ParameterError: for an override the node does not own (see
        :func:`refuse_unknown`), or the first value (override or file) that is refused
    """
    if check:
        refuse_unknown(node, specs)
    given = getattr(node, '_parameter_overrides', {})
    for parameter in as_declared(specs, [given[spec.name] for spec in specs
                                         if spec.name in given]):
        given[parameter.name] = parameter
    node.add_pre_set_parameters_callback(lambda changes: as_declared(specs, changes))
    values = {}
    for spec in specs:
        default = spec.default
        if default == ():
            # rclpy cannot infer a type from an empty list: declare the type, no value
            default = Parameter.Type.STRING_ARRAY
        elif isinstance(default, tuple):
            default = list(default)
        refusal = _refusal(spec, given.get(spec.name))
        if refusal is not None and check:
            raise ParameterError(refusal)
        try:
            node.declare_parameter(spec.name, default, descriptor(spec),
                                   ignore_override=refusal is not None)
            value = node.get_parameter(spec.name).value
        except ParameterUninitializedException:
            value = spec.default
        if refusal is not None:
            value = Refused(refusal)   # a managed node: said by read() on configure
        values[spec.name] = validated(spec, value) if check else value
    return values


def _refusal(spec: Spec, override: Optional[Parameter]) -> Optional[str]:
    """Return why an override is refused (as :func:`validated` says it), None if it is not."""
    if override is None:
        return None
    try:
        validated(spec, override.value)
    except ParameterError as error:
        return str(error)
    return None


@dataclass(frozen=True)
class Refused:
    """An override that is refused, kept to be said on configure (a managed node)."""

    reason: str


def read(node: Node, specs: Sequence[Spec], declared: Dict[str, Any]) -> Dict[str, Any]:
    """
    Return the current values of ``specs``, validated (a managed node's configure).

    :param declared: what :func:`declare` returned with ``check=False``
    :raises ParameterError: as :func:`declare` would have
    """
    refuse_unknown(node, specs)
    values = {}
    for spec in specs:
        if isinstance(declared.get(spec.name), Refused):
            raise ParameterError(declared[spec.name].reason)
        try:
            value = node.get_parameter(spec.name).value
        except ParameterUninitializedException:
            value = spec.default
        values[spec.name] = validated(spec, value)
    return values


def updated(specs: Sequence[Spec], current: Dict[str, Any],
            changes: Iterable[Any]) -> Dict[str, Any]:
    """
    Return ``current`` with the rclpy Parameters in ``changes`` applied and validated.

    :raises ParameterError: if a change is refused
    """
    by_name = {spec.name: spec for spec in specs}
    values = dict(current)
    for parameter in changes:
        spec = by_name.get(parameter.name)
        if spec is None:
            continue  # use_sim_time and other parameters the node does not own
        values[spec.name] = validated(spec, parameter.value)
    return values


def overrides(values: Dict[str, Any]) -> List[Parameter]:
    """Return {name: value} as parameter overrides for a node; None values are left out."""
    return [Parameter(name, value=value) for name, value in values.items()
            if value is not None]


def result(error: Optional[Exception]) -> SetParametersResult:
    """Return the set-parameters answer: accepted, or refused with the error's text."""
    if error is None:
        return SetParametersResult(successful=True)
    return SetParametersResult(successful=False, reason=str(error))
