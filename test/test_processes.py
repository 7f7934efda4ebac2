"""Nodes die with their parent (issue 14, item 6): however `mns up` or the launcher that
started them ends - SIGKILL and SIGHUP included - every node exits by itself, cleanly."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap

import pytest
from helpers import MNS, Up, alive, fast_params, wait_for

pytestmark = pytest.mark.graph

GONE_S = 30.0  # every node has noticed its parent's end and stopped


def _no_tracebacks(up: Up) -> None:
    logs = up.node_logs()
    assert "Traceback" not in logs, logs


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGHUP], ids=["SIGKILL", "SIGHUP"])
def test_nodes_exit_when_mns_up_dies(sig, graph_run, tmp_path):
    only = None if sig == signal.SIGKILL else ["arm_sim", "camera"]
    logs = tmp_path / "logs"
    argv = [MNS, "up", "--run", str(graph_run.path), "--log-dir", str(logs)]
    argv += ["--params", str(fast_params(tmp_path))]
    argv += ["--only", ",".join(only)] if only else []
    up = Up(argv, log_dir=logs)
    try:
        assert up.wait_line(r"all nodes up", 120), "\n".join(up.lines) + up.node_logs()
        pids = up.pids()
        assert len(pids) == (len(only) if only else 7), pids
        up.proc.send_signal(sig)
        up.proc.wait(30)
        assert wait_for(lambda: not any(alive(p) for p in pids.values()), GONE_S), {
            n: p for n, p in pids.items() if alive(p)
        }
        _no_tracebacks(up)
    finally:
        up.stop()


# A launcher as `mns demo` and the benchmarks use it, in a process of its own.
_LAUNCHER = textwrap.dedent(
    """
    import sys, time
    from mns_ros.graph import select
    from mns_ros.paths import default_params_file
    from mns_ros.ros.launcher import GraphProcesses
    g = GraphProcesses(select(["camera"]), sys.argv[1], default_params_file(), run_dir=sys.argv[2])
    g.start()
    print(g.children[0].proc.pid, flush=True)
    time.sleep(600)
    """
)


def test_a_launchers_nodes_exit_when_it_is_killed(graph_run, tmp_path, processes):
    launcher = processes(
        sys.executable,
        "-c",
        _LAUNCHER,
        str(tmp_path / "logs"),
        str(graph_run.path),
        stdout=subprocess.PIPE,
        text=True,
    )
    pid = int(launcher.stdout.readline())
    log = tmp_path / "logs" / "camera.log"
    try:
        # the node is built (its first log line) before its parent goes
        assert wait_for(lambda: log.exists() and "[camera]" in log.read_text(), 60)
        os.kill(launcher.pid, signal.SIGKILL)
        launcher.wait(10)
        assert wait_for(lambda: not alive(pid), GONE_S)
        assert "Traceback" not in log.read_text()
    finally:
        if alive(pid):  # never leave the node behind
            os.kill(pid, signal.SIGKILL)
