"""A client's record of one sequence knows when every input has reached it (the finals
can come first: topics are not ordered with each other)."""

from __future__ import annotations

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from mns_msgs.msg import GraspEvent, Keypoints

from mns_ros.client.records import Sequence

pytestmark = pytest.mark.unit
STEP = 80_000_000


def event(phase, actor, perspective, t, steps=0):
    e = GraspEvent(phase=phase, actor=actor, perspective=perspective, sequence_id=5, steps=steps)
    e.header.stamp = Time(sec=t // 1_000_000_000, nanosec=t % 1_000_000_000)
    return e


def inputs(actor, perspective, n):
    out = []
    for k in range(n):
        m = Keypoints(actor=actor, perspective=perspective, sequence_id=5, step=k)
        t = (k + 1) * STEP
        m.header.stamp = Time(sec=t // 1_000_000_000, nanosec=t % 1_000_000_000)
        m.retina = [0.0] * 40
        out.append(m)
    return out


@pytest.mark.parametrize("actor, views", [(0, (0, 90, 180, 270)), (1, (90,))])
def test_inputs_complete_needs_every_step_of_every_view_and_of_the_arm(actor, views):
    n = 4
    s = Sequence(5, start=event(GraspEvent.PHASE_START, actor, views[0] if actor else 0, STEP))
    assert not s.inputs_complete()  # not ended
    s.end = event(GraspEvent.PHASE_END, actor, s.perspective, n * STEP, steps=n)
    s.joints = [((k + 1) * STEP, np.zeros(16)) for k in range(n)]
    for p in views:
        s.inputs += inputs(actor, p, n)
    assert s.inputs_complete()
    s.inputs.pop()  # the last step of one view still on its way
    assert not s.inputs_complete()
    s.inputs += inputs(actor, views[-1], n)[-1:]
    s.joints.pop(0)
    assert not s.inputs_complete()
