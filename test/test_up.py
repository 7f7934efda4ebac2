"""`mns up` in namespaces and with bounded respawn: two graphs in two namespaces on one
ROS domain run grasps side by side without hearing each other, with the parameters file
applied in each; a node that keeps exiting is started again after the delay, at most the
retries asked for, then `mns up` reports it and exits 1."""

from __future__ import annotations

import os
import re
import signal

import pytest
from helpers import client_of, fast_params, graph_up

pytestmark = [pytest.mark.graph, pytest.mark.slow]


def test_two_namespaced_graphs_grasp_side_by_side_without_hearing_each_other(
    graph_run, ros_node, tmp_path
):
    graphs, clients = {}, {}
    with (
        graph_up(
            tmp_path / "r1",
            graph_run.path,
            params=_params(tmp_path / "r1"),
            extra=("--namespace", "robot1"),
        ) as graphs["robot1"],
        graph_up(
            tmp_path / "r2",
            graph_run.path,
            params=_params(tmp_path / "r2"),
            extra=("--namespace", "robot2"),
        ) as graphs["robot2"],
    ):
        for ns in graphs:
            clients[ns] = client_of(ros_node, graph_run, ns)
            clients[ns].wait_ready(120)
        # at once: robot1 watches the demonstrator's side grasp, robot2 performs a power grasp
        seqs = {
            "robot1": clients["robot1"].request("side", "demonstrator", 90),
            "robot2": clients["robot2"].request("power", "robot", 0),
        }
        for ns, client in clients.items():
            r = client.result(seqs[ns], 180, need=("stsp", "mirror"))
            assert r.ok, f"{ns}: {r.status.value}: {r.reason}\n{graphs[ns].node_logs()}"
            assert set(client.sequences) == {seqs[ns]}, f"{ns} heard the other graph"
        for ns, up in graphs.items():
            # the /**/arm_sim section of the params file applied in the namespace
            log = (up.log_dir / "arm_sim.log").read_text()
            assert "real-time factor 4" in log, f"{ns}: {log[-500:]}"


def _params(tmp):
    tmp.mkdir(parents=True, exist_ok=True)
    return fast_params(tmp)


def test_respawn_is_bounded_then_mns_up_exits_1(graph_run, tmp_path):
    extra = ("--namespace", "respawn", "--respawn-max-retries", "1", "--respawn-delay", "0.5")
    with graph_up(tmp_path, graph_run.path, only=["camera"], respawn=True, extra=extra) as up:
        first = up.pids()["camera"]
        os.kill(first, signal.SIGKILL)
        again = up.wait_line(r"node camera exited .* started again: pid (\d+)", 60)
        assert again, "\n".join(up.lines)
        second = int(again[1])
        assert second != first
        os.kill(second, signal.SIGKILL)
        assert up.proc.wait(60) == 1
        out = "\n".join(up.lines)
        assert re.search(r"node camera exited .*given up after 1 restart", out), out
