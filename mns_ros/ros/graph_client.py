"""Drive and watch a running graph from one node: request grasps of the robot or the
demonstrator and collect, per grasp sequence, everything the graph said about it - the
grasp events, the visual input, every map's codes, the recognitions and the acting arm's
joint states. Used by ``mns demo``, ``mns bench graph`` and the graph tests."""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .diagnostics import values_by_node
from .matching import not_rejoined, unheard, unmatched
from .motor_reports import is_not_ready, parse_abandoned

NOT_READY_RETRY_S = 0.1  # between requests a just-started motor node refused

STREAM_TOPICS = {  # topic -> key in Sequence.codes
    "f5/code": "f5",
    "stsp/code": "stsp",
    "f5/mirror": "mirror",
    "stsp/expected": "expected",
    "stsa/code": "stsa",
}


def _ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


@dataclass
class Sequence:
    """What the graph published about one grasp sequence."""

    seq: int
    start: object = None  # GraspEvent START
    end: object = None  # GraspEvent END
    result: object = None  # GraspEvent RESULT
    inputs: list = field(default_factory=list)  # /stsp/input (all perspectives)
    codes: dict = field(default_factory=lambda: {k: [] for k in STREAM_TOPICS.values()})
    recognitions: list = field(default_factory=list)

    @property
    def actor(self) -> int:
        return int(self.start.actor)

    @property
    def perspective(self) -> int:
        return int(self.start.perspective)

    def final(self, key: str):
        """The final code of a map ('f5', 'stsp', 'mirror', 'expected', 'stsa'), or None."""
        finals = [c for c in self.codes[key] if c.final]
        return finals[-1] if finals else None

    def final_recognition(self, source: str):
        finals = [r for r in self.recognitions if r.final and r.source == source]
        return finals[-1] if finals else None

    def visual(self, perspective: int | None = None) -> np.ndarray:
        """(T, 40) retina values of the sequence as sent on /stsp/input (in the
        sequence's perspective by default), in step order, steps 0..END.steps-1."""
        p = self.perspective if perspective is None else perspective
        steps = {int(m.step): m for m in self.inputs if int(m.perspective) == p}
        n = int(self.end.steps) if self.end is not None else len(steps)
        return np.array(
            [np.asarray(steps[s].retina, dtype=np.float64) for s in range(n) if s in steps]
        )


