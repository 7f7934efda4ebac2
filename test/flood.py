"""A process that floods a topic for the field tests (not a test module):

    python test/flood.py retina-nan TOPIC COUNT [RATE_HZ]
    python test/flood.py joints-nan TOPIC COUNT [RATE_HZ]

It waits until the topic has a subscriber, publishes COUNT malformed messages (NaN
values) as fast as it can (or at RATE_HZ), waits until they are acknowledged, prints
'sent N' and exits."""

from __future__ import annotations

import sys
import time

import rclpy
from mns_msgs.msg import Keypoints
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from mns_ros.body import JOINT_NAMES


def main(argv: list[str]) -> int:
    kind, topic, count = argv[0], argv[1], int(argv[2])
    rate = float(argv[3]) if len(argv) > 3 else 0.0
    rclpy.init()
    node = rclpy.create_node("test_flood")
    if kind == "retina-nan":
        msg = Keypoints(
            actor=Keypoints.ACTOR_OTHER,
            perspective=90,
            sequence_id=1,
            retina=[float("nan")] * Keypoints.N_RETINA,
        )
        cls = Keypoints
    else:
        msg = JointState(name=list(JOINT_NAMES), position=[float("nan")] * len(JOINT_NAMES))
        cls = JointState
    pub = node.create_publisher(
        cls, topic, QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    )
    deadline = time.monotonic() + 60
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    period = 1.0 / rate if rate > 0 else 0.0
    for _ in range(count):
        pub.publish(msg)
        if period:
            time.sleep(period)
    pub.wait_for_all_acked(rclpy.duration.Duration(seconds=30))
    print(f"sent {count}", flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
