"""What the graph said about one grasp sequence, as a client collects it (pure Python)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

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
        """(T, 40) retina values of the sequence as sent on stsp/input (in the
        sequence's perspective by default), in step order, steps 0..END.steps-1."""
        p = self.perspective if perspective is None else perspective
        steps = {int(m.step): m for m in self.inputs if int(m.perspective) == p}
        n = int(self.end.steps) if self.end is not None else len(steps)
        rows = [np.asarray(steps[s].retina, dtype=np.float64) for s in range(n) if s in steps]
        return np.array(rows)
