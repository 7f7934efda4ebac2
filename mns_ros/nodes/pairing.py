"""STSa's inputs, put together (pure Python, no ROS).

STSa's input is the STSp code of a step together with the F5 code that BAL evoked from it
(``f5/mirror``): the two come on two topics, so a code waits here until its partner of the
same (sequence, step, final) arrives. Every output also names the perspective the grasp
is seen from, which only the sequence's GraspEvent START says: what is ready waits for
it, and is dropped ``wait_s`` seconds after it came if the START never does. Memory is
bounded: at most ``keep`` unpaired codes, known sequences and waiting sequences (the
oldest go first)."""

from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

__all__ = ["KEEP", "CodePairing", "Ready"]

KEEP = 512


@dataclass(frozen=True)
class Ready:
    """Work for the node: ``kind`` 'mirror' (recognise from the mirror code) or 'stsa'
    (STSa on the pair); ``meta`` is what the caller passed with the STSp code (or the
    mirror code for 'mirror')."""

    kind: str
    seq: int
    view: int
    stsp: Any
    mirror: Any
    meta: Any


class CodePairing:
    """``pairs``: STSa takes the mirror code too (else the STSp code alone);
    ``recognise_mirror``: mirror codes are also recognised on their own."""

    def __init__(
        self,
        pairs: bool,
        recognise_mirror: bool,
        wait_s: float = 2.0,
        keep: int = KEEP,
        clock: Callable[[], float] = time.monotonic,
    ):
        self.pairs = pairs
        self.recognise_mirror = recognise_mirror
        self.wait_s = wait_s
        self.keep = keep
        self.clock = clock
        self.views: OrderedDict[int, int] = OrderedDict()  # sequence -> perspective
        self._stsp: OrderedDict[tuple, tuple] = OrderedDict()  # key -> (active, meta)
        self._mirror: OrderedDict[tuple, tuple] = OrderedDict()
        self._waiting: OrderedDict[int, list] = OrderedDict()  # seq -> [(since, Ready)]

    def start(self, seq: int, view: int) -> list[Ready]:
        """A sequence's START: what waited for it, with its view."""
        self.views[seq] = int(view)
        self._trim(self.views)
        return [_with_view(r, view) for _, r in self._waiting.pop(seq, [])]

    def stsp(self, seq: int, step: int, final: bool, active, meta=None) -> list[Ready]:
        if not self.pairs:
            return self._when_known(Ready("stsa", seq, -1, active, None, meta))
        key = (seq, step, final)
        mirror = self._mirror.pop(key, None)
        if mirror is None:
            self._stsp[key] = (active, meta)
            self._trim(self._stsp)
            return []
        return self._when_known(Ready("stsa", seq, -1, active, mirror[0], meta))

    def mirror(self, seq: int, step: int, final: bool, active, meta=None) -> list[Ready]:
        out = []
        if self.recognise_mirror:
            out += self._when_known(Ready("mirror", seq, -1, None, active, meta))
        if not self.pairs:
            return out
        key = (seq, step, final)
        stsp = self._stsp.pop(key, None)
        if stsp is None:
            self._mirror[key] = (active, meta)
            self._trim(self._mirror)
        else:
            out += self._when_known(Ready("stsa", seq, -1, stsp[0], active, stsp[1]))
        return out

    def forget(self, seq: int) -> int:
        """Drop everything held for sequence ``seq`` (it was abandoned); how many items."""
        n = len(self._waiting.pop(seq, []))
        for held in (self._stsp, self._mirror):
            for key in [k for k in held if k[0] == seq]:
                del held[key]
                n += 1
        return n

    def expire(self) -> list[tuple[int, int]]:
        """(sequence, items dropped) for every sequence whose START has not come within
        ``wait_s`` of its first waiting item."""
        now = self.clock()
        old = [s for s, items in self._waiting.items() if now - items[0][0] >= self.wait_s]
        return [(s, len(self._waiting.pop(s))) for s in old]

    @property
    def held(self) -> int:
        """Everything held: unpaired codes and waiting items."""
        waiting = sum(len(v) for v in self._waiting.values())
        return len(self._stsp) + len(self._mirror) + waiting

    def _when_known(self, ready: Ready) -> list[Ready]:
        view = self.views.get(ready.seq)
        if view is not None:
            return [_with_view(ready, view)]
        self._waiting.setdefault(ready.seq, []).append((self.clock(), ready))
        self._trim(self._waiting)
        return []

    def _trim(self, d: OrderedDict) -> None:
        while len(d) > self.keep:
            d.popitem(last=False)


def _with_view(r: Ready, view: int) -> Ready:
    return Ready(r.kind, r.seq, int(view), r.stsp, r.mirror, r.meta)
