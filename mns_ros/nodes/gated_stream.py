"""One stream topic of a node cut into grasp sequences by the grasp events: the node's
side of :class:`~mns_ros.nodes.gate.SequenceGate` (which holds the rules, pure Python),
and the rules for stamps (docs/GRAPH.md, "Stamps and sequences"):

- Simulation time comes from ``clock``. Once a clock has been heard, a message stamped
  more than ``future_tolerance`` s after it is dropped (``future_stamp``), an input
  stamped before the stream's previous one is dropped (``stale_stamp``), and so is a
  START stamped before the previous START: one stale or future stamp closes, clears or
  corrupts nothing. Only the clock going back (the simulator's ~/reset, a bag played
  again with ``--clock``) starts a new timeline: every pending sequence is abandoned.
- Without a clock (a bag played without one), a stamp going back is the only sign of a
  new timeline, so it starts one.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from mns_msgs.msg import GraspEvent

from ..ros.stamps import stamp_ns
from .errors import BadMessage
from .gate import Abandoned, Final, Reset, SequenceGate, Step
from .messages import check_event
from .node import MnsNode

__all__ = ["GatedStream"]

CLOCK_BACK_NS = 500_000_000  # the clock going back by more than this is a reset
EXPIRE_PERIOD_S = 0.1


class GatedStream:
    """``handler`` gets the gate's actions: ``on_reset(seq, event)``, ``on_step(seq, step,
    stamp_ns, payload)``, ``on_final(final)`` (``final.info`` is the START event) and
    ``on_abandon(abandoned)``. ``want(event)`` chooses the sequences this stream takes part
    in (F5: the robot's own); ``accepts(event, payload)`` which inputs of the stream belong
    to such a sequence (STSp: the sequence's actor and perspective). Bad events and inputs
    are dropped and counted by the node. The node's parameters ``end_timeout``,
    ``sequence_timeout``, ``max_steps`` and ``future_tolerance`` set the gate's limits."""

    def __init__(
        self,
        node: MnsNode,
        handler,
        want: Callable[[GraspEvent], bool] = lambda ev: True,
        accepts: Callable[[GraspEvent, Any], bool] = lambda ev, payload: True,
        buffer: int = 512,
    ):
        p = node.p
        self.node = node
        self.handler = handler
        self.want = want
        self.future_ns = int(p.future_tolerance * 1e9)
        self.gate = SequenceGate(
            buffer=buffer,
            accepts=accepts,
            max_steps=p.max_steps,
            idle_timeout=p.sequence_timeout,
            end_timeout=p.end_timeout,
        )
        self.clock_ns: int | None = None  # the latest simulation time heard on `clock`
        if not node.streams:  # one subscription each, for all of the node's streams
            node.subscription(
                "clock", lambda m: [s._on_clock(m) for s in node.streams], optional=True
            )
            node.subscription("mns/grasp_event", lambda m: _fan_out(node, m))
            node.create_timer(
                EXPIRE_PERIOD_S, lambda: [s._dispatch(s.gate.expire()) for s in node.streams]
            )
        node.streams.append(self)

    # --- time ----------------------------------------------------------------------------
    def _on_clock(self, msg) -> None:
        t = stamp_ns(msg.clock)
        if self.clock_ns is not None and t < self.clock_ns - CLOCK_BACK_NS:
            self._new_timeline(f"the clock went back to {t / 1e9:.3f} s", keep_from=None)
            self.clock_ns = t
        elif self.clock_ns is None or t > self.clock_ns:
            self.clock_ns = t

    def _future(self, t: int, what: str) -> bool:
        if self.clock_ns is None or t <= self.clock_ns + self.future_ns:
            return False
        self.node.drop(
            "future_stamp",
            f"{what} stamped {t / 1e9:.3f} s, the clock is at {self.clock_ns / 1e9:.3f} s",
        )
        return True

    def _new_timeline(self, why: str, keep_from: int | None) -> None:
        pending = self.gate.pending
        self.node.count("time_resets")
        self.node.get_logger().info(
            f"time went back ({why}): a new timeline; {pending} open sequence(s) abandoned"
        )
        self._dispatch(self.gate.reset_timeline(why, keep_from))

    # --- events and inputs ---------------------------------------------------------------
    def event(self, msg: GraspEvent) -> None:
        """A checked GraspEvent (see _fan_out)."""
        if not self.want(msg):
            return
        seq, t = int(msg.sequence_id), stamp_ns(msg.header.stamp)
        if msg.phase == GraspEvent.PHASE_ABANDONED:
            self._dispatch(self.gate.on_abandon(seq, msg.reason or "abandoned by the motor node"))
            return
        if msg.phase not in (GraspEvent.PHASE_START, GraspEvent.PHASE_END):
            return
        if self._future(t, f"GraspEvent of sequence {seq}"):
            return
        try:
            if msg.phase == GraspEvent.PHASE_START:
                actions = self._start(seq, t, msg)
            else:
                actions = self.gate.on_end(seq, t, int(msg.steps))
        except BadMessage as exc:
            self.node.drop(exc.cause, str(exc))
            return
        self._dispatch(actions)

    def _start(self, seq: int, t: int, msg) -> list:
        try:
            return self.gate.on_start(seq, t, msg)
        except BadMessage as exc:
            if exc.cause != "stale_stamp" or self.clock_ns is not None:
                raise
        self._new_timeline("a START stamped before the previous one, and no clock", keep_from=t)
        return self.gate.on_start(seq, t, msg)

    def input(self, t: int, payload: Any) -> None:
        if self._future(t, "input"):
            return
        try:
            actions = self.gate.on_input(t, payload)
        except BadMessage as exc:
            if self.clock_ns is not None:
                self.node.drop(exc.cause, str(exc))
                return
            self._new_timeline("an input stamped back in time, and no clock", keep_from=None)
            actions = self.gate.on_input(t, payload)
        self._dispatch(actions)

    def _dispatch(self, actions: list) -> None:
        for a in actions:
            if isinstance(a, Reset):
                self.handler.on_reset(a.seq, a.info)
            elif isinstance(a, Step):
                self.handler.on_step(a.seq, a.step, a.stamp_ns, a.payload)
            elif isinstance(a, Final):
                self.node.count("sequences")
                if a.missing:
                    self.node.count("sequences_incomplete")
                    self.node.get_logger().warning(
                        f"sequence {a.seq}: {a.steps} of {a.expected} step input(s) arrived; "
                        f"its final is published marked incomplete ({a.missing} missing)"
                    )
                if a.retracted:
                    self.node.count("steps_retracted", a.retracted)
                self.handler.on_final(a)
            elif isinstance(a, Abandoned):
                self.node.count("sequences_abandoned")
                self.node.count(f"abandoned/{a.cause}")
                self.node.get_logger().info(f"sequence {a.seq} ended without a final: {a.reason}")
                self.handler.on_abandon(a)


def _fan_out(node: MnsNode, msg: GraspEvent) -> None:
    """A grasp event to every stream of the node, checked once."""
    if node.parse(check_event, msg) is not None:
        for s in node.streams:
            s.event(msg)
