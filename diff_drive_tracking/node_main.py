"""
The Jazzy-form ``main`` shared by the three nodes.

``rclpy.init(args=args)``; construct the node (a refused parameter ends the process with
one line on stderr and status 2, no traceback); ``rclpy.spin``; on Ctrl-C or an external
shutdown stop cleanly; finally let the node send its last messages, destroy it and shut
down.
"""

import sys
from typing import Callable, List, Optional

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from .core.scenario import ScenarioError
from .parameters import ParameterError


def run(name: str, factory: Callable[[], Node], args: Optional[List[str]] = None) -> int:
    """
    Run one node until shutdown; return the process exit status.

    :param name: the executable's name, for error messages
    :param factory: builds the node (after rclpy.init)
    :param args: command-line arguments (``--ros-args ...``), None for sys.argv
    """
    rclpy.init(args=args)
    try:
        node = factory()
    except (ParameterError, ScenarioError) as error:
        print(f'{name}: error: {error}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        stop = getattr(node, 'stop', None)
        if stop is not None:
            stop()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
