"""Imitation (thesis 2.2.5: what mirror neurons are for), through the graph: the
demonstrator performs a grasp at a perspective while the robot only watches; the robot
reads the grasp type from its mirror activity (the F5 code evoked by sight, recognised by
the read-out) and then performs that grasp itself on an object placed before it. A trial
succeeds when the grasp it performed is the grasp it was shown, and it held the object.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ..body import GRASPS, PERSPECTIVES
from .client import MnsClient
from .plan import Live, plan

__all__ = ["Trial", "imitate", "summary"]


@dataclass
class Trial:
    shown: str  # the demonstrator's grasp
    perspective: int
    seen: str | None  # what the robot read from its mirror code (None: nothing came)
    overlap: int  # of the final mirror code with the demonstrator's own motor code
    k: int
    performed: str | None  # the grasp the robot performed (None: it did not)
    held: bool
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.performed == self.shown and self.held


def imitate(
    client: MnsClient,
    rd,
    instances: int = 2,
    perspectives=PERSPECTIVES,
    timeout: float = 120.0,
    say: Callable[[str], None] = print,
) -> list[Trial]:
    """Held-out demonstrations (``instances`` per grasp type of the run's held-out rows, at
    their recorded placements) from each perspective, each imitated."""
    mind = rd.mind()
    live = Live(client, mind, tty=False)
    shows = plan(rd, instances, own=0, perspectives=tuple(perspectives))
    trials = []
    for g in shows:
        shown = GRASPS[g.grasp]
        r = client.grasp(
            shown,
            "demonstrator",
            g.perspective,
            placement=g.placement,
            start=g.start,
            timeout=timeout,
            need=("mirror",),
            recognitions=("mirror",),
        )
        seen = r.recognized.get("mirror") if r.ok else None
        overlap = 0
        k = mind.f5.k
        if r.ok:
            true = live.true_code(r.sequence)  # F5 of the demonstrator's own movement
            overlap = len(set(r.mirror) & set(true or []))
        if seen is None:
            t = Trial(
                shown,
                g.perspective,
                None,
                overlap,
                k,
                None,
                False,
                f"seeing failed: {r.status.value}: {r.reason}",
            )
        else:
            own = client.grasp(seen, "robot", timeout=timeout, need=("f5",), recognitions=())
            held = bool(own.held) if own.ok else False
            why = "" if own.ok else f"the robot's grasp failed: {own.status.value}: {own.reason}"
            t = Trial(shown, g.perspective, seen, overlap, k, seen if own.ok else None, held, why)
        trials.append(t)
        verdict = "imitated" if t.ok else ("wrong grasp" if t.seen != shown else "not held")
        say(
            f"  shown {shown:<9} at {g.perspective:>3} deg  seen {t.seen or '-':<9} (mirror "
            f"overlap {t.overlap:>2}/{t.k})  performed {t.performed or '-':<9} "
            f"{'held' if t.held else 'not held':<8}  {verdict}{'  ' + t.reason if t.reason else ''}"
        )
    return trials


def summary(trials: list[Trial]) -> dict:
    """``imitation.<perspective>``: the share of trials imitated (the grasp performed is the
    grasp shown, and it held), and ``trials``."""
    views = sorted({t.perspective for t in trials})
    by = {str(v): [t for t in trials if t.perspective == v] for v in views}
    return {
        "imitation": {v: sum(t.ok for t in ts) / len(ts) for v, ts in by.items()},
        "seen_right": {v: sum(t.seen == t.shown for t in ts) / len(ts) for v, ts in by.items()},
        "held": {v: sum(t.held for t in ts) / len(ts) for v, ts in by.items()},
        "trials": len(trials),
    }
