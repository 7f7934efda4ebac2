"""`mns watch` draws a code published by another process as its map grid."""

from __future__ import annotations

import sys

import pytest

from mns_ros.cli.watch import render_grid

pytestmark = pytest.mark.graph


def test_render_grid_marks_active_units_row_major():
    assert render_grid([0, 5, 11], 3, 4) == ["#...", ".#..", "...#"]


def test_watch_shows_another_process_code(processes, mns):
    processes(
        sys.executable, "-m", "mns_ros.ros.sample_publisher", "mns_msgs/msg/SparseCode", "/f5/code"
    )
    out = mns("watch", "f5", "--count", "1", "--timeout", "30")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[1].startswith("seq 7 step 4 final")
    grid = lines[2:18]
    assert len(grid) == 16 and all(len(row) == 16 for row in grid)
    active = [r * 16 + c for r, row in enumerate(grid) for c, ch in enumerate(row) if ch == "#"]
    assert active == [5, 17, 200]


def test_watch_rejects_unknown_area(mns):
    out = mns("watch", "v1")
    assert out.returncode == 2 and "unknown area v1" in out.stderr
