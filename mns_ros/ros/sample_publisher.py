"""A process that publishes :func:`sample_message` of one type on one topic until it is
stopped: ``python -m mns_ros.ros.sample_publisher TYPE TOPIC [RATE_HZ]``. Used by
``mns check`` and the tests as the 'other process' of a cross-process round trip."""

from __future__ import annotations

import sys

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy

from .introspect import import_type
from .samples import sample_message
from .spin import spin_until_stopped


def main(argv: list[str]) -> int:

    type_name, topic = argv[0], argv[1]
    rate = float(argv[2]) if len(argv) > 2 else 20.0
    rclpy.init()
    node = rclpy.create_node("mns_sample_publisher")
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(import_type(type_name), topic, qos)
    msg = sample_message(type_name)
    node.create_timer(1.0 / rate, lambda: pub.publish(msg))
    return spin_until_stopped(node)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
