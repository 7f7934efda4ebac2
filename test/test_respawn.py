"""Bounded respawn (mns_ros.ros.launcher.Respawns, what `mns up --respawn` follows): a node
that exited is started again only after the delay, at most max_retries times."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from mns_ros.graph import node
from mns_ros.ros.launcher import Child, Respawns

pytestmark = pytest.mark.unit


@pytest.fixture
def exited(tmp_path):
    proc = subprocess.Popen([sys.executable, "-c", "raise SystemExit(3)"])
    proc.wait()
    return Child(node("camera"), proc, str(tmp_path / "camera.log"))


def test_a_node_is_started_again_after_the_delay_at_most_max_retries_times(exited):
    r = Respawns(max_retries=2, delay=0.2)
    for _ in range(2):
        assert r.refuse(exited) is None
        assert not r.ready(exited)  # the delay has not passed
        time.sleep(0.25)
        assert r.ready(exited)
    assert r.refuse(exited) == "given up after 2 restarts (--respawn-max-retries)"


def test_negative_max_retries_means_no_limit_and_a_negative_delay_is_refused(exited):
    r = Respawns(max_retries=-1, delay=0.0)
    for _ in range(20):
        assert r.refuse(exited) is None and r.ready(exited)
    with pytest.raises(ValueError, match="respawn delay must be >= 0 s, got -1"):
        Respawns(delay=-1)
