"""The plan of demonstrations: held-out rows at their recorded placements, from the
perspectives asked for (trained or not), the robot's own grasps first."""

from __future__ import annotations

import pytest

from mns_ros.body import GRASPS
from mns_ros.client.plan import plan
from mns_ros.paths import shipped_run_dir
from mns_ros.pipeline.rundir import RunDir

pytestmark = pytest.mark.unit


def test_plan_shows_held_out_rows_from_the_perspectives_asked_for():
    rd = RunDir(shipped_run_dir()).validate()
    _, test = rd.split()
    grasps = plan(rd, 2, own=1, perspectives=(45, 135))
    own, shown = grasps[: len(GRASPS)], grasps[len(GRASPS) :]
    assert [(g.actor, g.grasp, g.placement) for g in own] == [(0, i, None) for i in range(3)]
    assert len(shown) == 2 * len(GRASPS) * 2
    assert {g.perspective for g in shown} == {45, 135} and {g.actor for g in shown} == {1}
    rows = {int(g.label.split("#")[1]) for g in shown}
    assert rows <= {int(r) for r in test} and len(rows) == 2 * len(GRASPS)
    assert all(g.placement is not None for g in shown)
    # each from the posture its row was recorded from, the same at every perspective
    assert all(g.start is not None and len(g.start) == 16 for g in shown)
    assert len({g.start for g in shown}) == 2 * len(GRASPS)
    default = plan(rd, 1, own=0)
    assert [g.perspective for g in default[:4]] == [0, 90, 180, 270]
