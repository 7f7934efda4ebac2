"""Child processes of ours: started with a known PID and stopped by that PID only
(SIGINT, then SIGTERM, then SIGKILL), so nothing else on the machine is touched."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Sequence
from typing import IO


def start_python(
    module_args: Sequence[str], log: IO | None = None, env: dict[str, str] | None = None
) -> subprocess.Popen:
    """Run ``python -m <module_args...>`` with this interpreter (the venv's: the ROS wheels'
    bootstrapper sets the library path when it starts)."""
    return subprocess.Popen(
        [sys.executable, "-m", *module_args],
        stdout=log if log is not None else subprocess.DEVNULL,
        stderr=subprocess.STDOUT if log is not None else subprocess.DEVNULL,
        stdin=subprocess.DEVNULL,
        env=env if env is not None else os.environ.copy(),
    )


def stop(proc: subprocess.Popen, grace_s: float = 5.0) -> int | None:
    """Stop one child we started: SIGINT (rclpy shuts down cleanly and removes its shared
    memory files), then SIGTERM, then SIGKILL. Returns its exit status."""
    for sig, wait_s in (
        (signal.SIGINT, grace_s),
        (signal.SIGTERM, grace_s),
        (signal.SIGKILL, grace_s),
    ):
        if proc.poll() is not None:
            break
        try:
            os.kill(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(timeout=wait_s)
        except subprocess.TimeoutExpired:
            continue
    return proc.poll()
