"""One requested grasp as cacla_motor runs it (mns_ros.motor.job.GraspJob, pure Python):
fed joint states, pose and the simulator's answers, it asks for exactly the actions the
node carries out, in order - and gives up, saying why, when the simulator does not play."""

from __future__ import annotations

import os

import numpy as np
import pytest

from mns_ros.body import HOME
from mns_ros.motor.executive import ExecutivePolicy
from mns_ros.motor.job import Abandon, Command, Event, GraspJob, JobConfig, Place
from mns_ros.paths import default_motor_dir
from mns_ros.sim.tasks import Placement

pytestmark = pytest.mark.unit
STEP = 80_000_000
PLACEMENT = Placement("power", (-0.27, 0.11), (0.026, 0.05), 0.0)


@pytest.fixture(scope="module")
def policy():
    p = ExecutivePolicy.load(os.path.join(default_motor_dir(), "executive.npz"))
    p.explore_reach = p.explore_grasp = False
    return p


def job(policy, **config):
    return GraspJob(
        7,
        PLACEMENT,
        "self",
        0,
        policy,
        JobConfig(**config),
        now=0.0,
        object_topic="arm/object_pose",
    )


def test_a_grasp_goes_home_places_begins_on_the_new_pose_runs_and_is_judged(policy):
    j = job(policy, home_steps=3, settle_steps=1, hold=0.24)
    assert isinstance(j.first_command(0)[0], Command)
    t, now, actions = 0, 0.0, []

    def state(pose=None):
        nonlocal t, now
        t += STEP
        now += 0.02
        return j.state(np.array(HOME), t, pose, now)

    assert state() == [] and state() == []
    assert state() == [Place()]  # after home_steps
    j.placed(t, now)
    assert state() == []  # settling
    old_pose = (t - STEP, np.array([-0.27, 0.11, 0.0]), 0.0)
    assert state(old_pose) == []  # never begins on a pose from before the placement
    pose = (t + STEP, np.array([-0.27, 0.11, 0.0]), 0.0)
    first = state(pose)
    assert len(first) == 1 and isinstance(first[0], Command)
    while not any(isinstance(a, Event) and a.phase == "end" for a in actions):
        actions += state(pose)
        assert len(actions) < 200, "the policy never finished"
    events = [a for a in actions if isinstance(a, Event)]
    assert [e.phase for e in events] == ["start", "end"]
    start, end = events
    assert end.steps == j.n and end.t - start.t == (j.n - 1) * STEP  # s_1 .. s_n
    lifted = (t, np.array([-0.27, 0.11, 0.08]), 0.0)
    result = []
    while not result:
        result = [a for a in state(lifted) if isinstance(a, Event)]
    assert result == [Event("result", end.t, j.n, False)]  # held 0.24 s: not the 1 s asked
    assert j.done and j.success is False


def test_an_unanswered_placement_is_asked_again_then_given_up(policy):
    j = job(policy, home_steps=1, service_retry=0.5, service_timeout=2.0)
    assert j.state(np.array(HOME), STEP, None, 0.0) == [Place()]
    assert j.state(np.array(HOME), 2 * STEP, None, 0.3) == []
    assert j.state(np.array(HOME), 3 * STEP, None, 0.6) == [Place(retry=True)]
    gave_up = j.state(np.array(HOME), 4 * STEP, None, 2.5)
    assert gave_up == [Abandon("the simulator did not place the object within 2 s", "place")]
    assert j.done and j.state(np.array(HOME), 5 * STEP, None, 3.0) == []


def test_no_pose_of_the_placed_object_and_a_reset_are_reasons_to_give_up(policy):
    j = job(policy, home_steps=1, settle_steps=1, service_timeout=1.0)
    j.state(np.array(HOME), STEP, None, 0.0)
    j.placed(STEP, 0.1)
    j.state(np.array(HOME), 2 * STEP, None, 0.2)  # settled
    assert j.state(np.array(HOME), 3 * STEP, None, 0.5) == []
    gave_up = j.state(np.array(HOME), 4 * STEP, None, 1.5)
    assert gave_up == [
        Abandon("no pose of the placed object on arm/object_pose within 1 s", "begin")
    ]
    k = job(policy, home_steps=5)
    k.state(np.array(HOME), 10 * STEP, None, 0.0)
    assert k.state(np.array(HOME), 2 * STEP, None, 0.1) == [
        Abandon("the simulator was reset", "home")
    ]
    refused = job(policy, home_steps=1)
    refused.state(np.array(HOME), STEP, None, 0.0)
    assert refused.place_failed("no room") == [Abandon("no room", "place")]
