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
from typing import Any, Dict, Iterable, List, Optional, Sequence

from rcl_interfaces.msg import ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.exceptions import ParameterException, ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..core.parameters.schema import ParameterError, Spec, validated

__all__ = ['declare', 'descriptor', 'overrides', 'ParameterError', 'read', 'refuse_unknown',
           'result', 'Spec', 'updated', 'validated']


def descriptor(spec: Spec) -> ParameterDescriptor:
    """Return the descriptor of ``spec`` that ``ros2 param describe`` shows."""
    described = ParameterDescriptor(description=spec.description, read_only=spec.read_only,
                                    additional_constraints=spec.constraints)
    if isinstance(spec.default, float):
        # an integer override may stand for a float; validated() types and ranges it
        described.dynamic_typing = True
    elif isinstance(spec.default, int) and not isinstance(spec.default, bool):
        described.type = ParameterType.PARAMETER_INTEGER
    elif isinstance(spec.default, tuple):
        # an empty default has no type of its own: say it is a string array
        described.type = ParameterType.PARAMETER_STRING_ARRAY
    return described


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
    values = {}
    for spec in specs:
        default = spec.default
        if default == ():
            # rclpy cannot infer a type from an empty list: declare the type, no value
            default = Parameter.Type.STRING_ARRAY
        elif isinstance(default, tuple):
            default = list(default)
        try:
            node.declare_parameter(spec.name, default, descriptor(spec))
            value = node.get_parameter(spec.name).value
        except ParameterUninitializedException:
            value = spec.default
        except ParameterException as error:
            msg = f'parameter {spec.name!r} refused: {error}'
            if check:
                raise ParameterError(msg) from None
            node.declare_parameter(spec.name, default, descriptor(spec),
                                   ignore_override=True)
            value = Refused(msg)   # said by read()
        values[spec.name] = validated(spec, value) if check else value
    return values


@dataclass(frozen=True)
class Refused:
    """An override rclpy could not declare (a wrong type), kept to be said on configure."""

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
