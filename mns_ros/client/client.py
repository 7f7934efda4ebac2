"""The public client over a running graph (in the spirit of nav2's BasicNavigator): wait
until the graph is up and matched, ask the robot or the demonstrator for a grasp, get a
:class:`GraspResult` with the codes, the mirror code, the recognitions, the steps and the
timings - or a status saying why not - and watch every message live.

    with MnsClient() as mns:
        mns.wait_ready()
        r = mns.grasp("side", actor="demonstrator", perspective=90)
        if r.ok:
            print(r.recognized["mirror"], r.mirror)
        else:
            print(r.status.value, r.reason)

One failure contract: :meth:`MnsClient.grasp` never raises for what the graph does (its
result's ``status`` and ``reason`` say it); the waits raise :class:`ClientError` naming
what is missing.
"""

from __future__ import annotations

import enum
import os
import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from mns_msgs.msg import GraspEvent, Keypoints, Recognition, SparseCode
from mns_msgs.srv import RequestGrasp
from rcl_interfaces.msg import Log
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState

from ..body import ACTORS, GRASPS, JOINT_NAMES, PERSPECTIVES, grasp_index
from ..graph import ACTOR_TOPICS, GRAPH
from ..ros.diagnostics import values_by_node
from ..ros.gaps import SequenceGaps
from ..ros.matching import not_rejoined, unheard, unmatched
from ..ros.motor_reports import is_not_ready, parse_abandoned
from ..ros.qos import EVENTS, STREAM, watcher
from ..ros.stamps import stamp_ns
from .records import CODE_TOPICS, Sequence

__all__ = ["ClientError", "GraspResult", "GraspStatus", "MnsClient", "actor_of"]

NOT_READY_RETRY_S = 0.1  # between requests a just-started motor node refused
POLL_S = 0.02
MAX_SEQUENCE_JOINTS = 20_000  # joint states kept with one sequence (a grasp has ~40-400)
ACTOR_NAMES = {"self": 0, "robot": 0, "other": 1, "demonstrator": 1}


class ClientError(RuntimeError):
    """The graph is not there or not ready (the message names what is missing)."""


class GraspStatus(enum.Enum):
    COMPLETE = "complete"  # the grasp ran and every final code and recognition asked for came
    REFUSED = "refused"  # cacla_motor refused the request (busy, bad request, ...)
    ABANDONED = "abandoned"  # cacla_motor gave the grasp up (the simulator did not answer, ...)
    TIMED_OUT = "timed_out"  # not everything came within the timeout
    INCOMPLETE = "incomplete"  # every final came, but some say inputs of them were lost


@dataclass
class GraspResult:
    """One grasp as the graph saw it. ``codes`` are the final codes by map ('f5', 'stsp',
    'mirror', 'expected', 'stsa'; active units), ``recognized`` the final grasp type by
    source ('mirror', 'stsa'), ``timings`` seconds from the request to START, END,
    RESULT and the last final; ``sequence`` holds every message collected."""

    status: GraspStatus
    reason: str
    grasp: str
    actor: str
    perspective: int
    seq: int | None = None
    steps: int | None = None
    held: bool | None = None
    codes: dict[str, tuple[int, ...]] = field(default_factory=dict)
    recognized: dict[str, str] = field(default_factory=dict)
    scores: dict[str, tuple[float, ...]] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    missing: dict[str, int] = field(default_factory=dict)  # final -> its missing_steps (> 0)
    sequence: Sequence | None = None

    @property
    def ok(self) -> bool:
        return self.status is GraspStatus.COMPLETE

    @property
    def mirror(self) -> tuple[int, ...] | None:
        """The final mirror code: the F5 code evoked by sight (BAL backward)."""
        return self.codes.get("mirror")


def actor_of(name: str | int) -> int:
    """0 for 'robot' / 'self', 1 for 'demonstrator' / 'other' (or the index itself)."""
    if isinstance(name, (int, np.integer)) and int(name) in (0, 1):
        return int(name)
    try:
        return ACTOR_NAMES[name]
    except (KeyError, TypeError):
        raise ValueError(f"actor {name!r}: expected robot (self) or demonstrator (other)") from None


