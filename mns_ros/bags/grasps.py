"""Grasps in a bag, from its ``mns_msgs/msg/GraspEvent`` messages: each grasp is the
START..END pair of one ``sequence_id``.

- :func:`grasps`: the grasps (type, actor, perspective, success, steps, bag times);
- :func:`grasp_sequences`: each grasp with the messages of chosen topics that belong to it.
  A message whose type has a ``sequence_id`` field (Keypoints, SparseCode, Recognition)
  belongs to the grasp of that id, whenever it was received: after END (a final code), or
  before START (topics keep no order with one another: the camera's first retina of a
  grasp can reach the recorder before the motor node's START that caused it);
  any other message (JointState) belongs to every grasp open when it was received, from its
  START to its END inclusive."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from pathlib import Path

from ..body import GRASPS
from .reader import Bag, BagError, BagMessage, open_bag, read_messages

GRASP_EVENT_TOPIC = "/mns/grasp_event"
GRASP_EVENT_TYPE = "mns_msgs/msg/GraspEvent"
ACTORS = ("self", "other")  # GraspEvent.ACTOR_SELF, ACTOR_OTHER
PHASE_START, PHASE_END, PHASE_RESULT = 0, 1, 2  # GraspEvent.PHASE_*


def _name(names: tuple[str, ...], index: int) -> str:
    return names[index] if 0 <= index < len(names) else f"unknown({index})"


@dataclass
class Grasp:
    sequence_id: int
    grasp: str
    actor: str
    perspective: int
    start_ns: int | None = None  # bag (receive) time of START
    end_ns: int | None = None  # bag time of END
    steps: int | None = None  # from END
    success: bool | None = None  # from RESULT (or END, in bags without RESULT)
    start_event: object = field(default=None, repr=False)
    end_event: object = field(default=None, repr=False)

    @property
    def complete(self) -> bool:
        return self.start_event is not None and self.end_event is not None

    @property
    def grasp_index(self) -> int:
        return GRASPS.index(self.grasp) if self.grasp in GRASPS else -1

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("start_event"), d.pop("end_event")
        d["complete"] = self.complete
        return d


def _as_bag(bag: Bag | str | Path) -> Bag:
    return bag if isinstance(bag, Bag) else open_bag(bag)


def _check_event_topic(bag: Bag, event_topic: str, require: bool) -> bool:
    info = bag.topics.get(event_topic)
    if info is None:
        if require:
            raise BagError(
                f"bag '{bag.path}' has no grasp events: no topic '{event_topic}' "
                f"(its topics: {', '.join(bag.topics) or 'none'})"
            )
        return False
    if info.type != GRASP_EVENT_TYPE:
        raise BagError(
            f"bag '{bag.path}': '{event_topic}' carries {info.type}, not {GRASP_EVENT_TYPE}"
        )
    if info.count == 0 and require:
        raise BagError(f"bag '{bag.path}' has no grasp events: '{event_topic}' holds no messages")
    return True


class _Pairing:
    """START/END events paired by sequence_id, in the order the grasps started."""

    def __init__(self) -> None:
        self.grasps: list[Grasp] = []
        self.open: dict[int, Grasp] = {}  # started, not ended
        self.latest: dict[int, Grasp] = {}  # newest grasp of each id

    def add(self, timestamp: int, ev) -> Grasp | None:
        sid = int(ev.sequence_id)
        if ev.phase == PHASE_RESULT:
            # the judgement after END (the motor node holds the object first): it sets
            # success of the grasp of that id; bags of older graphs carry it in END
            g = self.latest.get(sid)
            if g is not None:
                g.success = bool(ev.success)
            return g
        if ev.phase == PHASE_START:
            g = Grasp(
                sid,
                _name(GRASPS, ev.grasp),
                _name(ACTORS, ev.actor),
                int(ev.perspective),
                start_ns=timestamp,
                start_event=ev,
            )
            self.open[sid] = g  # a repeated START leaves the earlier grasp incomplete
            self.grasps.append(g)
        else:
            g = self.open.pop(sid, None)
            if g is None:  # END without START (the recording began mid-grasp)
                g = Grasp(
                    sid, _name(GRASPS, ev.grasp), _name(ACTORS, ev.actor), int(ev.perspective)
                )
                self.grasps.append(g)
            g.end_ns, g.end_event = timestamp, ev
            g.steps, g.success = int(ev.steps), bool(ev.success)
        self.latest[sid] = g
        return g


def grasps(
    bag: Bag | str | Path, event_topic: str = GRASP_EVENT_TOPIC, require: bool = False
) -> list[Grasp]:
    """The grasps of a bag in the order they started. With ``require``, a bag without grasp
    events raises BagError."""
    bag = _as_bag(bag)
    if not _check_event_topic(bag, event_topic, require):
        return []
    pairing = _Pairing()
    for m in read_messages(bag, [event_topic]):
        pairing.add(m.timestamp, m.message)
    if require and not pairing.grasps:
        raise BagError(f"bag '{bag.path}' has no grasp events on '{event_topic}'")
    return pairing.grasps


@dataclass
class GraspSequence:
    grasp: Grasp
    messages: dict[str, list[BagMessage]]


def grasp_sequences(
    bag: Bag | str | Path,
    topics: Iterable[str],
    event_topic: str = GRASP_EVENT_TOPIC,
    require: bool = True,
    complete_only: bool = False,
) -> list[GraspSequence]:
    """Each grasp of the bag with the messages of ``topics`` that belong to it (see the
    module docstring). BagError if the bag has no grasp events (with ``require``) or lacks
    one of ``topics``."""
    bag = _as_bag(bag)
    topics = [t for t in dict.fromkeys(topics) if t != event_topic]
    bag.select(topics)
    if not _check_event_topic(bag, event_topic, require):
        return []
    pairing = _Pairing()
    collected: dict[int, dict[str, list[BagMessage]]] = {}  # id(Grasp) -> topic -> messages
    early: dict[int, list[BagMessage]] = {}  # sequence_id -> messages before its START
    for m in read_messages(bag, [event_topic] + topics):
        if m.topic == event_topic:
            g = pairing.add(m.timestamp, m.message)
            if g is not None and id(g) not in collected:
                collected[id(g)] = {t: [] for t in topics}
                for e in early.pop(g.sequence_id, []):
                    collected[id(g)][e.topic].append(e)
            continue
        sid = getattr(m.message, "sequence_id", None)
        if sid is not None:
            g = pairing.latest.get(int(sid))
            if g is not None:
                collected[id(g)][m.topic].append(m)
            elif sid:
                early.setdefault(int(sid), []).append(m)
        else:
            for g in pairing.open.values():
                collected[id(g)][m.topic].append(m)
    if require and not pairing.grasps:
        raise BagError(f"bag '{bag.path}' has no grasp events on '{event_topic}'")
    return [
        GraspSequence(g, collected[id(g)])
        for g in pairing.grasps
        if g.complete or not complete_only
    ]
