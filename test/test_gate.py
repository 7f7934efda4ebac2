"""The sequence gate assigns stream inputs to grasp sequences by stamp, whatever order the
topics deliver them in; every sequence ends, with a final that says what it lacks or
abandoned; one stale or future stamp disturbs nothing; memory stays bounded."""

from __future__ import annotations

import random

import pytest

from mns_ros.nodes.errors import BadMessage
from mns_ros.nodes.gate import Abandoned, Final, Reset, SequenceGate, Step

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
    assert acts[-1] == Final(1, 3, 0, ("a", "b", "c"))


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
    finals = [(a.seq, a.steps, a.missing) for a in acts if isinstance(a, Final)]
    assert finals == [(1, 5, 0), (2, 3, 0)]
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


class Clock:
    """The caller's clock, advanced by hand."""

    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def test_lost_input_is_finalised_marked_incomplete_by_a_later_input_or_expiry():
    acts = run(
        SequenceGate(),
        [("start", 1, 0), ("input", 0, "a"), ("end", 1, 20 * MS, 3), ("input", 30 * MS, "later")],
    )
    assert acts[-1] == Final(1, 1, 2, ("a",)) and not acts[-1].complete
    clock = Clock()
    gate = SequenceGate(clock=clock, end_timeout=3.0)
    run(gate, [("start", 1, 0), ("input", 0, "a"), ("end", 1, 20 * MS, 3)])
    assert gate.waiting_since_end
    clock.now = 2.9
    assert gate.expire() == []  # the last inputs may still come
    clock.now = 3.1
    assert gate.expire() == [Final(1, 1, 2, ("a",))]


def test_a_start_without_end_is_abandoned_by_the_next_start_and_gives_no_final():
    """cacla_motor killed mid-grasp: its START has no END; the idle arm's inputs must not
    become a final when the next grasp starts."""
    acts = run(
        SequenceGate(),
        [
            ("start", 1, 0),
            ("input", 0, "a"),
            ("input", 10 * MS, "b"),
            ("start", 2, 20 * MS),
            ("input", 20 * MS, "c"),
            ("end", 2, 20 * MS, 1),
        ],
    )
    assert not [a for a in acts if isinstance(a, Final) and a.seq == 1]
    gone = [a for a in acts if isinstance(a, Abandoned)]
    assert [(a.seq, a.cause) for a in gone] == [(1, "superseded")]
    assert steps_of(acts, 2) == ["c"]


def test_abandon_too_long_and_idle_sequences_free_what_they_held():
    clock = Clock()
    gate = SequenceGate(clock=clock, max_steps=5, idle_timeout=10.0)
    acts = run(gate, [("start", 1, 0)] + [("input", i * MS, i) for i in range(8)])
    assert [(a.seq, a.cause) for a in acts if isinstance(a, Abandoned)] == [(1, "too_long")]
    assert gate.pending == 0 and not [a for a in acts if isinstance(a, Final)]
    run(gate, [("start", 2, 100 * MS), ("input", 100 * MS, "x")])
    clock.now = 9.0
    assert gate.expire() == []
    clock.now = 10.5
    assert [(a.seq, a.cause) for a in gate.expire()] == [(2, "idle")]
    assert gate.pending == 0
    # the motor node's own report
    run(gate, [("start", 3, 200 * MS), ("input", 200 * MS, "y")])
    assert [a.cause for a in gate.on_abandon(3, "the simulator was reset")] == ["abandoned"]
    assert gate.pending == 0 and gate.on_abandon(3, "again") == []


def test_memory_is_bounded_whatever_arrives():
    gate = SequenceGate(buffer=64, max_steps=50, max_pending=4)
    t = 0
    for seq in range(1, 400):  # STARTs and ENDs that never get their inputs, and a flood
        t += 10 * MS
        try:
            gate.on_start(seq, t)
            if seq % 2:
                gate.on_end(seq, t + MS, 3)
        except Exception:
            pass
        for k in range(30):
            gate.on_input(t + k, k)
    assert gate.pending <= 4 and gate.held <= 64 + 4 * 50


def test_repeated_end_is_refused_and_the_first_stands():
    gate = SequenceGate()
    run(gate, [("start", 1, 0), ("input", 0, "a"), ("end", 1, 10 * MS, 2)])
    with pytest.raises(BadMessage) as e:
        gate.on_end(1, 50 * MS, 5)
    assert e.value.cause == "repeated_end"
    acts = gate.on_input(10 * MS, "b")
    assert [a for a in acts if isinstance(a, Final)] == [Final(1, 2, 0, ("a", "b"))]


def test_a_stale_input_or_start_is_refused_and_disturbs_nothing():
    gate = SequenceGate()
    run(gate, [("start", 1, 100 * MS), ("input", 100 * MS, "a"), ("input", 180 * MS, "b")])
    for call in (lambda: gate.on_input(0, "stale"), lambda: gate.on_start(9, 50 * MS)):
        with pytest.raises(BadMessage) as e:
            call()
        assert e.value.cause == "stale_stamp"
    acts = run(gate, [("input", 260 * MS, "c"), ("end", 1, 260 * MS, 3)])
    assert steps_of(acts, 1) == ["a", "b", "c"]


def test_a_reset_timeline_keeps_the_new_timeline_s_inputs():
    """A START stamped in the future, then the real one (no clock to judge them by): the
    real START's inputs, already buffered, are kept."""
    gate = SequenceGate()
    run(gate, [("start", 1, 20_000 * 10**9), ("input", 100 * MS, "a"), ("input", 180 * MS, "b")])
    gone = gate.reset_timeline("a START before the previous one", keep_from_ns=100 * MS)
    assert [(a.seq, a.cause) for a in gone] == [(1, "time_reset")]
    acts = run(gate, [("start", 2, 100 * MS), ("end", 2, 180 * MS, 2)])
    assert steps_of(acts, 2) == ["a", "b"]


def test_more_inputs_than_steps_give_no_final():
    acts = run(
        SequenceGate(),
        [("start", 1, 0), ("input", 0, "a"), ("input", 5 * MS, "b"), ("end", 1, 5 * MS, 1)],
    )
    assert [(a.seq, a.cause) for a in acts if isinstance(a, Abandoned)] == [(1, "extra_inputs")]
    assert not [a for a in acts if isinstance(a, Final)]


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
