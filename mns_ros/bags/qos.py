"""QoS between the graph and a bag: the publishers' offered profiles are stored per topic
(rosbag2 ``offered_qos_profiles``), and a player offers a profile compatible with what was
recorded, as ``ros2 bag play`` adapts it: reliable only if every recorded offer was
reliable, transient-local only if every offer was; keep-last history."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)

# rmw's RMW_DURATION_INFINITE {9223372036 s, 854775807 ns}: how rosbag2 writes "infinite".
_INFINITE_NS = 2**63 - 1
PLAY_DEPTH = 100


def _qos_time(duration) -> QosTime:
    ns = int(duration.nanoseconds)
    ns = min(max(ns, 0), _INFINITE_NS)
    return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


def _enum(cls, value: int):
    try:
        return cls(int(value))
    except ValueError:
        return cls.UNKNOWN


def offered_qos(profile) -> Qos:
    """A publisher's rclpy QoSProfile (as the graph reports it) as a rosbags Qos."""
    return Qos(
        history=_enum(QosHistory, profile.history),
        depth=int(profile.depth),
        reliability=_enum(QosReliability, profile.reliability),
        durability=_enum(QosDurability, profile.durability),
        deadline=_qos_time(profile.deadline),
        lifespan=_qos_time(profile.lifespan),
        liveliness=_enum(QosLiveliness, profile.liveliness),
        liveliness_lease_duration=_qos_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def describe(offers: Sequence[Qos]) -> str:
    """'reliable/volatile' etc. for a list of offers (mixed ones named as such)."""
    if not offers:
        return "no QoS recorded"
    rel = {q.reliability.name.lower() for q in offers}
    dur = {q.durability.name.lower() for q in offers}
    return f"{'|'.join(sorted(rel))} {'|'.join(sorted(dur))}"


def playback_profile(offers: Iterable[Qos], depth: int = PLAY_DEPTH):
    """The rclpy QoSProfile a player offers for a topic recorded with ``offers``."""

    offers = list(offers)
    profile = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth)
    profile.reliability = (
        ReliabilityPolicy.BEST_EFFORT
        if offers and any(q.reliability != QosReliability.RELIABLE for q in offers)
        else ReliabilityPolicy.RELIABLE
    )
    profile.durability = (
        DurabilityPolicy.TRANSIENT_LOCAL
        if offers and all(q.durability == QosDurability.TRANSIENT_LOCAL for q in offers)
        else DurabilityPolicy.VOLATILE
    )
    return profile


def qos_to_dict(q: Qos) -> dict:
    """Plain data for JSON output."""
    return {
        "reliability": q.reliability.name.lower(),
        "durability": q.durability.name.lower(),
        "history": q.history.name.lower(),
        "depth": q.depth,
        "liveliness": q.liveliness.name.lower(),
    }
