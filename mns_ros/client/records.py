"""What the graph said about one grasp sequence, as a client collects it (pure Python)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..ros.stamps import stamp_ns

__all__ = ["CODE_TOPICS", "Sequence"]

# code topic -> key in Sequence.codes
CODE_TOPICS = {
    "f5/code": "f5",
    "stsp/code": "stsp",
    "f5/mirror": "mirror",
    "stsp/expected": "expected",
    "stsa/code": "stsa",
}


@dataclass
class Sequence:
    """Every message of one grasp sequence: its grasp events, the visual input the camera
    sent (all perspectives), every map's codes, the recognitions, and when (wall clock,
    ``time.monotonic``) each stage reached the client."""

    seq: int
    start: object = None  # GraspEvent START
    end: object = None  # GraspEvent END
    result: object = None  # GraspEvent RESULT
    inputs: list = field(default_factory=list)  # stsp/input (all perspectives)
    codes: dict = field(default_factory=lambda: {k: [] for k in CODE_TOPICS.values()})
    recognitions: list = field(default_factory=list)
    wall: dict = field(default_factory=dict)  # 'start', 'end', 'result', 'final_<key>'
    joints: list = field(default_factory=list)  # (stamp ns, q) of the actor, from START on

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
        """(T, 40) retina values of the sequence as sent on stsp/input (in the sequence's
        perspective by default): the inputs stamped within [START, END], in stamp order,
        one per stamp - the very inputs the nodes' gates take (docs/GRAPH.md), so a stray
        message carrying the sequence's id but stamped outside it is not among them."""
        p = self.perspective if perspective is None else perspective
        t0 = stamp_ns(self.start.header.stamp)
        t1 = stamp_ns(self.end.header.stamp) if self.end is not None else None
        by_stamp = {}
        for m in self.inputs:
            t = stamp_ns(m.header.stamp)
            if int(m.perspective) == p and t >= t0 and (t1 is None or t <= t1):
                by_stamp.setdefault(t, m)
        rows = [np.asarray(by_stamp[t].retina, dtype=np.float64) for t in sorted(by_stamp)]
        return np.array(rows)
