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


def job(policy, start=None, **config):
    return GraspJob(
        7,
        PLACEMENT,
        "self",
        0,
        policy,
        JobConfig(**config),
        now=0.0,
        object_topic="arm/object_pose",
        start=start,
    )


def rest(actions: list, t: int) -> list:
    """The actions besides the one Command that answers the state stamped ``t``."""
    commands = [a for a in actions if isinstance(a, Command)]
    assert len(commands) == 1 and commands[0].t == t, f"state {t} not answered: {actions}"
    return [a for a in actions if not isinstance(a, Command)]


def test_a_grasp_goes_home_places_begins_on_the_new_pose_runs_and_is_judged(policy):
    j = job(policy, home_steps=3, settle_steps=1, hold=0.24)
    assert isinstance(j.first_command(0)[0], Command)
    t, now, actions = 0, 0.0, []

    def state(pose=None, answered=True):
        nonlocal t, now
        t += STEP
        now += 0.02
        actions = j.state(np.array(HOME), t, pose, now)
        return rest(actions, t) if answered else actions

    assert state() == [] and state() == []  # home, the home posture held
    assert state() == [Place()]  # after home_steps
    j.placed(t, now)
    assert state() == []  # settling
    old_pose = (t - STEP, np.array([-0.27, 0.11, 0.0]), 0.0)
    assert state(old_pose) == []  # never begins on a pose from before the placement
    pose = (t + STEP, np.array([-0.27, 0.11, 0.0]), 0.0)
    assert state(pose) == []  # the policy's first targets
    while not any(isinstance(a, Event) and a.phase == "end" for a in actions):
        actions += state(pose)
        assert len(actions) < 200, "the policy never finished"
    events = [a for a in actions if isinstance(a, Event)]
    assert [e.phase for e in events] == ["start", "end"]
    start, end = events
    assert end.steps == j.n and end.t - start.t == (j.n - 1) * STEP  # s_1 .. s_n
    result = []
    while not result:
        assert state() == []  # held: the last targets again
        result = j.object_pose((t, np.array([-0.27, 0.11, 0.08]), 0.0))
        assert j.object_pose((t, np.array([-0.27, 0.11, 0.0]), 0.0)) in ([], result)  # seen
    assert result == [Event("result", end.t, j.n, False)]  # held 0.24 s: not the 1 s asked
    assert j.done and j.success is False and j.state(np.array(HOME), t + STEP, None, 9) == []


def ended(policy, **config) -> tuple[GraspJob, int]:
    """A job right after its END, and END's stamp."""
    j = job(policy, home_steps=1, settle_steps=1, **config)
    j.state(np.array(HOME), STEP, None, 0.0)
    j.placed(STEP, 0.0)
    t = 2 * STEP
    pose = (t, np.array([-0.27, 0.11, 0.0]), 0.0)
    while j.phase != "hold":
        t += STEP
        j.state(np.array(HOME), t, pose, 0.0)
        assert t < 300 * STEP, "the policy never finished"
    return j, t


@pytest.mark.parametrize(
    "heights, success",
    [
        ([0.06] * 13, True),  # lifted for 13 steps of 80 ms after END: 1.04 s
        ([0.0] + [0.06] * 12, False),  # still rising on the first: 0.96 s
        ([0.06] * 6 + [0.0] + [0.06] * 6, False),  # dropped and caught again
    ],
)
def test_the_hold_is_judged_on_the_poses_after_end_as_the_offline_episode(policy, heights, success):
    j, end = ended(policy, hold=1.0)
    out = []
    for i, h in enumerate(heights, 1):
        t = end + i * STEP
        assert rest(j.state(np.array(HOME), t, None, 0.0), t) == []  # states alone judge not
        out = j.object_pose((t, np.array([-0.27, 0.11, h]), 0.0))
        assert out == [] or i == len(heights)
    assert out == [Event("result", end, j.n, success)]


def test_a_hold_without_poses_is_judged_after_a_grace(policy):
    j, end = ended(policy, hold=1.0)
    j.object_pose((end + STEP, np.array([-0.27, 0.11, 0.06]), 0.0))
    k, out = 1, []
    while not out:
        k += 1
        out = [
            a for a in j.state(np.array(HOME), end + k * STEP, None, 0.0) if isinstance(a, Event)
        ]
    assert out == [Event("result", end, j.n, False)] and (k * STEP) / 1e9 >= 1.5


def test_an_unanswered_placement_is_asked_again_then_given_up(policy):
    j = job(policy, home_steps=1, service_retry=0.5, service_timeout=2.0)
    assert rest(j.state(np.array(HOME), STEP, None, 0.0), STEP) == [Place()]
    assert rest(j.state(np.array(HOME), 2 * STEP, None, 0.3), 2 * STEP) == []
    assert rest(j.state(np.array(HOME), 3 * STEP, None, 0.6), 3 * STEP) == [Place(retry=True)]
    gave_up = j.state(np.array(HOME), 4 * STEP, None, 2.5)
    assert gave_up == [Abandon("the simulator did not place the object within 2 s", "place")]
    assert j.done and j.state(np.array(HOME), 5 * STEP, None, 3.0) == []


def test_no_pose_of_the_placed_object_and_a_reset_are_reasons_to_give_up(policy):
    j = job(policy, home_steps=1, settle_steps=1, service_timeout=1.0)
    j.state(np.array(HOME), STEP, None, 0.0)
    j.placed(STEP, 0.1)
    j.state(np.array(HOME), 2 * STEP, None, 0.2)  # settled
    assert rest(j.state(np.array(HOME), 3 * STEP, None, 0.5), 3 * STEP) == []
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


def test_a_start_posture_is_sent_and_held_until_the_object_is_placed(policy):
    q0 = np.array(HOME)
    q0[:3] += np.radians([5.0, -7.0, 3.0])
    j = job(policy, start=q0, home_steps=2)
    (first,) = j.first_command(0)
    np.testing.assert_array_equal(first.q, q0)
    (held,) = j.state(np.array(HOME), STEP, None, 0.02)
    np.testing.assert_array_equal(held.q, q0)
