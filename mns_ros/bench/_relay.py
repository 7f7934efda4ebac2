"""A bare rclpy relay for ``mns bench graph``: takes each message on one topic and at once
publishes a message of the size and type the graph's node would (Keypoints with 20 points
-> Keypoints with 40 retina values -> SparseCode with activations -> SparseCode), copying
the stamp, with no computation. Three of these in a row are the baseline hops.

    python -m mns_ros.bench._relay IN OUT KIND     (KIND: retina, code, mirror)
"""

from __future__ import annotations

import sys

import rclpy
from mns_msgs.msg import Keypoints, SparseCode

from ..ros.qos import STREAM
from ..ros.spin import spin_until_stopped


def main(argv=None) -> int:

    topic_in, topic_out, kind = (argv or sys.argv[1:])[:3]
    rclpy.init()
    node = rclpy.create_node(f"bench_relay_{kind}")
    in_type = Keypoints if kind in ("retina", "code") else SparseCode
    out_type = Keypoints if kind == "retina" else SparseCode
    pub = node.create_publisher(out_type, topic_out, STREAM)
    n_act = {"code": 256, "mirror": 144}.get(kind, 0)

    def relay(msg) -> None:
        if kind == "retina":
            out = Keypoints(
                actor=msg.actor,
                perspective=msg.perspective,
                sequence_id=msg.sequence_id,
                step=msg.step,
                retina=[0.0] * 40,
            )
        else:
            out = SparseCode(
                area="F5" if kind == "mirror" else "STSp",
                rows=12,
                cols=12,
                k=16,
                active=list(range(16)),
                activations=[0.0] * n_act,
                sequence_id=msg.sequence_id,
                step=msg.step,
            )
        out.header.stamp = msg.header.stamp
        pub.publish(out)

    node.create_subscription(in_type, topic_in, relay, STREAM)
    return spin_until_stopped(node)


if __name__ == "__main__":
    raise SystemExit(main())
