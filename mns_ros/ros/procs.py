"""Child processes of ours: started with a known PID and stopped by that PID only
(SIGINT, then SIGTERM, then SIGKILL), so nothing else on the machine is touched."""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from typing import IO

# The launcher names itself to its children: a node started with it exits with it.
PARENT_ENV = "MNS_PARENT_PID"
_watching: list[int] = []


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


def exit_with_parent(environ: dict[str, str] | None = None) -> bool:
    """When ``$MNS_PARENT_PID`` names this process's parent, watch it from a daemon thread
    (a pidfd: the parent's end by any signal, SIGKILL included, wakes it at once) and
    send this process SIGTERM when it ends - the signal a node stops cleanly on. A parent
    already gone ends this process at once. Idempotent; False when no parent is named."""
    env = os.environ if environ is None else environ
    try:
        parent = int(env.get(PARENT_ENV, ""))
    except ValueError:
        return False
    if _watching:
        return True
    try:
        fd = os.pidfd_open(parent)
    except ProcessLookupError:
        os._exit(0)
    except (AttributeError, OSError):  # no pidfds here: poll the parent instead
        fd = None
    if os.getppid() != parent:  # it died before the watch began
        os._exit(0)
    _watching.append(parent)

    def watch() -> None:
        if fd is not None:
            select.select([fd], [], [])
        else:
            while os.getppid() == parent:
                time.sleep(0.2)
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()
    return True
