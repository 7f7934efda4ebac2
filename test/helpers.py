"""The test suite's one harness (not a test module): bring a graph up with `mns up` as a
user would and take it down again, wait for a condition by polling with a deadline, read
/diagnostics, and the expected content of the bag publisher's episodes."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import bag_publisher as episodes
import numpy as np
import pytest
import yaml

from mns_ros.body import PERSPECTIVES
from mns_ros.graph import params_key
from mns_ros.paths import default_params_file
from mns_ros.ros.waits import poll_until

MNS = str(Path(sys.executable).with_name("mns"))
TIMEOUT_S = 60.0


def wait_for(condition, timeout: float = TIMEOUT_S, node=None) -> bool:
    """Poll ``condition`` until it holds or ``timeout`` s pass; with ``node`` (the
    ``ros_node`` fixture's) its callbacks are serviced meanwhile."""
    if node is None:
        return poll_until(condition, timeout)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        node.executor_for_test.spin_once(timeout_sec=0.02)
    return condition()


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie of ours is dead too
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(") ")[-1][0] != "Z"
    except OSError:
        return False


class Up:
    """`mns up` running in the background, its output collected line by line."""

    def __init__(self, argv, env=None, log_dir: Path | None = None):
        self.proc = subprocess.Popen(
            argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
        )
        self.log_dir = log_dir
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    def wait_line(self, pattern: str, timeout: float) -> re.Match | None:
        found: list[re.Match] = []

        def seen() -> bool:
            found.extend(m for m in map(lambda s: re.search(pattern, s), list(self.lines)) if m)
            return bool(found) or (self.proc.poll() is not None and not self._reader.is_alive())

        poll_until(seen, timeout)
        return found[0] if found else None

    def pids(self) -> dict[str, int]:
        """Node name -> the latest pid `mns up` reported for it."""
        out = {}
        for line in self.lines:
            m = re.match(r"\s+(\w+)\s+pid (\d+)\s", line) or re.search(
                r"node (\w+) exited .* pid (\d+)", line
            )
            if m:
                out[m[1]] = int(m[2])
        return out

    def node_logs(self) -> str:
        if self.log_dir is None or not self.log_dir.is_dir():
            return ""
        return "".join(
            f"\n--- {n}\n{(self.log_dir / n).read_text()[-1500:]}"
            for n in sorted(os.listdir(self.log_dir))
        )

    def stop(self) -> None:
        """SIGTERM to `mns up`, then SIGKILL to any node of ours still there."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        for pid in self.pids().values():  # never leave a node of ours behind
            if alive(pid):
                os.kill(pid, signal.SIGKILL)


def fast_params(tmp: Path, **arm_sim) -> Path:
    """The default parameters with a quicker simulator and motor node: 4x real time (20 ms
    per 80 ms step), 4 home steps and 0.4 s of holding."""
    params = yaml.safe_load(open(default_params_file()))
    params[params_key("arm_sim")]["ros__parameters"].update({"real_time_factor": 4.0, **arm_sim})
    params[params_key("cacla_motor")]["ros__parameters"].update(home_steps=4, hold=0.4)
    path = tmp / "mns.yaml"
    path.write_text(yaml.safe_dump(params))
    return path


@contextmanager
def graph_up(tmp: Path, run, only=None, params=None, respawn=False, extra=()):
    """`mns up` in the background until the block ends; every node it started is gone
    after. Fails the test naming the logs if the graph does not come up in 120 s."""
    logs = tmp / "logs"
    argv = [MNS, "up", "--run", str(run), "--log-dir", str(logs), *extra]
    argv += ["--only", ",".join(only)] if only else []
    argv += ["--params", str(params)] if params else []
    argv += ["--respawn"] if respawn else []
    up = Up(argv, log_dir=logs)
    try:
        if not up.wait_line(r"all nodes up", 120):
            pytest.fail(
                "mns up did not bring the graph up:\n" + "\n".join(up.lines) + up.node_logs()
            )
        yield up
    finally:
        up.stop()


def diagnostics_until(ros_node, want: dict[str, set[str]], timeout: float, until=None):
    """Latest /diagnostics values per node until every node of ``want`` reports its drop
    causes (or ``until(latest)`` holds)."""
    from diagnostic_msgs.msg import DiagnosticArray

    from mns_ros.ros.diagnostics import values_by_node

    latest: dict[str, dict[str, str]] = {}
    sub = ros_node.create_subscription(
        DiagnosticArray, "/diagnostics", lambda m: latest.update(values_by_node(m)), 50
    )

    def complete() -> bool:
        if until is not None:
            return until(latest)
        return all(
            all(f"dropped/{c}" in latest.get(n, {}) for c in causes) for n, causes in want.items()
        )

    wait_for(complete, timeout, node=ros_node)
    ros_node.destroy_subscription(sub)
    return latest


def client_of(ros_node, run, namespace: str = ""):
    """An MnsClient on the test's node, spun by the test's executor."""
    from mns_ros.client import MnsClient

    return MnsClient(
        namespace,
        node=ros_node,
        spin=lambda t: ros_node.executor_for_test.spin_once(timeout_sec=t),
        joint_names=run.encoding().joint_names,
    )


# --- the bag publisher's episodes, as a dataset would hold them --------------------------
JOINT_RANGE = np.array([[-1.0, 2.0]] * 16)
RETINA_RANGE = np.array([[0.0, 320.0], [0.0, 240.0]] * 20)


def serialize(msg) -> bytes:
    from rclpy.serialization import serialize_message

    return serialize_message(msg)


def expected_dataset_rows(seq: int, steps: int):
    q = np.array([episodes.joint_positions(seq, s) for s in range(steps)])
    lo, hi = JOINT_RANGE[:, 0], JOINT_RANGE[:, 1]
    motor = np.clip(2.0 * (q - lo) / (hi - lo) - 1.0, -1.0, 1.0).astype(np.float32)  # as F5
    visual = np.array(
        [[episodes.retina(seq, s, p) for s in range(steps)] for p in PERSPECTIVES],
        dtype=np.float32,
    )
    return motor, visual


def check_episode_dataset(ds, grasps_n: int, steps: int) -> None:
    assert list(ds.grasp) == [k % 3 for k in range(grasps_n)]
    assert list(ds.success) == [k % 2 == 0 for k in range(grasps_n)]
    assert list(ds.instance) == [k // 3 for k in range(grasps_n)]
    for k in range(grasps_n):
        motor, visual = expected_dataset_rows(k + 1, steps)
        np.testing.assert_allclose(ds.motor[k], motor, atol=1e-6)
        np.testing.assert_allclose(ds.visual[k], visual, atol=1e-6)
