"""The sequence gate assigns stream inputs to grasp sequences by stamp, whatever order the
topics deliver them in."""

from __future__ import annotations

import random

import pytest

from mns_ros.nodes.errors import BadMessage
from mns_ros.nodes.gate import Final, Reset, SequenceGate, Step

pytestmark = pytest.mark.unit

MS = 1_000_000


def run(gate, events):
    out = []
    for kind, *args in events:
        out.extend(getattr(gate, "on_" + kind)(*args))
    return out


def steps_of(actions, seq):
    """The definitive inputs of a sequence: those its Final names."""
    finals = [a for a in actions if isinstance(a, Final) and a.seq == seq]
    assert len(finals) == 1, actions
    return list(finals[0].payloads)


def live_steps(actions, seq):
    return [a.payload for a in actions if isinstance(a, Step) and a.seq == seq]


def test_in_order_sequence():
    acts = run(
        SequenceGate(),
        [
            ("input", 0, "before"),
            ("start", 1, 10 * MS),
            ("input", 10 * MS, "a"),
            ("input", 20 * MS, "b"),
            ("input", 30 * MS, "c"),
            ("end", 1, 30 * MS, 3),
            ("input", 40 * MS, "after"),
        ],
    )
    assert acts[0] == Reset(1)
    assert steps_of(acts, 1) == ["a", "b", "c"]
    assert live_steps(acts, 1) == ["a", "b", "c"]
    assert [a.step for a in acts if isinstance(a, Step)] == [0, 1, 2]
    assert acts[-1] == Final(1, 3, True, ("a", "b", "c"))


@pytest.mark.parametrize("seed", range(20))
def test_any_interleaving_gives_the_same_steps(seed):
    """Inputs and events on different topics arrive in any relative order (each topic keeps
    its own order): the steps and the final are always the same."""
    rng = random.Random(seed)
    inputs = [("input", t * MS, f"x{t}") for t in range(0, 60, 5)]
    events = [
        ("start", 1, 10 * MS),
        ("end", 1, 30 * MS, 5),
        ("start", 2, 40 * MS),
        ("end", 2, 50 * MS, 3),
    ]
    merged, i, j = [], 0, 0
    while i < len(inputs) or j < len(events):
        if j >= len(events) or (i < len(inputs) and rng.random() < 0.5):
            merged.append(inputs[i])
            i += 1
        else:
            merged.append(events[j])
            j += 1
    acts = run(SequenceGate(), merged)
    assert steps_of(acts, 1) == ["x10", "x15", "x20", "x25", "x30"]
    assert steps_of(acts, 2) == ["x40", "x45", "x50"]
    finals = [(a.seq, a.steps, a.complete) for a in acts if isinstance(a, Final)]
    assert finals == [(1, 5, True), (2, 3, True)]
    # live steps are a prefix-extension of the definitive ones (extras are retracted)
    for seq, want in ((1, 5), (2, 3)):
        live = live_steps(acts, seq)
        final = next(a for a in acts if isinstance(a, Final) and a.seq == seq)
        assert live[:want] == list(final.payloads) and final.retracted == len(live) - want
    # every step of a sequence comes after its reset and before its final
    order = [(type(a).__name__, a.seq) for a in acts]
    for seq in (1, 2):
        mine = [k for k, s in order if s == seq]
        assert mine[0] == "Reset" and mine[-1] == "Final" and mine.count("Final") == 1


def test_lost_input_is_finalised_incomplete_by_a_later_input_or_expiry():
    acts = run(
        SequenceGate(),
        [("start", 1, 0), ("input", 0, "a"), ("end", 1, 20 * MS, 3), ("input", 30 * MS, "later")],
    )
    assert acts[-1] == Final(1, 1, False, ("a",))
    gate = SequenceGate()
    run(gate, [("start", 1, 0), ("input", 0, "a"), ("end", 1, 20 * MS, 3)])
    assert gate.waiting_since_end
    assert gate.expire() == [Final(1, 1, False, ("a",))]


def test_missing_end_is_closed_by_the_next_start():
    acts = run(
        SequenceGate(),
        [
            ("start", 1, 0),
            ("input", 0, "a"),
            ("input", 10 * MS, "b"),
            ("start", 2, 10 * MS),
            ("input", 20 * MS, "c"),
            ("end", 2, 20 * MS, 2),
        ],
    )
    assert steps_of(acts, 1) == ["a"] and steps_of(acts, 2) == ["b", "c"]


def test_filter_by_actor():
    gate = SequenceGate(accepts=lambda info, payload: payload[0] == info)
    acts = run(
        gate,
        [
            ("start", 1, 0, "other"),
            ("input", 0, ("self", 1)),
            ("input", 0, ("other", 2)),
            ("input", 10 * MS, ("other", 3)),
            ("end", 1, 10 * MS, 2),
        ],
    )
    assert steps_of(acts, 1) == [("other", 2), ("other", 3)]


def test_protocol_errors_are_named():
    gate = SequenceGate()
    with pytest.raises(BadMessage) as e:
        gate.on_end(5, 0, 1)
    assert e.value.cause == "end_without_start"
    run(gate, [("start", 1, 0), ("input", 0, "a"), ("end", 1, 0, 1)])
    with pytest.raises(BadMessage) as e:
        gate.on_start(1, 0)
    assert e.value.cause == "repeated_start"
    with pytest.raises(BadMessage) as e:
        gate.on_end(1, 0, 1)
    assert e.value.cause == "repeated_end"


def test_gate_clear_starts_a_new_timeline():
    g = SequenceGate()
    g.on_start(1, 100)
    g.on_input(100, "a")
    g.clear()
    assert g.active is None and g.last_input_ns == -1
    # the same id and earlier stamps are welcome after the reset (a bag played again)
    acts = g.on_start(1, 10) + g.on_input(10, "x") + g.on_end(1, 10, 1)
    assert [a.payload for a in acts if isinstance(a, Step)] == ["x"]
    assert [a for a in acts if isinstance(a, Final)][0].payloads == ("x",)
