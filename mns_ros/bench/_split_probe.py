"""The robot host's side of ``mns bench graph --split``, run in its network namespace:
keypoints go across the link to camera, stsp and bal_pf on the compute host and the
mirror code comes back (mns_ros.bench.graph.Chain); prints the latencies (ms) as one JSON
line. Usage: python -m mns_ros.bench._split_probe SAMPLES"""

from __future__ import annotations

import json
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor

from .graph import Chain, _keypoints_track


def main(argv: list[str]) -> int:
    samples = int(argv[0])
    rclpy.init()
    node = rclpy.create_node("_mns_split_probe")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        chain = Chain(node, executor, "/arm/keypoints", "/f5/mirror", events=True)
        deadline = time.monotonic() + 120
        while not chain.connected():
            if time.monotonic() > deadline:
                print("the chain across the link did not connect within 120 s", file=sys.stderr)
                return 1
            executor.spin_once(timeout_sec=0.05)
        track = _keypoints_track(30)
        chain.sequence(track, record=False)
        while len(chain.latencies) < samples:
            chain.sequence(track, record=True)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    print(json.dumps({"latencies_ms": chain.latencies}), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
