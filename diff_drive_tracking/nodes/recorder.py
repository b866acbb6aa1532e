"""
recorder: writes a run's topics to a rosbag2 MCAP bag, as ``ros2 bag record`` would.

Subscribes to each topic of ``topics`` (relative names follow the node's namespace and
``-r`` remapping) as soon as it has a publisher, with the type the graph reports and a QoS
every publisher can serve (so the transient-local Path is received even when it was
published before the recorder started), and writes each message's bytes as received, with
its receive time on the node clock (sim time when ``use_sim_time`` is on), to the bag
``output`` (see :mod:`..bags.bag`). Every ``flush_period`` the written data is handed to the
operating system; SIGINT or SIGTERM closes the bag (index, footer, metadata.yaml) once the
messages already received are written (at most ``DRAIN_LIMIT``); after a SIGKILL, ``ddt
recover`` rebuilds the bag from what was flushed.

Messages the middleware reports lost (a publisher's history no longer held them when the
recorder, starved of CPU, asked for them again) are said once per topic when the first goes,
counted in the closing line, and kept in the bag's custom data ``lost_messages``, so that a
bag with a gap says so. What overflows the recorder's own queue (``queue_depth``, deep
enough that a publisher's history runs out first) is not reported.

For a lockstep run, list the simulator's trigger topic in ``subscribe_last`` and count the
recorder in the simulator's ``lockstep_subscribers``: the recorder then subscribes to
``odom`` only after every other topic, and the simulator does not start before.
"""

from datetime import datetime
import importlib
from pathlib import Path
import threading
import time
from typing import Dict, List, Optional

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import QoSMessageLostInfo, SubscriptionEventCallbacks
from rclpy.node import Node

from . import parameters
from . import qos
from .node_main import run, WAKE_PERIOD
from .parameters import ParameterError
from ..bags import bag
from ..boundary.scenario_file import find_scenario, load_scenario
from ..core.parameters.recorder import SPECS

RECORDED_BY = 'diff_drive_tracking recorder'   # custom_data 'recorded_by' of our bags
# on a stop, the bag closes once this many spins in a row, over this long, wrote nothing
DRAIN_IDLE, DRAIN_QUIET = 20, 0.005      # [spins], [s]
DRAIN_LIMIT = 1.0    # [s] ... or after this long at most


def default_output(now: Optional[datetime] = None) -> Path:
    """Return ``bags/rosbag2_YYYY_MM_DD-HH_MM_SS``, rosbag2's default name, under bags/."""
    now = now or datetime.now()
    return Path('bags') / now.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')


def message_class(msgtype: str):
    """Return the rclpy message class of ``pkg/msg/Name``; None if it cannot be imported."""
    package, _, name = msgtype.partition('/msg/')
    try:
        return getattr(importlib.import_module(f'{package}.msg'), name)
    except (ImportError, AttributeError, ValueError):
        return None


def custom_data(scenario: str, law: str) -> Dict[str, str]:
    """Return the bag's custom data: who wrote it, and the run's scenario and law."""
    data = {'recorded_by': RECORDED_BY}
    if scenario:
        path = find_scenario(scenario)
        data['scenario'] = load_scenario(path).name
        data['scenario_yaml'] = path.read_text(encoding='utf-8')
    if law:
        data['law'] = law
    return data


def lost_text(lost: Dict[str, int]) -> str:
    """Return lost messages per topic as the bag's custom data and the log say them."""
    return ', '.join(f'{count} on {topic}' for topic, count in sorted(lost.items()))


