"""`mns imitate` end to end through the graph on the shipped run: the demonstrator shows
each grasp type, the robot reads it from its mirror activity (F5 evoked by sight) and
performs it itself; each imitation is the grasp shown, and it held."""

from __future__ import annotations

import json

import pytest

pytestmark = [pytest.mark.graph, pytest.mark.slow]


def test_the_robot_imitates_each_grasp_type_it_is_shown(mns):
    out = mns(
        "imitate", "--instances", "1", "--perspectives", "180", "--rate", "4", "--json", timeout=600
    )
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr
    s = json.loads(out.stdout.strip().splitlines()[-1])
    assert s["trials"] == 3
    assert s["imitation"] == {"180": 1.0}, out.stdout  # every grasp performed as shown, held
    for grasp in ("power", "side", "precision"):
        assert f"shown {grasp}" in out.stdout
