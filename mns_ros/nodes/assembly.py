"""The final codes of the robot's own grasps, gathered from several topics until each grasp
has all it needs, then handed out in the order of the grasps' STARTs (pure Python): what
the learning BAL and STSa nodes learn from, in an order that does not depend on how the
topics interleaved (so a replayed bag reproduces the learning)."""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable

__all__ = ["GraspAssembly"]


class GraspAssembly:
    """``start(seq, info)`` opens a grasp; ``add(seq, key, value)`` records one of its
    codes (``spoil`` marks it unusable: a final with missing steps); ``ready()`` returns
    the grasps that are complete (``complete(parts)`` says so) in START order, dropping a
    grasp ahead of them that was spoilt, or that never completed while a later one did.
    At most ``pending`` grasps are held (the oldest go first)."""

    def __init__(self, complete: Callable[[dict], bool], pending: int = 8):
        self.complete = complete
        self.pending = pending
        self.grasps: OrderedDict[int, dict] = OrderedDict()
        self.dropped = 0

    def start(self, seq: int, info=None) -> None:
        self.grasps[seq] = {"info": info, "spoilt": False}
        while len(self.grasps) > self.pending:
            self.grasps.popitem(last=False)
            self.dropped += 1

    def abandon(self, seq: int) -> None:
        self.grasps.pop(seq, None)

    def add(self, seq: int, key, value, spoil: bool = False) -> None:
        g = self.grasps.get(seq)
        if g is None:
            return
        if spoil:
            g["spoilt"] = True
        else:
            g[key] = value

    def ready(self) -> list[tuple[int, dict]]:
        out = []
        while self.grasps:
            seq, g = next(iter(self.grasps.items()))
            done = not g["spoilt"] and self.complete(g)
            later = any(
                not h["spoilt"] and self.complete(h) for s, h in self.grasps.items() if s != seq
            )
            if done:
                self.grasps.popitem(last=False)
                out.append((seq, g))
            elif g["spoilt"] or later:
                self.grasps.popitem(last=False)
                self.dropped += 1
            else:
                break
        return out
