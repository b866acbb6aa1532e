"""
QoS between the ROS graph and a bag, the way rosbag2 handles it.

- Recording: each topic's publishers' offered profiles go into the bag as they are, and the
  recorder subscribes with a profile every one of them can serve: reliable only if all
  publishers are reliable, transient local only if all are (then a latched message
  published before the recorder started is still received).
- Playing back: the publisher offers what the recorded publishers offered, so a latched
  topic is latched again.
"""

from typing import Sequence

from rclpy.duration import Duration
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                QosReliability, QosTime)

from ..boundary.conversions import NANOSECONDS

# the reference Path: sent once, kept for subscribers that come later
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def sensor_input(reliability: str, depth: int = 10) -> QoSProfile:
    """
    Return the profile of a subscription to a base's odometry or a localization pose.

    ``best_effort`` is matched by reliable and best-effort publishers alike (many drivers
    publish odometry with the sensor-data profile, which a reliable subscription never
    hears); ``reliable`` only by reliable ones, and lost samples are sent again.
    """
    return _common(reliability == 'reliable', False, depth)


def _bag_time(duration: Duration) -> QosTime:
    sec, nsec = divmod(int(duration.nanoseconds), NANOSECONDS)
    return QosTime(sec, nsec)


def to_bag(profile: QoSProfile) -> Qos:
    """Return an offered rclpy QoS profile as the bag's record of it (same enum values)."""
    return Qos(
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=_bag_time(profile.deadline),
        lifespan=_bag_time(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=_bag_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def _common(reliable: bool, latched: bool, depth: int) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                    else DurabilityPolicy.VOLATILE),
        liveliness=LivelinessPolicy.AUTOMATIC)


def recording_profile(offered: Sequence[QoSProfile], depth: int) -> QoSProfile:
    """
    Return the subscription profile that matches every offered profile.

    :param offered: the profiles of the topic's publishers (at least one)
    :param depth: the subscription's queue [messages]
    """
    reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in offered)
    latched = all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    return _common(reliable, latched, depth)


def playback_profile(offered: Sequence[Qos], depth: int) -> QoSProfile:
    """
    Return the publisher profile that plays a topic back as it was offered.

    :param offered: the recorded offered profiles (may be empty: reliable, volatile)
    :param depth: the publisher's queue [messages]
    """
    reliable = all(q.reliability != QosReliability.BEST_EFFORT for q in offered)
    latched = bool(offered) and all(q.durability == QosDurability.TRANSIENT_LOCAL
                                    for q in offered)
    return _common(reliable, latched, depth)
