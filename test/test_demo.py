"""`mns demo` end to end on a small run: the robot's own grasps, then the demonstrator's
held-out grasps from four perspectives; a table per perspective and exit 0 only when the
graph ran end to end (a demo whose grasps cannot finish in time exits 1). The run is the
session's `demo_recording` (with --record; its bag is examined in test_replay.py)."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.graph


def test_demo_runs_end_to_end_and_reports_every_perspective(demo_recording, graph_run):
    out, result, picture = demo_recording.proc, demo_recording.result, demo_recording.picture
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr
    rows = result["grasps"]
    _, test = graph_run.split()
    assert len(rows) == 6 + 4 * 3  # own: two per type (--own 2); one held-out per type x 4 views
    assert [r["actor"] for r in rows[:6]] == [0] * 6 and sorted(r["grasp"] for r in rows[:6]) == [
        0,
        0,
        1,
        1,
        2,
        2,
    ]
    for p in (0, 90, 180, 270):
        seen = [r for r in rows if r["actor"] == 1 and r["perspective"] == p]
        assert sorted(r["grasp"] for r in seen) == [0, 1, 2]
        assert result["accuracy"][str(p)]["grasps"] == 3
    assert all(r["k"] == 16 and 0 <= r["overlap"] <= 16 and r["steps"] > 0 for r in rows)
    assert len({r["seq"] for r in rows}) == len(rows) and result["failures"] == []
    assert result["first_mirror_s"] is not None and result["first_mirror_s"] > 0
    for line in ("own (0 deg)", "90 deg", "270 deg", "all observed"):
        assert line in out.stdout
    for r in rows:  # the overlap is of the final mirror code with the true motor code
        assert len(r["mirror"]) == 16 and r["overlap"] == len(set(r["mirror"]) & set(r["motor"]))
    for r in rows:  # early recognition read live from the per-step recognitions
        assert 0 < r["stable_fraction"] <= 1, r
        if r["mirror_ok"]:  # right at the end: right from some step on, up to the last
            assert r["stable_step"] is not None and r["stable_step"] <= r["steps"], r
    assert 0 < result["accuracy"]["observed"]["stable_fraction"] <= 1
    assert "right from" in out.stdout
    # --record: a finished bag (test_replay.py replays it)
    assert result["bag"]["path"] == str(demo_recording.bag) and result["bag"]["messages"] > 0
    assert f"to {demo_recording.bag} (finished" in out.stdout
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_demo_exits_1_when_the_graph_does_not_finish_its_grasps(mns, graph_run):
    out = mns(
        "demo",
        "--run",
        str(graph_run.path),
        "--instances",
        "1",
        "--rate",
        "4",
        "--timeout",
        "0.05",
        timeout=300,
    )
    assert out.returncode == 1, out.stdout[-2000:] + out.stderr
    err = out.stderr.strip().splitlines()
    assert len(err) == 1 and "the graph did not run end to end" in err[0]
