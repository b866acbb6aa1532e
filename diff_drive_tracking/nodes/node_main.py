"""
The Jazzy-form ``main`` shared by the three nodes.

``rclpy.init(args=args)``; construct the node (a refused parameter ends the process with
one line on stderr and status 2, no traceback); ``rclpy.spin``; on Ctrl-C or an external
shutdown stop cleanly; finally let the node send its last messages, destroy it and shut
down. A node that failed in a callback (the controller: one error line, then a zero
command) ends the process with status 1, as does an exception that escapes the executor.

rclpy's own signal handler shuts the context down before ``finally`` runs, and a node can
then publish nothing: the controller could not send its final zero. So SIGINT, SIGTERM and
SIGHUP are turned into a stop request here instead (:func:`stop_on_signals`), and the context
stays valid until :func:`rclpy.try_shutdown`. The request is a flag, not an exception, so a
signal never cuts a callback in half (a recorder writing a message, for one). Python runs
the handler only between bytecodes, and ``rclpy.spin`` can block in C for ever (a sim-time
timer whose clock has stopped), so the loop below is ``rclpy.spin`` with a bounded wait:
``spin_once(timeout_sec=WAKE_PERIOD)``, then a look at the flag.

On the way out each node first waits (at most DELIVERY_TIMEOUT) until its reliable
publishers' last messages are acknowledged (:func:`deliver_last`), then says what it
published, one info line (:class:`Publications`):
``published {"/odom": [9000, 0], ...}``, per topic the messages and, of those, the ones
sent before any subscriber had matched (which no recorder could hold). ``ddt bench
--soak`` holds them against the bag.

The nodes spin rclpy's EventsExecutor: each wake-up of the SingleThreadedExecutor rebuilds
its wait set in Python (two QoS event handlers for every publisher and subscription, besides
the subscriptions, timers and services), and a lockstep run across processes went about
twice as fast on the EventsExecutor (``ddt bench``). ``DDT_EXECUTOR=single`` in
the environment puts every node on the SingleThreadedExecutor (``events`` forces the other),
should the experimental executor misbehave on an install (docs/performance.md).
"""

import io
import json
import os
from pathlib import Path
import signal
import sys
import threading
import time
from typing import Callable, Dict, List, Optional

import rclpy
from rclpy.duration import Duration
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
import yaml

from .parameters import ParameterError
from ..core.scenario import ScenarioError

WAKE_PERIOD = 0.1   # [s] longest time a signal waits to be seen
DELIVERY_TIMEOUT = 1.0   # [s] at most this long on the way out for the last messages to go
EXECUTOR_VARIABLE = 'DDT_EXECUTOR'   # events | single: overrides a node's executor


def init_context(log_level: str, domain_id: Optional[int] = None):
    """
    Return a new initialized rclpy context whose nodes log at ``log_level`` and above.

    ``--log-level`` sets the level of the whole process (rcutils' default logger), not of
    the context: the caller's own nodes would go quiet too, for good. So the level before
    is kept on the context, and :func:`end_context` puts it back.
    """
    previous = rclpy.logging.get_logger_level('')
    context = rclpy.Context()
    rclpy.init(args=['--ros-args', '--log-level', log_level], context=context,
               domain_id=domain_id)
    context.ddt_log_level = previous
    return context


def end_context(context) -> None:
    """Shut down a context of :func:`init_context` and give the process its log level back."""
    rclpy.try_shutdown(context=context)
    previous = getattr(context, 'ddt_log_level', None)
    if previous is not None:
        rclpy.logging.set_logger_level('', previous)


def make_executor(context, events: bool) -> Executor:
    """
    Return rclpy's EventsExecutor (``events``) or its SingleThreadedExecutor.

    The EventsExecutor enables faulthandler on sys.stderr, which fails where stderr is no
    file (captured by a test, a notebook): the SingleThreadedExecutor then, same messages.

    :param context: the rclpy context to spin in; None for the default one
    """
    if events:
        try:
            return EventsExecutor(context=context)
        except io.UnsupportedOperation:
            pass
    return SingleThreadedExecutor(context=context)


def stop_on_signals() -> threading.Event:
    """Make SIGINT, SIGTERM and SIGHUP request a stop; return the event they set."""
    stop = threading.Event()

    def request(signum, frame):
        stop.set()

    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        # SIGHUP: the terminal (or ssh session) the node ran in went away
        signal.signal(signum, request)
    return stop


def check_params_files(args: List[str]) -> None:
    """
    Read each ``--params-file`` of the ROS arguments before rcl does, for a one-line error.

    :raises ParameterError: for a file that is missing, unreadable or not YAML
    """
    for flag, path in zip(args, args[1:]):
        if flag != '--params-file':
            continue
        try:
            with Path(path).expanduser().open(encoding='utf-8') as stream:
                yaml.safe_load(stream)
        except (OSError, UnicodeDecodeError) as error:
            msg = f'--params-file {path!r}: cannot be read: {error.strerror or error}' \
                if isinstance(error, OSError) else f'--params-file {path!r}: not UTF-8 text'
            raise ParameterError(msg) from None
        except yaml.YAMLError as error:
            mark = getattr(error, 'problem_mark', None)
            where = f' at line {mark.line + 1}' if mark is not None else ''
            msg = (f'--params-file {path!r}: YAML syntax error{where}: '
                   f'{getattr(error, "problem", None) or error}')
            raise ParameterError(msg) from None


