"""
player: republishes a bag's topics with their original timing (``ddt replay``).

For watching a run in RViz or Foxglove where ``ros2 bag play`` is not installed.

Each recorded topic gets a publisher with the QoS its recorded publishers offered (the
Path is latched again), and each message's bytes are published as recorded, at its log
time scaled by ``rate`` (2.0 plays twice as fast). With ``clock`` the player publishes
``/clock`` from the bag's time (every ``clock_period`` of bag time and before each message),
and the bag's own /clock, if any, is left out, so that nodes on ``use_sim_time`` follow the
replay.
"""

import time
from typing import Iterator, Optional, Tuple

from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg

from . import parameters
from . import qos
from .parameters import ParameterError, Spec
from .recorder import message_class
from ..bags import bag
from ..boundary import conversions as conv

QUEUE = 100   # publisher queue [messages]

SPECS = (
    Spec('bag', '', 'The bag directory to play.', read_only=True),
    Spec('rate', 1.0, 'Playback speed factor: 1.0 is the recorded timing, 2.0 twice as fast.',
         0.0, 1000.0, read_only=True, exclusive_minimum=True),
    Spec('clock', False, "Publish /clock from the bag's time (instead of the bag's /clock).",
         read_only=True),
    Spec('clock_period', 0.01, '/clock period [s of bag time] with clock: true.', 0.0, 10.0,
         read_only=True, exclusive_minimum=True),
    Spec('topics', (), 'Play only these topics (empty: all).', read_only=True),
    Spec('start_delay', 1.0, 'Wait this long [s, wall time] before the first message, so '
         'that subscribers can match.', 0.0, 3600.0, read_only=True),
)


class Player(Node):
    """Plays one bag; call :meth:`step` until it returns False."""

    def __init__(self, **kwargs):
        super().__init__('player', **kwargs)
        values = parameters.declare(self, SPECS)
        try:
            self.info = bag.bag_info(values['bag'])
            # a damaged chunk anywhere stops the replay before it starts: never play bad
            # bytes, nor half a run
            bag.verify_bag(self.info.path)
        except bag.BagError as error:
            raise ParameterError(f"parameter 'bag': {error}") from None
        self._rate = values['rate']
        self._clock_ns = (conv.seconds_to_nanoseconds(values['clock_period'])
                          if values['clock'] else None)
        chosen = set(values['topics'])
        self._players = {}
        for name, topic in self.info.topics.items():
            if (chosen and name not in chosen) or (values['clock'] and name == '/clock'):
                continue
            cls = message_class(topic.msgtype)
            if cls is None:
                self.get_logger().error(f'not playing {name}: type {topic.msgtype} unknown')
                continue
            self._players[name] = self.create_publisher(
                cls, name, qos.playback_profile(topic.offered_qos, QUEUE))
        if self._clock_ns is not None:
            self._clock_pub = self.create_publisher(
                ClockMsg, '/clock', QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self._messages: Iterator[Tuple[str, str, int, bytes]] = bag.read_messages(
            self.info.path, list(self._players))
        self._next: Optional[Tuple[str, str, int, bytes]] = self._read_next()
        self._start_wall = time.monotonic() + values['start_delay']
        self._last_clock: Optional[int] = None
        self.published = 0
        # the messages of the topics it plays
        self.scheduled = sum(self.info.topics[name].count for name in self._players)
        self.get_logger().info(
            f'playing {len(self._players)} topics of {self.info.path} at {self._rate:g}x'
            + (' with /clock' if self._clock_ns is not None else ''))

    def _read_next(self) -> Optional[Tuple[str, str, int, bytes]]:
        """Return the next message of the bag; None at its end, or if the file fails now."""
        try:
            return next(self._messages, None)
        except bag.BagError as error:
            self.get_logger().error(f'stopping the replay: {error}')
            return None

    def _due(self, log_time_ns: int) -> float:
        """Return the wall time [s, monotonic] at which a message of this log time is due."""
        return self._start_wall + (log_time_ns - self.info.start_ns) / conv.NANOSECONDS \
            / self._rate

    def _publish_clock(self, bag_ns: int) -> None:
        msg = ClockMsg()
        conv.fill_clock(msg, bag_ns)
        self._clock_pub.publish(msg)
        self._last_clock = bag_ns

    def step(self) -> Tuple[bool, float]:
        """
        Publish what is due now.

        :return: (whether anything is left to play, wall seconds until the next thing is due)
        """
        if self._next is None:
            return False, 0.0
        now = time.monotonic()
        bag_now = self.info.start_ns + int((now - self._start_wall) * self._rate
                                           * conv.NANOSECONDS)
        while self._next is not None and self._due(self._next[2]) <= now:
            topic, _, log_time, data = self._next
            if self._clock_ns is not None and self._last_clock != log_time:
                self._publish_clock(log_time)
            self._players[topic].publish(data)
            self.published += 1
            self._next = self._read_next()
        if self._clock_ns is not None and now >= self._start_wall and (
                self._last_clock is None or bag_now - self._last_clock >= self._clock_ns):
            self._publish_clock(max(bag_now, self._last_clock or 0))
        if self._next is None:
            return False, 0.0
        wait = self._due(self._next[2]) - now
        if self._clock_ns is not None:
            wait = min(wait, self._clock_ns / conv.NANOSECONDS / self._rate)
        return True, max(0.0, wait)


def play(player: Player, executor, should_stop=lambda: False) -> int:
    """Play the whole bag with ``executor`` spinning in between; return messages published."""
    while not should_stop():
        more, wait = player.step()
        if not more:
            break
        executor.spin_once(timeout_sec=min(wait, 0.1))
    return player.published
