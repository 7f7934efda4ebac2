"""The learning nodes' grasp assembly: what is learnt, and in which order, never depends on
how the topics interleaved."""

import itertools
import random

import pytest

from mns_ros.nodes.assembly import GraspAssembly

pytestmark = pytest.mark.unit

KEYS = ("motor", 0, 90)


def _assembly() -> GraspAssembly:
    return GraspAssembly(lambda g: all(k in g for k in KEYS))


def _feed(a: GraspAssembly, parts) -> list[int]:
    out = []
    for seq, key in parts:
        if key == "START":
            a.start(seq)
        else:
            a.add(seq, key, (seq, key))
        out += [s for s, _ in a.ready()]
    return out


def _interleavings(seqs, keys, n, rng):
    """Random interleavings of the topics, each topic (key) in sequence order."""
    streams = {k: [(s, k) for s in seqs] for k in keys}
    for _ in range(n):
        queues = {k: list(v) for k, v in streams.items()}
        order = []
        while any(queues.values()):
            k = rng.choice([k for k, q in queues.items() if q])
            order.append(queues[k].pop(0))
        yield order


def test_every_interleaving_of_the_topics_learns_every_grasp_in_start_order():
    rng = random.Random(1)
    seqs = [3, 4, 5, 6]
    for order in _interleavings(seqs, ("START", *KEYS), 300, rng):
        a = _assembly()
        assert _feed(a, order) == seqs, order
        assert a.dropped == 0


def test_a_lost_part_drops_only_its_grasp_once_a_later_grasp_shows_it_lost():
    rng = random.Random(2)
    for order in _interleavings([1, 2, 3], ("START", *KEYS), 100, rng):
        order = [p for p in order if p != (2, 90)]  # one message lost
        a = _assembly()
        assert _feed(a, order) == [1, 3]
        assert a.dropped == 1


def test_a_spoilt_final_drops_its_grasp_and_parts_before_their_start_wait_for_it():
    a = _assembly()
    a.start(1)
    a.add(1, "motor", "m", spoil=True)
    for k in ("motor", 0, 90):
        a.add(2, k, k)  # before grasp 2's START
    assert a.ready() == []
    a.start(2)
    assert [s for s, _ in a.ready()] == [2] and a.dropped == 1


def test_another_agents_codes_and_abandoned_grasps_are_held_boundedly():
    a = _assembly()
    for seq, k in itertools.product(range(1000), KEYS):
        a.add(seq, k, None)  # no START: not an own grasp
    for seq in range(100):
        a.start(seq + 2000)
        if seq % 2:
            a.abandon(seq + 2000)
    assert len(a.early) <= a.pending * 16 and len(a.grasps) <= a.pending
