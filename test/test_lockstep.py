"""The simulator's lockstep with the motor (mns_ros.sim.lockstep.Lockstep): a commanding
controller is waited for until it has answered the latest state, and let go when done or
silent - after which its late commands engage nothing."""

from __future__ import annotations

import pytest

from mns_ros.sim.lockstep import Lockstep

pytestmark = pytest.mark.unit


def test_a_commanding_controller_is_waited_for_until_it_answers_the_latest_state():
    lock = Lockstep()
    assert lock.ready(0)  # nobody commands: free-running
    lock.command("self", 0)  # an answer to an older state: it lags behind
    assert lock.waiting_for(160) == ["self"]
    lock.command("self", 80)
    assert lock.waiting_for(160) == ["self"]  # caught up only with the answer to 160
    lock.command("self", 160)
    assert lock.ready(160) and lock.waiting_for(240) == ["self"]
    lock.command("other", 240)
    lock.command("self", 240)
    assert lock.ready(240) and lock.waiting_for(320) == ["other", "self"]


def test_a_finished_or_silent_controller_is_let_go_and_its_late_commands_ignored():
    lock = Lockstep()
    lock.command("self", 80)
    lock.command("other", 80)
    lock.release("other", 160)  # its job ended at state 160
    lock.command("other", 160)  # a command it sent before it ended, arriving late
    assert lock.waiting_for(160) == ["self"]
    assert lock.give_up(160) == ["self"] and lock.ready(160) and lock.ready(240)
    lock.command("self", 120)
    assert lock.ready(240)
    lock.command("other", 240)  # a new job
    assert lock.waiting_for(320) == ["other"]
    lock.reset()
    lock.command("self", 80)  # after a reset the clock starts again
    assert lock.waiting_for(160) == ["self"]
