"""
What keeps a node's faults from moving the robot: guarded callbacks, /clock, bad bytes.

- :class:`FailSafe`: a node whose callbacks are wrapped by :meth:`FailSafe.guard`; an
  exception out of one is a fault of the node, which then stops the robot (one error line,
  a zero command) and runs no callback of its own any more;
- :func:`guard_clock`: a /clock before 1970, which rclpy's time source raises on, is
  dropped and said once;
- :func:`subscribe_decoded`: a subscription taken as bytes and decoded by the bags'
  (rosbags') decoder; bytes that do not decode are refused like a NaN.
"""

from pathlib import Path
import traceback
from typing import Callable, Optional, Tuple

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from ..bags import bag


class FailSafe:
    """A node mixin: guarded callbacks, and a safe stop on a fault (see the module doc)."""

    _failure: Optional[str] = None

    def ready(self) -> bool:
        """Return whether the node is configured (a guarded callback runs only then)."""
        raise NotImplementedError

    def stop_safely(self) -> None:
        """Command the robot to rest (after a fault)."""
        raise NotImplementedError

    def guard(self, callback: Callable) -> Callable:
        """
        Return ``callback``, made to do nothing while the node is not ready or has failed.

        A managed node's cleanup destroys its subscriptions and timers, yet rclpy's
        EventsExecutor may still run a callback of theirs for an event queued before: with
        the settings gone it would raise and end the executor, and the node would answer
        no lifecycle service any more. An exception out of the callback is a fault of this
        node (see :meth:`fail`): the robot is stopped, not left driving on the last
        command of a dead process.
        """
        def guarded(*args) -> None:
            if not self.ready() or self.failed:
                return
            try:
                callback(*args)
            except Exception as error:     # noqa: B902 the one place every fault ends
                self.fail(error)
        return guarded

    @property
    def failed(self) -> bool:
        """Return whether a callback raised: the node sent its zero and does nothing more."""
        return self._failure is not None

    @property
    def failure(self) -> Optional[str]:
        """Return what the fault was (the error and where), None while there was none."""
        return self._failure

    def fail(self, error: Exception) -> None:
        """
        Stop the robot after ``error`` escaped a callback: one error line, then a zero.

        The node then runs no callback of its own any more; :func:`.node_main.run` sees
        :attr:`failed` and ends the process with status 1, so that a supervisor (a launch
        file's respawn, systemd) can start it again. A base without a command timeout stays
        at rest on the zero instead of driving on with the last command.
        """
        frame = traceback.extract_tb(error.__traceback__)[-1]
        where = f'{Path(frame.filename).name}:{frame.lineno}'
        self._failure = f'{type(error).__name__}: {error} (at {where})'
        self.get_logger().error(f'internal error, {self._failure}: commanding zero and '
                                f'stopping the {self.get_name()}')
        self.stop_safely()


def guard_clock(node: Node) -> None:
    """
    Refuse a /clock message that rclpy's time source cannot take (negative seconds).

    rclpy's own /clock callback (there with use_sim_time) raises on a time before 1970,
    and that would end the executor: the message is dropped and said once instead. Call it
    again after every parameter change, since use_sim_time set at run time makes rclpy
    subscribe to /clock anew.
    """
    clock = next((s for s in node.subscriptions if s.topic_name == '/clock'), None)
    if clock is None or getattr(clock.callback, 'refuses_negative_time', False):
        return
    take = clock.callback
    said = []

    def guarded(msg) -> None:
        if msg.clock.sec >= 0:
            take(msg)
        elif not said:
            said.append(True)
            node.get_logger().warn(f'ignoring /clock at {msg.clock.sec} s: a time before '
                                   '1970 is no ROS time (said once)')

    guarded.refuses_negative_time = True
    clock.callback = guarded


def subscribe_decoded(node: Node, msg_type, topic: str, handler: Callable,
                      refuse: Callable[[str, Exception], None], guard: Callable,
                      qos_profile=10):
    """
    Subscribe ``node`` to ``topic`` as bytes, decoded with the bags' (rosbags') decoder.

    The same message, in the same attribute names, a good deal faster than rclpy's message
    objects (odometry and reference come every cycle). Bytes that do not decode go to
    ``refuse(topic, error)``; ``guard`` wraps the callback. Return the subscription.
    """
    name = bag.type_name(msg_type)

    def take(data: bytes) -> None:
        try:
            msg = bag.deserialize(data, name, topic)
        except bag.BagError as error:
            refuse(topic, error)
            return
        handler(msg)

    return node.create_subscription(msg_type, topic, guard(take), qos_profile, raw=True)


def entities(node: Node) -> Tuple[set, set, set]:
    """Return the node's publishers, subscriptions and timers now (for :func:`remove_since`)."""
    return set(node.publishers), set(node.subscriptions), set(node.timers)


def remove_since(node: Node, before: Optional[Tuple[set, set, set]]) -> None:
    """Destroy the publishers, subscriptions and timers made since ``entities(node)``."""
    if before is None:
        return
    publishers, subscriptions, timers = before
    for publisher in [p for p in node.publishers if p not in publishers]:
        node.destroy_publisher(publisher)
    for subscription in [s for s in node.subscriptions if s not in subscriptions]:
        node.destroy_subscription(subscription)
    for timer in [t for t in node.timers if t not in timers]:
        node.destroy_timer(timer)


def warn_without_clock(node: Node, wait: float, guard: Callable) -> None:
    """Say once, ``wait`` [s, wall] after the start, when use_sim_time is on and no /clock came."""
    def check() -> None:
        if node.get_clock().now().nanoseconds == 0:
            node.get_logger().warn(
                f'use_sim_time is true and no /clock came in {wait:g} s: no cycle runs and '
                'nothing is commanded until the clock does (a base must stop on its own '
                'command timeout)')
        timer.cancel()

    timer = node.create_timer(wait, guard(check), clock=Clock(clock_type=ClockType.STEADY_TIME))