class Publications:
    """
    Count what each publisher of a node publishes, per topic.

    Each publisher's ``publish`` is wrapped: one addition per message, and until the topic
    has had a subscriber, one look at the match count (the messages nobody could hear).
    Publishers the node creates later are not counted.
    """

    PREFIX = 'published '   # the closing line: PREFIX + JSON {topic: [messages, unheard]}

    def __init__(self, node: Node):
        self.counts: Dict[str, List[int]] = {}
        for publisher in node.publishers:
            self._wrap(publisher)

    def _wrap(self, publisher) -> None:
        count = self.counts.setdefault(publisher.topic_name, [0, 0])
        publish = publisher.publish
        heard = [False]

        def counted(msg) -> None:
            if not heard[0]:
                heard[0] = publisher.get_subscription_count() > 0
                count[1] += not heard[0]
            count[0] += 1
            publish(msg)

        publisher.publish = counted

    def line(self) -> str:
        """Return the closing line."""
        return self.PREFIX + json.dumps(self.counts, sort_keys=True)

    @classmethod
    def read(cls, text: str) -> Optional[Dict[str, List[int]]]:
        """Return the counts of the last closing line in a node's log ``text`` (None if none)."""
        lines = [line for line in text.splitlines() if cls.PREFIX + '{' in line]
        if not lines:
            return None
        return json.loads(lines[-1][lines[-1].index(cls.PREFIX + '{') + len(cls.PREFIX):])


def deliver_last(node: Node, timeout: float = DELIVERY_TIMEOUT) -> bool:
    """
    Wait until the subscribers have every message the node's reliable publishers sent.

    A process that ends right after a publish (a stop request between two steps of the
    simulator) would take its last messages down with it, unsent: a recorder still running
    would miss them. Bounded by ``timeout`` [s] in all (a subscriber gone without being
    unmatched yet never acknowledges). Return whether every one was acknowledged.
    """
    deadline = time.monotonic() + timeout
    delivered = True
    for publisher in node.publishers:
        if publisher.qos_profile.reliability != ReliabilityPolicy.RELIABLE:
            continue   # best effort: nothing is acknowledged, nothing to wait for
        left = max(deadline - time.monotonic(), 0.0)
        delivered = publisher.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))) and \
            delivered
    return delivered


def init(name: str, args: Optional[List[str]]) -> bool:
    """rclpy.init with the ROS arguments checked; False (after one line on stderr) if refused."""
    argv = list(sys.argv if args is None else args)
    try:
        check_params_files(argv)
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except ParameterError as error:
        print(f'{name}: error: {error}', file=sys.stderr)
        return False
    except RuntimeError as error:   # rclpy's RCLError: an argument rcl cannot parse
        text = str(error).replace('failed to initialize rcl: ', '').split(', at /')[0]
        print(f'{name}: error: {text.strip()}', file=sys.stderr)
        return False
    return True


def run(name: str, factory: Callable[[], Node], args: Optional[List[str]] = None,
        loop: Optional[Callable[[Node, Executor, threading.Event], None]] = None,
        events: bool = False) -> int:
    """
    Run one node until shutdown; return the process exit status.

    :param name: the executable's name, for error messages
    :param factory: builds the node (after rclpy.init)
    :param args: command-line arguments (``--ros-args ...``), None for sys.argv
    :param loop: ``loop(node, executor, stop_requested)`` does the work instead of spinning
        until a stop is requested (a player that ends with its bag, for one)
    :param events: spin with rclpy's EventsExecutor (several times the callback rate of
        the SingleThreadedExecutor here), unless ``DDT_EXECUTOR`` says otherwise
    """
    choice = os.environ.get(EXECUTOR_VARIABLE, 'events' if events else 'single')
    if choice not in ('events', 'single'):
        print(f'{name}: error: {EXECUTOR_VARIABLE} must be events or single, got {choice!r}',
              file=sys.stderr)
        return 2
    if not init(name, args):
        return 2
    stop_requested = stop_on_signals()
    try:
        node = factory()
    except (ParameterError, ScenarioError) as error:
        print(f'{name}: error: {error}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    except RuntimeError as error:
        # rclpy's RCLError: a name (node, namespace, topic) or argument rcl refuses
        print(f'{name}: error: {str(error).split(", at /")[0]}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = make_executor(None, choice == 'events')
    executor.add_node(node)
    publications = Publications(node)
    status = 0
    try:
        if loop is not None:
            loop(node, executor, stop_requested)
        else:
            while rclpy.ok() and not stop_requested.is_set() and not failed(node):
                executor.spin_once(timeout_sec=WAKE_PERIOD)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as error:     # noqa: B902 a callback's fault: stop, in one line
        node.get_logger().error(f'internal error, {type(error).__name__}: {error}: stopping')
        status = 1
    finally:
        stop = getattr(node, 'stop', None)
        if stop is not None:
            stop()      # the controller's final zero
        if rclpy.ok() and not deliver_last(node):
            node.get_logger().warn(f'stopping with messages not yet acknowledged after '
                                   f'{DELIVERY_TIMEOUT:g} s')
        node.get_logger().info(publications.line())
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 1 if failed(node) else status


def failed(node: Node) -> bool:
    """Return whether ``node`` stopped itself after a fault in a callback (the controller)."""
    return bool(getattr(node, 'failed', False))
