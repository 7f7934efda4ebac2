"""Which stream messages belong to which grasp sequence (pure Python, no ROS).

A GraspEvent START stamped t0 opens a sequence and its END stamped t1 closes it; a stream
input stamped t belongs to it when t0 <= t <= t1 (simulation time: the motor node stamps
START with the first step's state and END with the last one's). Each topic keeps its own
order, but topics are not ordered relative to each other: an input may arrive before the
START that opens its sequence, and inputs after t1 may arrive before the END.

So the gate keeps the most recent inputs and replays them when a START arrives, and
processes inputs optimistically as they come (live, per-step codes) even before it knows
where the sequence ends. The END settles it: ``Final.payloads`` are exactly the inputs
stamped within [t0, t1], in order, and ``Final.retracted`` counts steps that were shown
live but lay after t1. A node computes the sequence response from ``Final.payloads``, so
the final code does not depend on delivery order.

Actions, in order: ``Reset(seq)`` (context reset), ``Step(seq, step, stamp_ns, payload)``,
``Final(seq, steps, complete, payloads, retracted)``.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from .errors import BadMessage


@dataclass(frozen=True)
class Reset:
    seq: int
    info: Any = None


@dataclass(frozen=True)
class Step:
    seq: int
    step: int
    stamp_ns: int
    payload: Any


@dataclass(frozen=True)
class Final:
    seq: int
    steps: int  # inputs within [t0, t1]
    complete: bool  # all END.steps inputs arrived
    payloads: tuple = ()  # those inputs, in stamp order
    retracted: int = 0  # steps processed live that lay after t1
    info: Any = None
    expected: int | None = field(default=None, compare=False)  # END.steps (None: no END came)


@dataclass
class _Window:
    seq: int
    t0: int
    info: Any
    accepted: list = field(default_factory=list)  # (stamp_ns, payload), stamp order
    t1: int | None = None
    expected: int | None = None
    reset_sent: bool = False

    @property
    def last_ns(self) -> int:
        return self.accepted[-1][0] if self.accepted else -1

    def within(self) -> list:
        return [(t, p) for t, p in self.accepted if self.t1 is None or t <= self.t1]

    def contains(self, t: int) -> bool:
        return t >= self.t0 and (self.t1 is None or t <= self.t1)


@dataclass
class SequenceGate:
    """Windows come from the event topic (START, END in order); inputs from one stream
    topic (in stamp order). Several windows may be pending when events run ahead of the
    stream; they are finalised in order as the stream passes their ends."""

    buffer: int = 512
    accepts: Callable[[Any, Any], bool] = field(default=lambda info, payload: True)
    _recent: deque = field(init=False)
    _windows: list = field(init=False, default_factory=list)
    _known: set = field(init=False, default_factory=set)
    _last_input_ns: int = field(init=False, default=-1)

    def __post_init__(self) -> None:
        self._recent = deque(maxlen=self.buffer)

    @property
    def active(self) -> int | None:
        return self._windows[0].seq if self._windows else None

    @property
    def pending(self) -> int:
        """Sequences started and not yet finalised."""
        return len(self._windows)

    @property
    def waiting_since_end(self) -> bool:
        return any(w.t1 is not None for w in self._windows)

    def on_input(self, stamp_ns: int, payload: Any) -> list:
        """A stream message; returns the actions it triggers (maybe none)."""
        self._recent.append((stamp_ns, payload))
        self._last_input_ns = max(self._last_input_ns, stamp_ns)
        return self._route(stamp_ns, payload)

    def on_start(self, seq: int, stamp_ns: int, info: Any = None) -> list:
        if seq in self._known:
            raise BadMessage("repeated_start", f"sequence {seq} was started before")
        actions = []
        if self._windows and self._windows[-1].t1 is None:
            # its END never came (events keep their order): it ends where this one begins
            self._windows[-1].t1 = stamp_ns - 1
        self._known.add(seq)
        self._windows.append(_Window(seq, stamp_ns, info))
        actions.extend(self._settle())
        # inputs that came before this START
        for t, payload in sorted(self._recent, key=lambda r: r[0]):
            if t >= stamp_ns:
                actions.extend(self._route(t, payload))
        return actions

    def on_end(self, seq: int, stamp_ns: int, steps: int) -> list:
        w = next((w for w in self._windows if w.seq == seq), None)
        if w is None:
            if seq in self._known:
                raise BadMessage(
                    "repeated_end", f"END of sequence {seq}, which was already finalised"
                )
            raise BadMessage("end_without_start", f"END of sequence {seq}, which never started")
        if w.t1 is not None and w is not self._windows[-1]:
            raise BadMessage("repeated_end", f"END of sequence {seq} after a later START")
        if stamp_ns < w.t0:
            raise BadMessage(
                "end_before_start", f"END of sequence {seq} is stamped before its START"
            )
        w.t1, w.expected = stamp_ns, steps
        return self._settle()

    def clear(self) -> None:
        """Forget every pending sequence, buffered input and known sequence id: time has
        been reset (the simulator's ~/reset, a bag played again) and stamps start over."""
        self._recent.clear()
        self._windows.clear()
        self._known.clear()
        self._last_input_ns = -1

    @property
    def last_input_ns(self) -> int:
        return self._last_input_ns

    def expire(self) -> list:
        """The caller's timeout after an END: finalise what has ended, with what arrived."""
        out = []
        while self._windows and self._windows[0].t1 is not None:
            out.extend(self._finish())
        return out

    def _route(self, t: int, payload: Any) -> list:
        out = self._settle(t)
        for w in self._windows:
            if w.contains(t):
                if t > w.last_ns and self.accepts(w.info, payload):
                    if not w.reset_sent:
                        w.reset_sent = True
                        out.append(Reset(w.seq, w.info))
                    w.accepted.append((t, payload))
                    out.append(Step(w.seq, len(w.accepted) - 1, t, payload))
                    out.extend(self._settle(t))
                break
        return out

    def _settle(self, t: int | None = None) -> list:
        """Finalise leading windows that are known to be over: the stream passed t1, or
        all END.steps inputs arrived."""
        t = self._last_input_ns if t is None else max(t, self._last_input_ns)
        out = []
        while self._windows:
            w = self._windows[0]
            if w.t1 is None:
                break
            if t > w.t1 or w.last_ns >= w.t1 or len(w.within()) >= (w.expected or 0) > 0:
                out.extend(self._finish())
            else:
                break
        return out

    def _finish(self) -> list:
        w = self._windows.pop(0)
        within = w.within()
        complete = w.expected is not None and len(within) >= w.expected
        out = [] if w.reset_sent else [Reset(w.seq, w.info)]
        out.append(
            Final(
                w.seq,
                len(within),
                complete,
                tuple(p for _, p in within),
                len(w.accepted) - len(within),
                w.info,
                w.expected,
            )
        )
        return out
