"""One stream topic of a node cut into grasp sequences by the grasp events: the node's
side of :class:`~mns_ros.nodes.gate.SequenceGate` (which holds the rules, pure Python)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from mns_msgs.msg import GraspEvent

from ..ros.stamps import stamp_ns
from .errors import BadMessage
from .gate import Final, Reset, SequenceGate, Step
from .messages import check_event
from .node import MnsNode

__all__ = ["GatedStream"]


class GatedStream:
    """``handler`` gets the gate's actions: ``on_reset(seq, event)``, ``on_step(seq, step,
    stamp_ns, payload)`` and ``on_final(final)`` (``final.info`` is the START event).
    ``want(event)`` chooses the sequences this stream takes part in (F5: the robot's own);
    ``accepts(event, payload)`` which inputs of the stream belong to such a sequence (STSp:
    the sequence's actor and perspective). Bad events are dropped and counted by the node.
    Stamps that go back in time (the simulator was reset, a bag is played again) start a
    new timeline. An END whose inputs do not all come is settled after ``end_timeout`` s."""

    def __init__(
        self,
        node: MnsNode,
        handler,
        end_timeout: float,
        want: Callable[[GraspEvent], bool] = lambda ev: True,
        accepts: Callable[[GraspEvent, Any], bool] = lambda ev, payload: True,
        buffer: int = 512,
    ):
        self.node = node
        self.handler = handler
        self.want = want
        self.end_timeout = end_timeout
        self.gate = SequenceGate(buffer=buffer, accepts=accepts)
        self._last_start_ns = -1
        self._waiting_since: float | None = None
        node.create_timer(min(0.1, end_timeout / 2), self._expire)

    def event(self, msg: GraspEvent) -> None:
        if self.node.parse(check_event, msg) is None:
            return
        if msg.phase not in (GraspEvent.PHASE_START, GraspEvent.PHASE_END) or not self.want(msg):
            return
        t = stamp_ns(msg.header.stamp)
        try:
            if msg.phase == GraspEvent.PHASE_START:
                if t < self._last_start_ns:
                    self._new_timeline("a START stamped before the previous one")
                self._last_start_ns = t
                actions = self.gate.on_start(int(msg.sequence_id), t, msg)
            else:
                actions = self.gate.on_end(int(msg.sequence_id), t, int(msg.steps))
        except BadMessage as exc:
            self.node.drop(exc.cause, str(exc))
            return
        self._dispatch(actions)

    def input(self, t: int, payload: Any) -> None:
        last = self.gate.last_input_ns
        if t < last:
            self._new_timeline(f"an input stamped {t / 1e9:.3f} s after one at {last / 1e9:.3f} s")
        self._dispatch(self.gate.on_input(t, payload))

    def _new_timeline(self, why: str) -> None:
        pending = self.gate.pending
        self.gate.clear()
        self._last_start_ns = -1
        self._waiting_since = None
        self.node.count("time_resets")
        self.node.get_logger().info(
            f"time went back ({why}): a new timeline; {pending} open sequence(s) dropped"
        )

    def _dispatch(self, actions: list) -> None:
        for a in actions:
            if isinstance(a, Reset):
                self.handler.on_reset(a.seq, a.info)
            elif isinstance(a, Step):
                self.handler.on_step(a.seq, a.step, a.stamp_ns, a.payload)
            elif isinstance(a, Final):
                self.node.count("sequences")
                if not a.complete:
                    self.node.count("sequences_incomplete")
                    expected = a.expected if a.expected is not None else "?"
                    self.node.get_logger().warning(
                        f"sequence {a.seq}: {a.steps} of {expected} step input(s) arrived; "
                        f"its final code is made from those"
                    )
                if a.retracted:
                    self.node.count("steps_retracted", a.retracted)
                self.handler.on_final(a)
        waiting = self.gate.waiting_since_end
        self._waiting_since = (self._waiting_since or time.monotonic()) if waiting else None

    def _expire(self) -> None:
        since = self._waiting_since
        if since is not None and time.monotonic() - since >= self.end_timeout:
            self._waiting_since = None
            self._dispatch(self.gate.expire())
