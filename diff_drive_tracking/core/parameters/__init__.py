"""
Every node's parameters as data, without ROS: the one source each is derived from.

- :mod:`..schema`: :class:`Spec` (one parameter) and :func:`validated` (one check);
- :mod:`.controller`: the controller's table and its mapping to the core's configuration;
- :mod:`.simulator`, :mod:`.trajectory_publisher`, :mod:`.recorder`: the other nodes'
  tables.

:data:`SCHEMAS` names each node's table; the nodes declare from it
(:mod:`...nodes.parameters`), and the parameter files and the README's tables are
generated from it (:mod:`...boundary.parameter_files`).
"""

from collections.abc import Mapping
from typing import Iterator, Tuple

from . import controller, recorder, simulator, trajectory_publisher
from ..schema import ParameterError, Spec, validated


class _Schemas(Mapping):
    """Node name -> its rows; the controller's are read anew (the laws registered now)."""

    _TABLES = {'controller': controller.specs, 'simulator': lambda: simulator.SPECS,
               'trajectory_publisher': lambda: trajectory_publisher.SPECS,
               'recorder': lambda: recorder.SPECS}

    def __getitem__(self, node: str) -> Tuple[Spec, ...]:
        return self._TABLES[node]()

    def __iter__(self) -> Iterator[str]:
        return iter(self._TABLES)

    def __len__(self) -> int:
        return len(self._TABLES)


SCHEMAS = _Schemas()

__all__ = ['ParameterError', 'SCHEMAS', 'Spec', 'validated']
