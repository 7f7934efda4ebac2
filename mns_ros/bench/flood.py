"""A flooding process, for ``mns bench chaos`` and the field tests: publishes COUNT
malformed messages of one kind on one topic, then waits until they are acknowledged.

    python -m mns_ros.bench.flood KIND TOPIC COUNT [--reader NODE]

It starts once the topic has a subscriber or, with ``--reader``, once NODE's subscription
and every other one discovered by then are matched: a message sent before a reader is
matched never reaches it, and nobody could account for it. It sends as fast as it can.

KIND: ``retina-nan`` (Keypoints with NaN retina), ``retina-short`` (39 values),
``joints-nan`` (JointState with NaN angles), ``code-large`` (a SparseCode unit outside
its map), ``event-bad`` (a GraspEvent of no phase), ``oversized`` (Keypoints of 300 000
points, one message)."""

from __future__ import annotations

import argparse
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
    p = argparse.ArgumentParser(prog="python -m mns_ros.bench.flood")
    p.add_argument("kind")
    p.add_argument("topic")
    p.add_argument("count", type=int)
    p.add_argument("--reader", help="wait until this node's subscription is matched")
    a = p.parse_args(argv)
    rclpy.init()
    node = rclpy.create_node("bench_flood")
    msg = message(a.kind)
    pub = node.create_publisher(type(msg), a.topic, STREAM)

    def matched() -> bool:
        if a.reader is None:
            return pub.get_subscription_count() > 0
        readers = node.get_subscriptions_info_by_topic(a.topic)
        return any(r.node_name == a.reader for r in readers) and (
            pub.get_subscription_count() >= len(readers)
        )

    deadline = time.monotonic() + 60
    while not matched():
        if time.monotonic() > deadline:
            print(f"no subscriber matched on {a.topic}", file=sys.stderr, flush=True)
            return 1
        rclpy.spin_once(node, timeout_sec=0.05)
    for _ in range(a.count):
        pub.publish(msg)
    pub.wait_for_all_acked(Duration(seconds=30))
    print(f"sent {a.count}", flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
