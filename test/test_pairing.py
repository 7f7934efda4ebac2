"""STSa's pairing of the STSp and mirror codes of one step (pure Python): whatever order
the two topics and the START deliver them in, each step is paired once, with the view of
its sequence; what never finds its START is dropped in time; memory stays bounded."""

from __future__ import annotations

import itertools

import pytest

from mns_ros.nodes.pairing import CodePairing, Ready

pytestmark = pytest.mark.unit


class Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


@pytest.mark.parametrize("order", list(itertools.permutations(["start", "stsp", "mirror"])))
def test_each_step_is_paired_once_with_its_view_in_any_order(order):
    p = CodePairing(pairs=True, recognise_mirror=True)
    out: list[Ready] = []
    for what in order:
        if what == "start":
            out += p.start(7, 90)
        elif what == "stsp":
            out += p.stsp(7, 3, False, "S", meta="stsp-msg")
        else:
            out += p.mirror(7, 3, False, "M", meta="mirror-msg")
    kinds = sorted((r.kind, r.stsp, r.mirror, r.view) for r in out)
    assert kinds == [("mirror", None, "M", 90), ("stsa", "S", "M", 90)]
    stsa = next(r for r in out if r.kind == "stsa")
    assert stsa.meta == "stsp-msg" and p.held == 0


def test_codes_of_other_steps_or_finals_are_not_paired():
    p = CodePairing(pairs=True, recognise_mirror=False)
    p.start(1, 0)
    assert p.stsp(1, 0, False, "S0") == [] and p.mirror(1, 1, False, "M1") == []
    assert p.mirror(1, 0, True, "final") == []  # the final is not step 0's partner
    assert [r.mirror for r in p.mirror(1, 0, False, "M0")] == ["M0"]


def test_without_motor_input_stsa_takes_the_stsp_code_alone():
    p = CodePairing(pairs=False, recognise_mirror=True)
    p.start(2, 180)
    assert [(r.kind, r.stsp) for r in p.stsp(2, 0, False, "S")] == [("stsa", "S")]
    assert [r.kind for r in p.mirror(2, 0, False, "M")] == ["mirror"]


def test_codes_whose_start_never_comes_are_dropped_after_the_wait():
    clock = Clock()
    p = CodePairing(pairs=False, recognise_mirror=True, wait_s=2.0, clock=clock)
    p.stsp(5, 0, False, "S")
    p.mirror(5, 0, False, "M")
    clock.now = 1.0
    assert p.expire() == []
    clock.now = 2.5
    assert p.expire() == [(5, 2)] and p.held == 0


def test_an_abandoned_sequence_is_forgotten_and_memory_is_bounded():
    p = CodePairing(pairs=True, recognise_mirror=False, keep=16)
    for step in range(10):
        p.stsp(3, step, False, step)
    assert p.forget(3) == 10 and p.held == 0
    for seq in range(1, 1000):
        p.stsp(seq, 0, False, "S")
        p.mirror(seq + 5000, 0, False, "M")
    assert p.held <= 3 * 16 and len(p.views) <= 16
