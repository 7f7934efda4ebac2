"""Test publishers for the bag tests, run as separate processes:

    python test/bag_publisher.py episodes --grasps N --steps T [--period S] [--clock]
    python test/bag_publisher.py stream [--rate HZ]

``episodes``: scripted grasps as the live graph will publish them: per grasp a GraspEvent
START, then per step one sensor_msgs/JointState (16 joints, stamped with simulation time)
and four mns_msgs/Keypoints with retina values (perspectives 0, 90, 180, 270) on
/stsp/input, then a GraspEvent END; also a best-effort std_msgs/String on /test/sensor and,
with --clock, rosgraph_msgs/Clock. It starts once every publisher has a subscriber (the
recorder; or those
of --wait-for), waits until reliable messages are acknowledged, prints 'done' and exits.
``stream``: JointState with position [i] for i = 0, 1, 2, ... until stopped.

:func:`episode_messages` is imported by the tests to know what was sent."""

from __future__ import annotations

import argparse
import sys
import time

JOINTS = tuple(f"joint_{i:02d}" for i in range(16))
PERSPECTIVES = (0, 90, 180, 270)
STEP_NS = 40_000_000  # simulation time per control step


def joint_positions(seq: int, step: int) -> list[float]:
    return [0.01 * seq + 0.05 * step + 0.02 * j for j in range(16)]


def retina(seq: int, step: int, perspective: int) -> list[float]:
    return [((seq * 7 + step * 3 + perspective // 90 + i) % 17) / 8.5 - 1.0 for i in range(40)]


def episode_messages(grasps: int, steps: int, clock: bool = False) -> list[tuple[str, object]]:
    """(topic, message) in publishing order."""
    from builtin_interfaces.msg import Time
    from mns_msgs.msg import GraspEvent, Keypoints
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Header, String

    def stamp(ns: int) -> Time:
        return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    out: list[tuple[str, object]] = []
    t = 1_000_000_000
    for k in range(grasps):
        seq = k + 1
        grasp = k % 3
        out.append(
            (
                "/mns/grasp_event",
                GraspEvent(
                    header=Header(stamp=stamp(t)),
                    phase=GraspEvent.PHASE_START,
                    grasp=grasp,
                    actor=GraspEvent.ACTOR_SELF,
                    perspective=0,
                    sequence_id=seq,
                    steps=0,
                    success=False,
                ),
            )
        )
        for s in range(steps):
            if clock:
                out.append(("/clock", Clock(clock=stamp(t))))
            out.append(
                (
                    "/joint_states",
                    JointState(
                        header=Header(stamp=stamp(t)),
                        name=list(JOINTS),
                        position=joint_positions(seq, s),
                    ),
                )
            )
            for p in PERSPECTIVES:
                out.append(
                    (
                        "/stsp/input",
                        Keypoints(
                            header=Header(stamp=stamp(t), frame_id="retina"),
                            actor=Keypoints.ACTOR_SELF,
                            perspective=p,
                            sequence_id=seq,
                            step=s,
                            retina=retina(seq, s, p),
                        ),
                    )
                )
            out.append(("/test/sensor", String(data=f"{seq}:{s}")))
            t += STEP_NS
        out.append(
            (
                "/mns/grasp_event",
                GraspEvent(
                    header=Header(stamp=stamp(t)),
                    phase=GraspEvent.PHASE_END,
                    grasp=grasp,
                    actor=GraspEvent.ACTOR_SELF,
                    perspective=0,
                    sequence_id=seq,
                    steps=steps,
                    success=(k % 2 == 0),
                ),
            )
        )
        t += STEP_NS
    return out


def main(argv: list[str]) -> int:
    import rclpy
    from rclpy.duration import Duration
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=("episodes", "stream"))
    ap.add_argument("--grasps", type=int, default=3)
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--period", type=float, default=0.01)
    ap.add_argument("--clock", action="store_true")
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument(
        "--wait-for",
        nargs="+",
        metavar="TOPIC",
        help="start when these topics have a subscriber (default: all published)",
    )
    args = ap.parse_args(argv)

    rclpy.init()
    node = rclpy.create_node("bag_test_publisher")
    reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    best_effort = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
    try:
        if args.mode == "stream":
            from sensor_msgs.msg import JointState

            pub = node.create_publisher(JointState, "/joint_states", reliable)
            i = 0
            while rclpy.ok():  # rclpy's SIGINT handler ends the context
                try:
                    pub.publish(JointState(name=["joint_00"], position=[float(i)]))
                except Exception:
                    break
                i += 1
                time.sleep(1.0 / args.rate)
            return 0
        messages = episode_messages(args.grasps, args.steps, args.clock)
        pubs = {}
        for topic, msg in messages:
            if topic not in pubs:
                qos = best_effort if topic == "/test/sensor" else reliable
                pubs[topic] = node.create_publisher(type(msg), topic, qos)
        awaited = [pubs[t] for t in (args.wait_for or pubs)]
        while any(p.get_subscription_count() == 0 for p in awaited):
            rclpy.spin_once(node, timeout_sec=0.02)
        for topic, msg in messages:
            pubs[topic].publish(msg)
            if topic in ("/test/sensor", "/mns/grasp_event"):
                time.sleep(args.period)  # one control step; events apart from steps
        for p in pubs.values():
            p.wait_for_all_acked(Duration(seconds=10))
        print("done", flush=True)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
