"""A flooding process for ``mns bench chaos``: publishes COUNT malformed messages of one
kind on one topic as fast as it can, once the topic has a subscriber, then exits.

    python -m mns_ros.bench._flood KIND TOPIC COUNT

KIND: ``retina-nan`` (Keypoints with NaN retina), ``retina-short`` (39 values),
``joints-nan`` (JointState with NaN angles), ``code-large`` (a SparseCode unit outside
its map), ``event-bad`` (a GraspEvent of no phase), ``oversized`` (Keypoints of 300 000 points, one
message)."""

from __future__ import annotations

import sys
import time

import rclpy
from geometry_msgs.msg import Point
from mns_msgs.msg import GraspEvent, Keypoints, SparseCode
from rclpy.duration import Duration
from sensor_msgs.msg import JointState

from ..body import JOINT_NAMES
from ..ros.qos import STREAM


def message(kind: str):
    if kind == "retina-nan":
        return Keypoints(actor=1, perspective=90, sequence_id=1, retina=[float("nan")] * 40)
    if kind == "retina-short":
        return Keypoints(actor=1, perspective=90, sequence_id=1, retina=[0.0] * 39)
    if kind == "joints-nan":
        return JointState(name=list(JOINT_NAMES), position=[float("nan")] * len(JOINT_NAMES))
    if kind == "code-large":
        return SparseCode(area="STSp", rows=1, cols=1, k=1, active=[5], sequence_id=1)
    if kind == "event-bad":
        return GraspEvent(phase=9, sequence_id=1)
    if kind == "oversized":
        return Keypoints(actor=1, perspective=90, points=[Point(x=0.1)] * 300_000)
    raise ValueError(f"unknown flood kind {kind!r}")


def main(argv=None) -> int:
    kind, topic, count = (argv or sys.argv[1:])[:3]
    rclpy.init()
    node = rclpy.create_node("bench_flood")
    msg = message(kind)
    pub = node.create_publisher(type(msg), topic, STREAM)
    deadline = time.monotonic() + 30
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    for _ in range(int(count)):
        pub.publish(msg)
    pub.wait_for_all_acked(Duration(seconds=20))
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