class MnsClient:
    """A client of the graph in ``namespace``. Without ``node`` it makes an rclpy context
    and a hidden node of its own (``close()`` or ``with`` frees them); with ``node`` it
    adds its subscriptions to it and services it with ``spin`` (a function of a timeout
    in seconds; default ``rclpy.spin_once(node, ...)``)."""

    def __init__(
        self,
        namespace: str = "",
        node=None,
        spin: Callable[[float], None] | None = None,
        joint_names: Iterable[str] = JOINT_NAMES,
    ):
        self.namespace = namespace.strip("/")
        self._own = node is None
        if self._own:
            self._context = rclpy.Context()
            rclpy.init(context=self._context)
            node = rclpy.create_node(f"_mns_client_{os.getpid()}", context=self._context)
            self._executor = SingleThreadedExecutor(context=self._context)
            self._executor.add_node(node)
            spin = spin or (lambda t: self._executor.spin_once(timeout_sec=t))
        self.node = node
        self._spin = spin or (lambda t: rclpy.spin_once(node, timeout_sec=t))
        self.joint_names = list(joint_names)
        self.sequences: dict[int, Sequence] = {}
        self.events: list = []
        self.abandoned: dict[int, str] = {}  # seq -> why cacla_motor gave it up
        self.diagnostics: dict[str, dict[str, str]] = {}  # node -> its latest values
        self.first_mirror_wall: float | None = None
        self.on_message: Callable[[str, object], None] | None = None
        self._joints = {0: deque(maxlen=4000), 1: deque(maxlen=4000)}  # actor -> (stamp, q)
        self._open: dict[int, Sequence] = {}  # actor -> its sequence collecting joints
        self.subscriptions: dict[str, object] = {}
        self.gaps = SequenceGaps()  # gaps.lost: topic -> messages that never reached us
        events, stream = watcher(EVENTS), watcher(STREAM)  # the graph's profiles, deeper
        self._subscribe(GraspEvent, "mns/grasp_event", self._on_event, events)
        self._subscribe(Keypoints, "stsp/input", self._on_input, stream)
        self._subscribe(Recognition, "mns/recognition", self._on_recognition, events)
        for topic, key in CODE_TOPICS.items():
            self._subscribe(SparseCode, topic, lambda m, k=key: self._on_code(k, m), stream)
        for a in ACTORS:
            index = ACTORS.index(a)
            self._subscribe(
                JointState,
                ACTOR_TOPICS[a]["joints"],
                lambda m, i=index: self._on_joints(i, m),
                stream,
            )
        self.motor_client = node.create_client(
            RequestGrasp, self.topic("cacla_motor/request_grasp")
        )
        self._logger = f"{self.namespace.replace('/', '.')}.cacla_motor".lstrip(".")
        node.create_subscription(Log, "/rosout", self._on_log, 100)
        node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 100)

    # --- life ----------------------------------------------------------------------------
    def close(self) -> None:
        if self._own:
            self._executor.shutdown()
            self.node.destroy_node()
            rclpy.try_shutdown(context=self._context)
            self._own = False

    def __enter__(self) -> MnsClient:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def topic(self, name: str) -> str:
        """The absolute name of a graph topic (or service) in the client's namespace."""
        if name.startswith("/"):
            return name
        return f"/{self.namespace}/{name}" if self.namespace else f"/{name}"

    def node_names(self, names: Iterable[str] | None = None) -> list[str]:
        """The graph's node names as /diagnostics names them (``robot1/f5``)."""
        names = [s.name for s in GRAPH] if names is None else list(names)
        return [f"{self.namespace}/{n}" if self.namespace else n for n in names]

    def value(self, key: str, names: Iterable[str]) -> dict[str, str | None]:
        """One value of each node's latest /diagnostics (``learn/grasps``): node (as
        named in ``names``) -> the value, None while the node has not said it."""
        names = list(names)
        return {
            n: self.diagnostics.get(full, {}).get(key)
            for n, full in zip(names, self.node_names(names), strict=True)
        }

    def lost(self, names: Iterable[str] | None = None) -> dict[str, int]:
        """Messages the nodes (per their /diagnostics) and this client counted lost on the
        way from their publishers: ``NODE/TOPIC`` (``client/TOPIC``) -> count, nonzero only."""
        out = {
            f"{n}{k[4:]}": int(v)
            for n in self.node_names(names)
            for k, v in self.diagnostics.get(n, {}).items()
            if k.startswith("lost/") and int(v)
        }
        out.update({f"client{t}": n for t, n in self.gaps.lost.items() if n})
        return out

    # --- waiting -------------------------------------------------------------------------
    def spin(self, seconds: float) -> None:
        """Service callbacks for ``seconds``."""
        self.poll(lambda: False, seconds)

    def poll(self, condition: Callable[[], bool], timeout: float) -> bool:
        """Service callbacks until ``condition()`` holds (True) or ``timeout`` s pass."""
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() >= deadline:
                return False
            self._spin(POLL_S)
        return True

    def wait_ready(
        self,
        timeout: float = 60.0,
        nodes: Iterable[str] | None = None,
        also_reading: Iterable[str] = (),
    ) -> None:
        """Wait until the graph's nodes (``nodes``: names, default all) are up and matched
        among themselves and to this client both ways, so that no START or code published
        from now on is missed, and the motor service (if cacla_motor is among them) is
        there. ``also_reading``: topics another subscriber of ours reads too (a recorder).
        ClientError naming what is missing after ``timeout``."""
        names = [s.name for s in GRAPH] if nodes is None else list(nodes)
        published = [t for s in GRAPH if s.name in names for t in s.outputs]
        deadline = time.monotonic() + timeout
        self.poll(lambda: not self.unmatched(published), timeout)  # our side of each match
        missing = self.unmatched(published)
        missing = [f"{t}: no publisher matched to the client" for t in missing]
        missing += self.wait_matched(names, max(0.0, deadline - time.monotonic()), also_reading)
        if missing:
            raise ClientError(
                f"the graph is not matched after {timeout:g} s: {', '.join(missing[:6])}"
            )
        if "cacla_motor" in names and not self.poll(self.motor_client.service_is_ready, timeout):
            raise ClientError(f"no {self.motor_client.srv_name} service after {timeout:g} s")

    def wait_matched(
        self, nodes: Iterable[str], timeout: float, also_reading: Iterable[str] = ()
    ) -> list[str]:
        """Poll the nodes' /diagnostics until ``nodes`` are matched among themselves both
        ways and every one's outputs also to this client's subscriptions and to the topics
        of ``also_reading``; returns what is still missing (mns_ros.ros.matching)."""
        names = self.node_names(nodes)
        mine = [*self.subscriptions, *(self.topic(t) for t in also_reading)]
        self.poll(lambda: not unmatched(self.diagnostics, names, mine), timeout)
        return unmatched(self.diagnostics, names, mine)

    def wait_heard(self, publishers: dict, nodes: Iterable[str], timeout: float) -> list[str]:
        """Poll until each of our ``publishers`` (topic -> rclpy publisher, on this client's
        node) reaches every node of ``nodes`` that subscribes to its topic, both ways;
        returns what is still missing."""
        names = self.node_names(nodes)
        local = [s.topic_name for s in self.node.subscriptions]

        def missing() -> list[str]:
            offered = {p.topic_name: p.get_subscription_count() for p in publishers.values()}
            return unheard(self.diagnostics, names, offered, local)

        self.poll(lambda: not missing(), timeout)
        return missing()

    def wait_rejoined(self, node: str, before: dict, timeout: float) -> list[str]:
        """Poll until ``node``, started again since the /diagnostics snapshot ``before``
        (a copy of :attr:`diagnostics`), is matched as its old process was, by it and by
        every node it talks to; returns what is still missing."""
        name = self.node_names([node])[0]
        self.poll(lambda: not not_rejoined(before, self.diagnostics, name), timeout)
        return not_rejoined(before, self.diagnostics, name)

    def unmatched(self, topics: Iterable[str] | None = None) -> list[str]:
        """Our subscriptions (of ``topics``, default all) with no publisher matched yet."""
        want = None if topics is None else {self.topic(t) for t in topics}
        return [
            t
            for t, s in self.subscriptions.items()
            if (want is None or t in want) and s.get_publisher_count() == 0
        ]

    # --- grasps --------------------------------------------------------------------------
    def request(
        self,
        grasp: str | int,
        actor: str | int = "robot",
        perspective: int = 0,
        placement=None,
        timeout: float = 10.0,
        start=None,
    ) -> int:
        """Ask for one grasp without waiting for it; its sequence id. ``placement``: (x, y,
        size tuple, yaw) in the actor's frame, or None for a random one; ``start``: the 16
        joint angles the arm starts from, or None for home. ClientError if
        cacla_motor refuses or does not answer within ``timeout`` (a motor node that has
        no joint states of the actor yet - just started - is asked again until then)."""
        g = grasp if isinstance(grasp, (int, np.integer)) else grasp_index(grasp)
        a = actor_of(actor)
        req = RequestGrasp.Request(grasp=int(g), actor=a, perspective=int(perspective))
        if placement is not None:
            x, y, size, yaw = placement
            req.position.x, req.position.y, req.yaw = float(x), float(y), float(yaw)
            req.size = [float(v) for v in size]
        if start is not None:
            req.start = [float(v) for v in start]
        deadline = time.monotonic() + timeout
        while True:
            if not self.poll(self.motor_client.service_is_ready, deadline - time.monotonic()):
                raise ClientError(
                    f"no {self.motor_client.srv_name} service (is cacla_motor running?)"
                )
            future = self.motor_client.call_async(req)
            if not self.poll(future.done, deadline - time.monotonic()):
                raise ClientError("cacla_motor did not answer the grasp request")
            res = future.result()
            if res.accepted:
                return int(res.sequence_id)
            if not is_not_ready(res.message) or time.monotonic() + NOT_READY_RETRY_S >= deadline:
                raise _Refused(f"cacla_motor refused the grasp: {res.message}")
            self.spin(NOT_READY_RETRY_S)

    def grasp(
        self,
        grasp: str | int,
        actor: str | int = "robot",
        perspective: int = 0,
        placement=None,
        timeout: float = 120.0,
        need: Iterable[str] | None = None,
        recognitions: Iterable[str] = ("mirror", "stsa"),
        start=None,
    ) -> GraspResult:
        """Perform one grasp and wait for everything the graph says about it: the RESULT,
        the final codes of ``need`` (default: STSp, mirror, STSa, and F5 for the robot's
        own grasps) and the final recognitions of ``recognitions``."""
        a = actor_of(actor)
        name = GRASPS[grasp] if isinstance(grasp, (int, np.integer)) else grasp
        if a == 0 and perspective != 0:
            raise ValueError("the robot sees its own grasps from 0 deg (perspective must be 0)")
        if not 0 <= perspective < 360:
            raise ValueError(
                f"perspective {perspective}: expected 0..359 deg (the trained "
                f"ones: {', '.join(map(str, PERSPECTIVES))})"
            )
        base = dict(grasp=name, actor=ACTORS[a], perspective=int(perspective))
        t0 = time.monotonic()
        try:
            seq = self.request(
                name, a, perspective, placement, timeout=min(30.0, timeout), start=start
            )
        except _Refused as exc:
            return GraspResult(GraspStatus.REFUSED, str(exc), **base)
        except ClientError as exc:
            return GraspResult(GraspStatus.TIMED_OUT, str(exc), **base)
        if need is None:
            need = ("stsp", "mirror", "stsa") + (("f5",) if a == 0 else ())
        return self.result(seq, timeout - (time.monotonic() - t0), need, recognitions, t0, base)

    def result(
        self,
        seq: int,
        timeout: float,
        need: Iterable[str] = ("mirror",),
        recognitions: Iterable[str] = (),
        since: float | None = None,
        base: dict | None = None,
    ) -> GraspResult:
        """Wait for sequence ``seq`` (see :meth:`grasp`) and describe it."""
        need, recognitions = tuple(need), tuple(recognitions)

        def done() -> bool:
            s = self.sequences.get(seq)
            return (
                s is not None
                and s.result is not None
                and all(s.final(k) is not None for k in need)
                and all(s.final_recognition(r) is not None for r in recognitions)
            )

        self.poll(lambda: done() or seq in self.abandoned, max(0.0, timeout))
        s = self.sequences.get(seq)
        if base is None:
            base = dict(grasp="?", actor="?", perspective=0)
            if s is not None and s.start is not None:
                base = dict(
                    grasp=GRASPS[s.start.grasp], actor=ACTORS[s.actor], perspective=s.perspective
                )
        out = GraspResult(GraspStatus.COMPLETE, "", seq=seq, sequence=s, **base)
        if s is not None:
            _describe(out, s, since)
        if done():
            if out.missing:
                out.status = GraspStatus.INCOMPLETE
                lost = ", ".join(f"{k} {n}" for k, n in out.missing.items())
                out.reason = f"finals made from fewer inputs than the grasp had (missing: {lost})"
            return out
        if seq in self.abandoned:
            out.status, out.reason = GraspStatus.ABANDONED, self.abandoned[seq]
            return out
        out.status = GraspStatus.TIMED_OUT
        if s is None or s.result is None:
            out.reason = f"no RESULT event within {timeout:g} s"
        else:
            lacking = [k for k in need if s.final(k) is None]
            lacking += [
                f"recognition from {r}" for r in recognitions if s.final_recognition(r) is None
            ]
            out.reason = f"no final {', '.join(lacking)} within {timeout:g} s"
        return out

    def motor_sequence(self, s: Sequence, upto_ns: int | None = None) -> np.ndarray:
        """(T, 16) joint angles (radians) of the acting arm at the sequence's steps: the
        joint states stamped within [START, END] (or [START, upto_ns])."""
        t0 = stamp_ns(s.start.header.stamp)
        t1 = upto_ns if upto_ns is not None else stamp_ns(s.end.header.stamp)
        return np.array([q for t, q in s.joints if t0 <= t <= t1])

    # --- collection ----------------------------------------------------------------------
    def _subscribe(self, msg_type, topic: str, callback, qos) -> None:
        name = self.topic(topic)

        def counted(msg, info) -> None:  # messages lost on the way here are counted
            self.gaps.see(name, info.get("publisher_gid"), info.get("publication_sequence_number"))
            callback(msg)

        self.subscriptions[name] = self.node.create_subscription(msg_type, name, counted, qos)

    def _seq(self, seq: int) -> Sequence:
        s = self.sequences.get(int(seq))
        if s is None:
            s = self.sequences[int(seq)] = Sequence(int(seq))
        return s

    def _on_event(self, msg) -> None:
        self.events.append(msg)
        s = self._seq(msg.sequence_id)
        if msg.phase == msg.PHASE_ABANDONED:
            self.abandoned[int(msg.sequence_id)] = msg.reason or "abandoned"
        else:
            phase = {msg.PHASE_START: "start", msg.PHASE_END: "end"}.get(msg.phase, "result")
            setattr(s, phase, msg)
            s.wall[phase] = time.monotonic()
            if phase == "start":  # the actor's joints are kept with the sequence from here
                t0 = stamp_ns(msg.header.stamp)
                s.joints = [(t, q) for t, q in self._joints[s.actor] if t >= t0]
                self._open[s.actor] = s
        self._notify("event", msg)

    def _on_joints(self, actor: int, msg) -> None:
        index = {n: i for i, n in enumerate(msg.name)}
        try:
            q = np.array([msg.position[index[n]] for n in self.joint_names])
        except (KeyError, IndexError):
            return
        t = stamp_ns(msg.header.stamp)
        self._joints[actor].append((t, q))
        s = self._open.get(actor)  # an idle free-running simulator soon overwrites the ring
        if s is not None:
            if s.end is not None and t > stamp_ns(s.end.header.stamp):
                del self._open[actor]
            elif len(s.joints) < MAX_SEQUENCE_JOINTS:
                s.joints.append((t, q))

    def _on_log(self, msg) -> None:
        """cacla_motor logs a grasp it gives up as a warning (its ABANDONED form): the
        sequence then has no events, so a waiter learns why instead of timing out."""
        if msg.name == self._logger:
            found = parse_abandoned(msg.msg)
            if found is not None:
                self.abandoned[found[0]] = found[1]

    def _on_diagnostics(self, msg) -> None:
        self.diagnostics.update(values_by_node(msg))

    def _on_input(self, msg) -> None:
        if msg.sequence_id:
            self._seq(msg.sequence_id).inputs.append(msg)

    def _on_code(self, key: str, msg) -> None:
        if msg.sequence_id:
            s = self._seq(msg.sequence_id)
            s.codes[key].append(msg)
            if msg.final:
                s.wall[f"final_{key}"] = time.monotonic()
        if key == "mirror" and self.first_mirror_wall is None:
            self.first_mirror_wall = time.monotonic()
        self._notify(key, msg)

    def _on_recognition(self, msg) -> None:
        if msg.sequence_id:
            s = self._seq(msg.sequence_id)
            s.recognitions.append(msg)
            if msg.final:
                s.wall[f"final_recognition_{msg.source}"] = time.monotonic()
        self._notify("recognition", msg)

    def _notify(self, kind: str, msg) -> None:
        if self.on_message is not None:
            self.on_message(kind, msg)


class _Refused(ClientError):
    """cacla_motor refused the request (its message)."""


def _describe(out: GraspResult, s: Sequence, since: float | None) -> None:
    if s.end is not None:
        out.steps = int(s.end.steps)
    if s.result is not None:
        out.held = bool(s.result.success)
    for key in CODE_TOPICS.values():
        f = s.final(key)
        if f is not None:
            out.codes[key] = tuple(int(u) for u in f.active)
            if f.missing_steps:
                out.missing[key] = int(f.missing_steps)
    for source in ("mirror", "stsa"):
        r = s.final_recognition(source)
        if r is not None:
            out.recognized[source] = GRASPS[r.grasp]
            out.scores[source] = tuple(float(v) for v in r.scores)
            if r.missing_steps:
                out.missing[f"recognition_{source}"] = int(r.missing_steps)
    if since is not None:
        for stage in ("start", "end", "result"):
            if stage in s.wall:
                out.timings[stage] = s.wall[stage] - since
        finals = [v for k, v in s.wall.items() if k.startswith("final_")]
        if finals:
            out.timings["finals"] = max(finals) - since
