"""The graph split across two hosts: the simulator and the motor node in a "robot"
network namespace, the five model nodes in a "compute" one, joined by a veth pair made by
the test (mns_ros.ros.netns), DDS over UDP on that link only. `mns demo --attach`, run on
the compute host, performs the demo's grasps and recognises a grasp seen from each
perspective across the link. Skips, saying why, where network namespaces cannot be made."""

from __future__ import annotations

import json
import subprocess

import pytest
from helpers import MNS, fast_params

from mns_ros.graph import GRAPH
from mns_ros.ros.launcher import GraphProcesses
from mns_ros.ros.netns import NetnsError, TwoHosts

pytestmark = [pytest.mark.graph, pytest.mark.slow]

ROBOT = ("arm_sim", "cacla_motor")


@pytest.fixture
def hosts():
    try:
        with TwoHosts() as h:
            yield h
    except NetnsError as exc:
        pytest.skip(f"network namespaces cannot be made here: {exc}")


def test_a_demo_grasp_from_each_perspective_is_recognised_across_the_link(hosts, tmp_path):
    env = hosts.env()
    where = lambda spec: "robot" if spec.name in ROBOT else "compute"
    graph = GraphProcesses(
        GRAPH,
        str(tmp_path / "logs"),
        str(fast_params(tmp_path)),  # the shipped run: the nodes' default
        env=env,
        wrap=lambda spec, argv: hosts.wrap(where(spec), argv),
    )
    try:
        graph.start()
        demo = subprocess.run(
            hosts.wrap(
                "compute",
                [
                    MNS,
                    "demo",
                    "--attach",
                    "--own",
                    "0",
                    "--instances",
                    "1",
                    "--json",
                    "--figure",
                    str(tmp_path / "codes.png"),
                ],
            ),
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        dead = [c.died() for c in graph.dead()]
    finally:
        graph.stop()
    assert not dead, dead
    assert demo.returncode == 0, demo.stdout[-3000:] + demo.stderr[-2000:]
    result = json.loads(demo.stdout.strip().splitlines()[-1])
    assert not result["failures"]
    observed = [g for g in result["grasps"] if g["actor"] == 1]
    assert {g["perspective"] for g in observed} == {0, 90, 180, 270}
    for p in (0, 90, 180, 270):
        assert any(g["mirror_ok"] for g in observed if g["perspective"] == p), (p, observed)
