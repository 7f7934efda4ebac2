"""What the demo, imitation and development have the graph do: the plan of grasps (the
robot's own, then the demonstrator's held-out instances from every perspective) and the
live line of one grasp."""

from __future__ import annotations

import sys
from dataclasses import dataclass

from ..body import GRASPS, PERSPECTIVES
from ..pipeline.generate import recorded_starts
from ..pipeline.rundir import RunDir
from ..ros.stamps import stamp_ns
from .client import MnsClient

__all__ = ["DemoGrasp", "Live", "plan"]


@dataclass(frozen=True)
class DemoGrasp:
    actor: int  # 0 the robot, 1 the demonstrator
    grasp: int
    perspective: int
    placement: tuple | None  # (x, y, size, yaw) in the actor's frame, None for random
    label: str
    start: tuple | None = None  # the 16 joint angles the arm starts from, None for home


def plan(rd: RunDir, instances: int, own: int = 1, perspectives=PERSPECTIVES) -> list[DemoGrasp]:
    """The grasps of the demo: the robot's own first (``own`` rounds of one per type,
    random placements), then the demonstrator's held-out instances (``instances`` per type,
    0: all), each from every one of ``perspectives`` (the trained four by default; the
    camera turns to any angle). Placements and start postures are the held-out rows'
    recorded ones (dataset metadata, :func:`recorded_starts`), so the demonstrator repeats
    the very grasps the model never trained on."""
    ds = rd.dataset()
    _, test = rd.split()
    placements = ds.meta.get("placements") or []
    out = [DemoGrasp(0, g, 0, None, "own") for _ in range(own) for g in range(len(GRASPS))]
    chosen = []
    for g in range(len(GRASPS)):
        rows = [int(r) for r in test if ds.grasp[r] == g]
        chosen += rows[:instances] if instances else rows
    starts = recorded_starts(ds.meta)
    for r in chosen:
        pl = placements[r] if r < len(placements) else None
        placement = (pl["xy"][0], pl["xy"][1], pl["size"], pl["yaw"]) if pl else None
        q = starts[r] if r < len(starts) else None
        start = None if q is None else tuple(float(v) for v in q)
        for p in perspectives:
            out.append(DemoGrasp(1, int(ds.grasp[r]), p, placement, f"held-out #{r}", start))
    return out


class Live:
    """One grasp's live line: the step, the mirror code's overlap with the true motor
    code, the recognised type (redrawn in place on a terminal)."""

    def __init__(self, client: MnsClient, mind, tty: bool, out=sys.stdout):
        self.client, self.mind, self.tty, self.out = client, mind, tty, out
        self.seq = None
        self.head = ""
        self.steps: dict[int, int] = {}  # step -> overlap
        self.last = ""

    def begin(self, seq: int, head: str) -> None:
        self.seq, self.head, self.steps = seq, head, {}

    def true_code(self, s, upto_ns: int | None = None) -> list[int] | None:
        """The F5 code of the acting arm's own movement up to ``upto_ns`` (the whole
        sequence by default): the robot's F5 node for its own grasps, the run's F5 map
        (the same AreaCoder) on the demonstrator's joint states for observed ones."""
        if s.actor == 0 and upto_ns is None:
            f = s.final("f5")
            return None if f is None else list(f.active)
        motor = self.client.motor_sequence(s, upto_ns)
        if len(motor) == 0:
            return None
        return self.mind.f5.encode(self.mind.encoding.motor(motor)).tolist()

    def on_message(self, kind: str, msg) -> None:
        if self.seq is None or getattr(msg, "sequence_id", None) != self.seq:
            return
        s = self.client.sequences.get(self.seq)
        if s is None or s.start is None or kind != "mirror" or msg.final:
            return
        true = self.true_code(s, stamp_ns(msg.header.stamp))
        overlap = len(set(msg.active) & set(true)) if true else 0
        self.steps[msg.step] = overlap
        if self.tty:
            rec = [r for r in s.recognitions if r.source == "mirror" and not r.final]
            name = GRASPS[rec[-1].grasp] if rec else "-"
            line = (
                f"{self.head}  step {msg.step + 1:>2}  overlap {overlap:>2}/{len(msg.active)}  "
                f"recognised {name}"
            )
            self.out.write("\r" + line.ljust(len(self.last)))
            self.out.flush()
            self.last = line

    def clear(self) -> None:
        if self.tty and self.last:
            self.out.write("\r" + " " * len(self.last) + "\r")
        self.last = ""