class GraphClient:
    """Subscribes to the graph's outputs and requests grasps through ``cacla_motor``.
    ``spin_once(timeout_s)`` services the node's callbacks (default: rclpy.spin_once)."""

    def __init__(
        self,
        node,
        joint_names,
        spin_once: Callable[[float], None] | None = None,
        motor_service: str = "/cacla_motor/request_grasp",
    ):
        from diagnostic_msgs.msg import DiagnosticArray
        from mns_msgs.msg import GraspEvent, Keypoints, Recognition, SparseCode
        from mns_msgs.srv import RequestGrasp
        from rcl_interfaces.msg import Log
        from sensor_msgs.msg import JointState

        from .qos import EVENTS, STREAM, watcher

        events, stream = watcher(EVENTS), watcher(STREAM)  # the graph's profiles, deeper
        import rclpy

        self.node = node
        self.subscriptions: dict[str, object] = {}
        self.joint_names = list(joint_names)
        self.spin_once = spin_once or (lambda t: rclpy.spin_once(node, timeout_sec=t))
        self.sequences: dict[int, Sequence] = {}
        self.events: list = []
        self._joints = {0: deque(maxlen=4000), 1: deque(maxlen=4000)}  # actor -> (stamp, q)
        self.first_mirror_wall: float | None = None
        self.on_message: Callable[[str, object], None] | None = None
        sub = self._subscribe
        sub(GraspEvent, "/mns/grasp_event", self._on_event, events)
        sub(Keypoints, "/stsp/input", self._on_input, stream)
        sub(Recognition, "/mns/recognition", self._on_recognition, events)
        for topic, key in STREAM_TOPICS.items():
            sub(SparseCode, "/" + topic, lambda m, k=key: self._on_code(k, m), stream)
        sub(JointState, "/joint_states", lambda m: self._on_joints(0, m), stream)
        sub(JointState, "/demonstrator/joint_states", lambda m: self._on_joints(1, m), stream)
        self.motor_client = node.create_client(RequestGrasp, motor_service)
        self._RequestGrasp = RequestGrasp
        self.abandoned: dict[int, str] = {}  # seq -> why cacla_motor gave it up
        self._rosout = node.create_subscription(Log, "/rosout", self._on_log, 100)
        self.diagnostics: dict[str, dict[str, str]] = {}  # node -> its latest values
        self._diag_sub = node.create_subscription(
            DiagnosticArray, "/diagnostics", self._on_diagnostics, 100
        )

    def _subscribe(self, msg_type, topic: str, callback, qos) -> None:
        self.subscriptions[topic] = self.node.create_subscription(msg_type, topic, callback, qos)

    def unmatched(self, topics=None) -> list[str]:
        """Topics (of ``topics``, default all) with no publisher matched to us yet."""
        return [
            t
            for t, s in self.subscriptions.items()
            if (topics is None or t in topics) and s.get_publisher_count() == 0
        ]

    def wait_connected(self, timeout: float, topics=None) -> list[str]:
        """Poll until every subscription (of ``topics``) has a publisher and the motor
        service is there; returns what is still missing."""
        self.poll(
            lambda: not self.unmatched(topics) and self.motor_client.service_is_ready(), timeout
        )
        return self.unmatched(topics) + (
            [] if self.motor_client.service_is_ready() else ["request_grasp service"]
        )

    def wait_matched(self, nodes, timeout: float, also_reading=()) -> list[str]:
        """Poll the nodes' /diagnostics until ``nodes`` are matched among themselves both
        ways and every one's outputs also to this client's subscriptions and to the
        topics of ``also_reading`` (another subscriber of ours, e.g. a recorder; see
        :func:`~mns_ros.ros.matching.unmatched`): then a grasp event or code published
        from now on reaches every one of them. Returns what is still missing."""
        mine = [*self.subscriptions, *also_reading]
        self.poll(lambda: not unmatched(self.diagnostics, nodes, mine), timeout)
        return unmatched(self.diagnostics, nodes, mine)

    def wait_heard(self, publishers: dict, nodes, timeout: float) -> list[str]:
        """Poll until each of our ``publishers`` (topic -> rclpy publisher) reaches every
        node of ``nodes`` that subscribes to its topic, both ways (and our own subscriptions
        to it; see :func:`~mns_ros.ros.matching.unheard`). Returns what is still missing."""
        local = [s.topic_name for s in self.node.subscriptions]

        def missing() -> list[str]:
            offered = {p.topic_name: p.get_subscription_count() for p in publishers.values()}
            return unheard(self.diagnostics, nodes, offered, local)

        self.poll(lambda: not missing(), timeout)
        return missing()

    def wait_rejoined(self, node: str, before: dict, timeout: float) -> list[str]:
        """Poll until ``node``, started again since the /diagnostics snapshot ``before``
        (a copy of :attr:`diagnostics`), is matched as its old process was, by it and by
        every node it talks to (see :func:`~mns_ros.ros.matching.not_rejoined`)."""
        self.poll(lambda: not not_rejoined(before, self.diagnostics, node), timeout)
        return not_rejoined(before, self.diagnostics, node)

    def _on_diagnostics(self, msg) -> None:
        self.diagnostics.update(values_by_node(msg))

    # --- collection ----------------------------------------------------------------------
    def _seq(self, seq: int) -> Sequence:
        s = self.sequences.get(int(seq))
        if s is None:
            s = self.sequences[int(seq)] = Sequence(int(seq))
        return s

    def _on_event(self, msg) -> None:
        self.events.append(msg)
        s = self._seq(msg.sequence_id)
        if msg.phase == msg.PHASE_START:
            s.start = msg
        elif msg.phase == msg.PHASE_END:
            s.end = msg
        else:
            s.result = msg
        self._notify("event", msg)

    def motor_sequence(self, s: Sequence, upto_ns: int | None = None) -> np.ndarray:
        """(T, 16) joint angles (radians) of the acting arm at the sequence's steps: the
        joint states stamped within [START, END] (or [START, upto_ns])."""
        t0 = _ns(s.start.header.stamp)
        t1 = upto_ns if upto_ns is not None else _ns(s.end.header.stamp)
        return np.array([q for t, q in self._joints[s.actor] if t0 <= t <= t1])

    def _on_joints(self, actor: int, msg) -> None:
        index = {n: i for i, n in enumerate(msg.name)}
        try:
            q = np.array([msg.position[index[n]] for n in self.joint_names])
        except (KeyError, IndexError):
            return
        self._joints[actor].append((_ns(msg.header.stamp), q))

    def _on_log(self, msg) -> None:
        """cacla_motor logs a grasp it gives up as a warning (its ABANDONED format): the
        sequence then has no events, so a waiter learns why instead of timing out."""
        if msg.name.rsplit(".", 1)[-1] == "cacla_motor":
            found = parse_abandoned(msg.msg)
            if found is not None:
                self.abandoned[found[0]] = found[1]

    def _on_input(self, msg) -> None:
        if msg.sequence_id:
            self._seq(msg.sequence_id).inputs.append(msg)

    def _on_code(self, key: str, msg) -> None:
        if msg.sequence_id:
            self._seq(msg.sequence_id).codes[key].append(msg)
        if key == "mirror" and self.first_mirror_wall is None:
            self.first_mirror_wall = time.monotonic()
        self._notify(key, msg)

    def _on_recognition(self, msg) -> None:
        if msg.sequence_id:
            self._seq(msg.sequence_id).recognitions.append(msg)
        self._notify("recognition", msg)

    def _notify(self, kind: str, msg) -> None:
        if self.on_message is not None:
            self.on_message(kind, msg)

    # --- driving -------------------------------------------------------------------------
    def poll(self, condition: Callable[[], bool], timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() >= deadline:
                return False
            self.spin_once(0.02)
        return True

    def wait_for_motor(self, timeout: float) -> bool:
        return self.poll(self.motor_client.service_is_ready, timeout)

    def request(
        self, grasp: int, actor: int, perspective: int = 0, placement=None, timeout: float = 10.0
    ) -> int:
        """Ask for one grasp; returns its sequence id. RuntimeError if refused or unanswered
        within ``timeout``. A motor node that has no joint states of the actor yet (just
        started) is asked again until then. ``placement``: (x, y, size tuple, yaw) in the
        actor's frame, or None for random."""
        deadline = time.monotonic() + timeout
        req = self._RequestGrasp.Request(
            grasp=int(grasp), actor=int(actor), perspective=int(perspective)
        )
        if placement is not None:
            x, y, size, yaw = placement
            req.position.x, req.position.y, req.yaw = float(x), float(y), float(yaw)
            req.size = [float(v) for v in size]
        while True:
            if not self.wait_for_motor(deadline - time.monotonic()):
                raise RuntimeError(
                    "no /cacla_motor/request_grasp service (is cacla_motor running?)"
                )
            future = self.motor_client.call_async(req)
            if not self.poll(future.done, deadline - time.monotonic()):
                raise RuntimeError("cacla_motor did not answer the grasp request")
            res = future.result()
            if res.accepted:
                return int(res.sequence_id)
            if not is_not_ready(res.message) or time.monotonic() + NOT_READY_RETRY_S >= deadline:
                raise RuntimeError(f"cacla_motor refused the grasp: {res.message}")
            self.poll(lambda: False, NOT_READY_RETRY_S)

    def wait_done(
        self,
        seq: int,
        timeout: float,
        need: tuple[str, ...] = ("mirror",),
        recognitions: tuple[str, ...] = (),
    ) -> Sequence | None:
        """Wait until the sequence has its RESULT, the final codes of ``need`` and the final
        recognitions of ``recognitions``; the Sequence, or None on timeout or when
        cacla_motor abandoned the grasp (``abandoned[seq]`` says why)."""

        def done() -> bool:
            s = self.sequences.get(seq)
            return (
                s is not None
                and s.result is not None
                and all(s.final(k) is not None for k in need)
                and all(s.final_recognition(r) is not None for r in recognitions)
            )

        self.poll(lambda: done() or seq in self.abandoned, timeout)
        return self.sequences[seq] if done() else None
