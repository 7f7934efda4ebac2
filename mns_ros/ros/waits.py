"""Waiting on the ROS graph and choosing QoS, for the CLI and the tests. Discovery takes
0.05-3 s here, so every wait polls with a deadline instead of sleeping a fixed time."""

from __future__ import annotations

import time
from collections.abc import Callable

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

POLL_S = 0.02


def poll_until(
    condition: Callable[[], bool], timeout: float | None, node: Node | None = None
) -> bool:
    """Poll ``condition`` until it holds or ``timeout`` seconds pass (None: forever).
    With a node, its callbacks are serviced while waiting."""
    deadline = None if timeout is None else time.monotonic() + timeout
    while True:
        if condition():
            return True
        if deadline is not None and time.monotonic() >= deadline:
            return False
        if node is not None:
            rclpy.spin_once(node, timeout_sec=POLL_S)
        else:
            time.sleep(POLL_S)


def topic_types(node: Node, topic: str) -> list[str]:
    """Types the graph knows for ``topic`` (empty if the topic is unknown)."""
    for name, types in node.get_topic_names_and_types():
        if name == topic:
            return list(types)
    return []


def subscription_qos(node: Node, topic: str, depth: int = 10) -> QoSProfile:
    """A QoS that matches every current publisher of ``topic``, as ros2cli chooses it:
    reliable only if all publishers are reliable, transient-local only if all are.
    With no publisher known, best effort (it matches reliable publishers too)."""
    infos = node.get_publishers_info_by_topic(topic)
    qos = QoSProfile(depth=depth)
    if infos and all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos):
        qos.reliability = ReliabilityPolicy.RELIABLE
    else:
        qos.reliability = ReliabilityPolicy.BEST_EFFORT
    if infos and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos):
        qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
    else:
        qos.durability = DurabilityPolicy.VOLATILE
    return qos
