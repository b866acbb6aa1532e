"""
The Jazzy-form ``main`` shared by the three nodes.

``rclpy.init(args=args)``; construct the node (a refused parameter ends the process with
one line on stderr and status 2, no traceback); ``rclpy.spin``; on Ctrl-C or an external
shutdown stop cleanly; finally let the node send its last messages, destroy it and shut
down.

rclpy's own signal handler shuts the context down before ``finally`` runs, and a node can
then publish nothing: the controller could not send its final zero. So SIGINT and SIGTERM
are turned into KeyboardInterrupt here instead, and the context stays valid until
:func:`rclpy.try_shutdown`.
"""

import signal
import sys
from typing import Callable, List, Optional

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from .core.scenario import ScenarioError
from .parameters import ParameterError


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def run(name: str, factory: Callable[[], Node], args: Optional[List[str]] = None) -> int:
    """
    Run one node until shutdown; return the process exit status.

    :param name: the executable's name, for error messages
    :param factory: builds the node (after rclpy.init)
    :param args: command-line arguments (``--ros-args ...``), None for sys.argv
    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, _interrupt)
    signal.signal(signal.SIGTERM, _interrupt)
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
