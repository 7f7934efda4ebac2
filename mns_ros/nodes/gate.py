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
the final code does not depend on delivery order. ``Final.missing`` is how many of the
END's ``steps`` inputs never came: a final with ``missing > 0`` is not the true code, and
says so.

Every sequence ends, with a Final or an ``Abandoned`` (no final: its buffers are freed):
- the motor node abandons it (``on_abandon``: its GraspEvent ABANDONED);
- a START comes while it has no END (the motor node was restarted mid-grasp);
- it takes more than ``max_steps`` inputs, or more than ``max_pending`` sequences wait;
- ``expire(now)``: nothing came for it within ``idle_timeout`` (seconds of the caller's
  clock) while it has no END, or its END's inputs did not all come within ``end_timeout``
  (then it is finalised with what came, ``missing`` > 0);
- the timeline is reset (``reset_timeline``: the simulator's clock went back).
Memory is bounded whatever arrives: the buffer of recent inputs, the pending sequences,
their inputs and the ids of finished sequences all have a size limit.

Actions, in order: ``Reset(seq)`` (context reset), ``Step(seq, step, stamp_ns, payload)``,
``Final(seq, steps, missing, payloads, retracted)``, ``Abandoned(seq, reason)``.
"""

from __future__ import annotations

import time
from collections import OrderedDict, deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from .errors import BadMessage

__all__ = ["Abandoned", "Final", "Reset", "SequenceGate", "Step"]

KNOWN_IDS = 4096  # finished sequence ids remembered (a START repeating one is refused)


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
    missing: int  # END.steps - steps (0: complete); END.steps when no END came
    payloads: tuple = ()  # those inputs, in stamp order
    retracted: int = 0  # steps processed live that lay after t1
    info: Any = None
    expected: int | None = field(default=None, compare=False)  # END.steps

    @property
    def complete(self) -> bool:
        return self.missing == 0


@dataclass(frozen=True)
class Abandoned:
    seq: int
    reason: str
    cause: str  # a short name, counted on /diagnostics
    info: Any = None


@dataclass
class _Window:
    seq: int
    t0: int
    info: Any
    opened: float  # caller's clock when the START came
    accepted: list = field(default_factory=list)  # (stamp_ns, payload), stamp order
    t1: int | None = None
    expected: int | None = None
    reset_sent: bool = False
    last_seen: float = 0.0  # caller's clock at its latest input (or START, END)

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
    stream; they are finalised in order as the stream passes their ends. ``clock`` is the
    caller's clock for the timeouts (seconds); ``accepts(info, payload)`` says whether an
    input stamped within a window is one of its inputs (e.g. the sequence's actor)."""

    buffer: int = 512
    accepts: Callable[[Any, Any], bool] = field(default=lambda info, payload: True)
    max_steps: int = 400
    max_pending: int = 8
    idle_timeout: float = 10.0
    end_timeout: float = 3.0
    clock: Callable[[], float] = field(default=time.monotonic)
    _recent: deque = field(init=False)
    _windows: list = field(init=False, default_factory=list)
    _known: OrderedDict = field(init=False, default_factory=OrderedDict)
    _last_input_ns: int = field(init=False, default=-1)
    _last_start_ns: int = field(init=False, default=-1)

    def __post_init__(self) -> None:
        self._recent = deque(maxlen=self.buffer)

    @property
    def active(self) -> int | None:
        return self._windows[0].seq if self._windows else None

    @property
    def pending(self) -> int:
        """Sequences started and not yet finalised or abandoned."""
        return len(self._windows)

    @property
    def held(self) -> int:
        """Inputs held: the recent buffer and every pending sequence's."""
        return len(self._recent) + sum(len(w.accepted) for w in self._windows)

    @property
    def last_input_ns(self) -> int:
        return self._last_input_ns

    # --- inputs and events ---------------------------------------------------------------
    def on_input(self, stamp_ns: int, payload: Any) -> list:
        """A stream message; returns the actions it triggers (maybe none). BadMessage
        ``stale_stamp`` for an input stamped before the stream's previous one: it is not
        taken, and nothing pending is disturbed."""
        if stamp_ns < self._last_input_ns:
            raise BadMessage(
                "stale_stamp",
                f"input stamped {stamp_ns / 1e9:.3f} s, before the previous one "
                f"({self._last_input_ns / 1e9:.3f} s)",
            )
        self._recent.append((stamp_ns, payload))
        self._last_input_ns = stamp_ns
        return self._route(stamp_ns, payload)

    def on_start(self, seq: int, stamp_ns: int, info: Any = None) -> list:
        if seq in self._known or any(w.seq == seq for w in self._windows):
            raise BadMessage("repeated_start", f"sequence {seq} was started before")
        if stamp_ns < self._last_start_ns:
            raise BadMessage(
                "stale_stamp",
                f"START of sequence {seq} stamped {stamp_ns / 1e9:.3f} s, before the previous "
                f"START ({self._last_start_ns / 1e9:.3f} s)",
            )
        self._last_start_ns = stamp_ns
        actions = []
        last = self._windows[-1] if self._windows else None
        if last is not None and last.t1 is None:
            # its END never came (events keep their order): the grasp was given up
            actions += self._abandon(last, "superseded", f"a START (sequence {seq}) came first")
        while len(self._windows) >= self.max_pending:
            actions += self._abandon(
                self._windows[0],
                "too_many_pending",
                f"more than {self.max_pending} sequences pending",
            )
        now = self.clock()
        self._windows.append(_Window(seq, stamp_ns, info, now, last_seen=now))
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
                raise BadMessage("repeated_end", f"END of sequence {seq}, which was already over")
            raise BadMessage("end_without_start", f"END of sequence {seq}, which never started")
        if w.t1 is not None:
            raise BadMessage("repeated_end", f"a second END of sequence {seq} (the first stands)")
        if stamp_ns < w.t0:
            raise BadMessage(
                "end_before_start", f"END of sequence {seq} is stamped before its START"
            )
        if not 1 <= steps <= self.max_steps:
            raise BadMessage(
                "bad_event",
                f"END of sequence {seq} with {steps} steps, expected 1..{self.max_steps}",
            )
        w.t1, w.expected, w.last_seen = stamp_ns, steps, self.clock()
        return self._settle()

    def on_abandon(self, seq: int, reason: str) -> list:
        """The motor node gave the sequence up: it ends without a final."""
        w = next((w for w in self._windows if w.seq == seq), None)
        return [] if w is None else self._abandon(w, "abandoned", reason)

    def reset_timeline(self, why: str, keep_from_ns: int | None = None) -> list:
        """Time was reset (the simulator's ~/reset, a bag played again) and stamps start
        over: every pending sequence is abandoned and the ids of finished ones are
        forgotten. Buffered inputs stamped at or after ``keep_from_ns`` stay (they belong
        to the new timeline); None keeps none."""
        actions = []
        for w in list(self._windows):
            actions += self._abandon(w, "time_reset", why)
        self._known.clear()
        kept = [r for r in self._recent if keep_from_ns is not None and r[0] >= keep_from_ns]
        self._recent.clear()
        self._recent.extend(kept)
        self._last_input_ns = max((t for t, _ in kept), default=-1)
        self._last_start_ns = -1
        return actions

    def clear(self) -> None:
        """Forget everything (no actions): a new timeline with nothing carried over."""
        self._windows.clear()
        self.reset_timeline("cleared")

    def expire(self, now: float | None = None) -> list:
        """The caller's timeouts: a sequence whose END's inputs did not all come within
        ``end_timeout`` is finalised with what came; one with no END that got nothing for
        ``idle_timeout`` is abandoned."""
        now = self.clock() if now is None else now
        out = []
        while self._windows and self._windows[0].t1 is not None:
            if now - self._windows[0].last_seen < self.end_timeout:
                break
            out.extend(self._finish())
        for w in [w for w in self._windows if w.t1 is None]:
            if now - w.last_seen >= self.idle_timeout:
                out += self._abandon(w, "idle", f"no input for {self.idle_timeout:g} s")
        return out

    @property
    def waiting_since_end(self) -> bool:
        return any(w.t1 is not None for w in self._windows)

    # --- inside ---------------------------------------------------------------------------
    def _route(self, t: int, payload: Any) -> list:
        out = self._settle(t)
        for w in self._windows:
            if w.contains(t):
                if t > w.last_ns and self.accepts(w.info, payload):
                    if len(w.accepted) >= self.max_steps:
                        return out + self._abandon(
                            w, "too_long", f"more than {self.max_steps} inputs"
                        )
                    if not w.reset_sent:
                        w.reset_sent = True
                        out.append(Reset(w.seq, w.info))
                    w.accepted.append((t, payload))
                    w.last_seen = self.clock()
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

    def _forget(self, w: _Window) -> None:
        self._windows.remove(w)
        self._known[w.seq] = True
        while len(self._known) > KNOWN_IDS:
            self._known.popitem(last=False)

    def _finish(self) -> list:
        w = self._windows[0]
        self._forget(w)
        within = w.within()
        expected = w.expected or 0
        missing = max(0, expected - len(within))
        if len(within) > expected:
            # more inputs than the sequence had steps: which are its own cannot be told
            return [
                Abandoned(
                    w.seq, f"{len(within)} inputs for {expected} steps", "extra_inputs", w.info
                )
            ]
        out = [] if w.reset_sent else [Reset(w.seq, w.info)]
        out.append(
            Final(
                w.seq,
                len(within),
                missing,
                tuple(p for _, p in within),
                len(w.accepted) - len(within),
                w.info,
                w.expected,
            )
        )
        return out

    def _abandon(self, w: _Window, cause: str, reason: str) -> list:
        self._forget(w)
        return [Abandoned(w.seq, reason, cause, w.info)]
