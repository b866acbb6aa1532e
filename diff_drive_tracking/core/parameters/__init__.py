"""
Every node's parameters as data, without ROS: the one source each is derived from.

- :mod:`.schema`: :class:`Spec` (one parameter) and :func:`validated` (one check);
- :mod:`.controller`: the controller's table and its mapping to the core's configuration;
- :mod:`.simulator`, :mod:`.trajectory_publisher`, :mod:`.recorder`: the other nodes'
  tables.

:data:`SCHEMAS` names each node's table; the nodes declare from it
(:mod:`...nodes.parameters`), and the parameter files and the README's tables are
generated from it (:mod:`...boundary.parameter_files`).
"""

from . import controller, recorder, simulator, trajectory_publisher
from .schema import ParameterError, Spec, validated

SCHEMAS = {'controller': controller.SPECS, 'simulator': simulator.SPECS,
           'trajectory_publisher': trajectory_publisher.SPECS, 'recorder': recorder.SPECS}

__all__ = ['ParameterError', 'SCHEMAS', 'Spec', 'validated']
