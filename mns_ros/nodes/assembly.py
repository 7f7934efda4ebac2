"""The final codes of the robot's own grasps, gathered from several topics until each grasp
has all it needs, then handed out in the order of the grasps' STARTs (pure Python): what
the learning BAL and STSa nodes learn from, in an order that does not depend on how the
topics interleaved (so a replayed bag reproduces the learning)."""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable

__all__ = ["GraspAssembly"]


class GraspAssembly:
    """``start(seq, info)`` opens a grasp; ``add(seq, key, value)`` records one of its
    codes (``spoil`` marks it unusable: a final with missing steps); ``ready()`` returns
    the grasps that are complete (``complete(parts)`` says so) in START order.

    Each key comes from one topic of one publisher, so its values arrive in sequence
    order: a grasp is given up only when it is spoilt or a later grasp already holds a
    key it still lacks (that part was lost and will never come; only own grasps count, as
    another agent's codes share keys across topics). Which topic happens to
    be read first never decides what is learnt. Parts may arrive before their START (the
    event topic can lag the code topics); they wait for it. At most ``pending`` grasps
    and as many early parts are held (the oldest go first)."""

    def __init__(
        self,
        complete: Callable[[dict], bool],
        pending: int = 8,
        on_drop: Callable[[int], None] = lambda seq: None,
    ):
        self.complete = complete
        self.on_drop = on_drop  # told of each grasp given up (not of an abandoned one)
        self.pending = pending
        self.grasps: OrderedDict[int, dict] = OrderedDict()
        self.early: OrderedDict[tuple[int, Hashable], tuple[object, bool]] = OrderedDict()
        self.dropped = 0

    def start(self, seq: int, info=None) -> None:
        g = self.grasps[seq] = {"info": info, "spoilt": False}
        for key in [k for k in self.early if k[0] == seq]:
            value, spoil = self.early.pop(key)
            self._put(g, key[1], value, spoil)
        while len(self.grasps) > self.pending:
            self._drop()

    def abandon(self, seq: int) -> None:
        self.grasps.pop(seq, None)

    def add(self, seq: int, key: Hashable, value, spoil: bool = False) -> None:
        g = self.grasps.get(seq)
        if g is not None:
            self._put(g, key, value, spoil)
        else:  # its START may follow (or it is not an own grasp: it ages out)
            self.early[(seq, key)] = (value, spoil)
            while len(self.early) > self.pending * 16:
                self.early.popitem(last=False)

    @staticmethod
    def _put(g: dict, key, value, spoil: bool) -> None:
        if spoil:
            g["spoilt"] = True
        else:
            g[key] = value

    def ready(self) -> list[tuple[int, dict]]:
        out = []
        while self.grasps:
            seq, g = next(iter(self.grasps.items()))
            if not g["spoilt"] and self.complete(g):
                self.grasps.popitem(last=False)
                out.append((seq, g))
            elif g["spoilt"] or self._lost_part(g):
                self._drop()
            else:
                break
        return out

    def holds(self, seq: int) -> bool:
        """Whether ``seq`` is an own grasp still being gathered."""
        return seq in self.grasps

    def _drop(self) -> None:
        seq, _ = self.grasps.popitem(last=False)
        self.dropped += 1
        self.on_drop(seq)

    def _lost_part(self, head: dict) -> bool:
        later = list(self.grasps.values())[1:]  # own grasps started after the head
        return any(k not in head for h in later for k in h if k not in ("info", "spoilt"))