class Recorder(Node):
    """Records the listed topics to one bag."""

    def __init__(self, **kwargs):
        super().__init__('recorder', **kwargs)
        values = parameters.declare(self, SPECS)
        self._depth = values['queue_depth']
        self._wanted = [self._resolved('topics', t) for t in values['topics']]
        self._last = {self._resolved('subscribe_last', t) for t in values['subscribe_last']}
        self.output = Path(values['output']) if values['output'] else default_output()
        self._recording: Dict[str, object] = {}
        self._refused: Dict[str, str] = {}   # topic -> reason, logged once
        self.lost: Dict[str, int] = {}       # topic -> messages the middleware reports lost
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(values['discovery_period'], self._discover, clock=wall)
        self.create_timer(values['flush_period'], self._flush, clock=wall)
        # the bag is created last, so that a refused parameter leaves no file behind
        try:
            self.bag: Optional[bag.BagWriter] = bag.BagWriter(
                self.output, custom_data=custom_data(values['scenario'], values['law']))
        except bag.BagError as error:
            raise ParameterError(f"parameter 'output': {error}") from None
        self.get_logger().info(f'recording {len(self._wanted)} topics to {self.output}')

    def _resolved(self, parameter: str, topic: str) -> str:
        """Return a topic's full name (namespace and remapping applied)."""
        try:
            return self.resolve_topic_name(topic)
        except RuntimeError as error:   # rclpy's RCLError for a name rcl cannot expand
            reason = str(error).split(', at /')[0].replace('failed to resolve name: ', '')
            msg = f'parameter {parameter!r}: {topic!r} is no topic name: {reason}'
            raise ParameterError(msg) from None

    @property
    def counts(self) -> Dict[str, int]:
        """Return the messages written per topic."""
        return dict(self.bag.counts) if self.bag is not None else {}

    def pending_topics(self) -> List[str]:
        """Return the listed topics not subscribed to yet (and not refused)."""
        return [t for t in self._wanted
                if t not in self._recording and t not in self._refused]

    def _discover(self) -> None:
        if self.bag is None:
            return
        types = dict(self.get_topic_names_and_types())
        for topic in self.pending_topics():
            if topic in self._last and any(t not in self._last for t in self.pending_topics()):
                continue
            if topic in types:
                self._subscribe(topic, types[topic])

    def _subscribe(self, topic: str, msgtypes: List[str]) -> None:
        publishers = self.get_publishers_info_by_topic(topic)
        if not publishers:
            return
        msgtype = msgtypes[0]
        cls = message_class(msgtype)
        if len(msgtypes) > 1 or cls is None or not bag.known_type(msgtype):
            reason = (f'its publishers use several types ({", ".join(msgtypes)})'
                      if len(msgtypes) > 1 else f'type {msgtype} is unknown here')
            self._refused[topic] = reason
            self.get_logger().error(f'not recording {topic}: {reason}')
            return
        offered = [p.qos_profile for p in publishers]
        self.bag.add_topic(topic, msgtype, [qos.to_bag(p) for p in offered])
        self._recording[topic] = self.create_subscription(
            cls, topic, lambda data, name=topic: self._on_message(name, data),
            qos.recording_profile(offered, self._depth), raw=True,
            event_callbacks=SubscriptionEventCallbacks(
                message_lost=lambda info, name=topic: self._on_lost(name, info)))

    def _on_message(self, topic: str, data: bytes) -> None:
        if self.bag is not None:
            try:
                self.bag.write(topic, self.get_clock().now().nanoseconds, data)
            except OSError as error:
                self._write_failed(error)

    def _on_lost(self, topic: str, info: QoSMessageLostInfo) -> None:
        if self.bag is None:
            return
        if topic not in self.lost:
            self.get_logger().warning(
                f'{topic}: the middleware lost {info.total_count} messages; its publishers '
                'could not send them again (give them a deeper history, or the recorder '
                'more CPU); the closing line counts all')
        self.lost[topic] = info.total_count

    def _flush(self) -> None:
        if self.bag is not None:
            try:
                self.bag.flush()
            except OSError as error:
                self._write_failed(error)

    def _write_failed(self, error: OSError) -> None:
        # a full disk, say: what was flushed stays recoverable; stop writing, say so once
        self.get_logger().error(f'cannot write bag {self.output}: {error}; recording stopped '
                                f'(`ddt recover {self.output}` keeps what was flushed)')
        self.bag = None

    def drain(self, executor) -> None:
        """
        Write what the subscriptions hold already, without waiting for more.

        Spins that do not wait, until DRAIN_IDLE in a row over DRAIN_QUIET wrote nothing
        (a spin may run a timer, or find nothing while a message is still on its way into
        the queue), or DRAIN_LIMIT: topics that go on arriving do not hold the stop long.
        """
        start = idle_since = time.monotonic()
        idle = 0
        while time.monotonic() - start < DRAIN_LIMIT:
            written = sum(self.counts.values())
            executor.spin_once(timeout_sec=0.0)
            if sum(self.counts.values()) != written:
                idle, idle_since = 0, time.monotonic()
                continue
            idle += 1
            if idle >= DRAIN_IDLE and time.monotonic() - idle_since >= DRAIN_QUIET:
                return

    def stop(self) -> None:
        """Close the bag; messages arriving afterwards are not recorded."""
        if self.bag is not None:
            written, self.bag = self.bag, None
            if self.lost:
                written.set_custom_data('lost_messages', lost_text(self.lost))
            try:
                written.close()
            except OSError as error:
                self.get_logger().error(f'cannot close bag {written.path}: {error}')
                return
            closed = (f'bag {written.path} closed: {sum(written.counts.values())} messages '
                      f'on {len(written.counts)} topics')
            if self.lost:
                self.get_logger().warning(f'{closed}; lost {lost_text(self.lost)}')
            else:
                self.get_logger().info(closed)


def record(node: Recorder, executor, stop_requested: threading.Event) -> None:
    """Spin until a stop is requested, then write what was received (the bag closes after)."""
    while node.context.ok() and not stop_requested.is_set():
        executor.spin_once(timeout_sec=WAKE_PERIOD)
    if node.context.ok():
        node.drain(executor)


def main(args=None) -> int:
    """Run the recorder node until SIGINT or SIGTERM."""
    return run('recorder', Recorder, args, loop=record, events=True)


if __name__ == '__main__':
    raise SystemExit(main())
