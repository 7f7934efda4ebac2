"""A short run of the chaos benchmark (`mns bench chaos`): under kills, floods, stale and
future stamps and CPU load, no final is silently wrong and no node crashes."""

from __future__ import annotations

import json

import pytest

pytestmark = [pytest.mark.graph, pytest.mark.slow]


def test_a_short_chaos_run_has_no_silently_wrong_final_and_no_crash(mns, graph_run):
    res = mns(
        "bench",
        "chaos",
        "--run",
        str(graph_run.path),
        "--grasps",
        "6",
        "--seed",
        "3",
        "--kill",
        "0.35",
        "--flood",
        "0.7",
        "--stamps",
        "0.7",
        "--load",
        "0.35",
        "--json",
        timeout=900,
    )
    assert res.returncode == 0, res.stderr[-3000:]
    r = json.loads(res.stdout.strip().splitlines()[-1])
    assert r["grasps"] == 6
    assert r["silently_wrong"] == 0, r["wrong"]
    assert r["crashes"] == 0, r["crash_reasons"]
    assert r["complete_equal"] + r["reported_incomplete"] + r["unverified"] == 6
    assert r["complete_equal"] >= 1  # the graph still does its job between the faults
    assert r["kills"] + r["floods"] + r["stamp_faults"] + r["loaded"] >= 4
