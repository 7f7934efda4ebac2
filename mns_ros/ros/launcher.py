"""Start the node graph as separate processes and stop it again - the engine of
``mns up``, ``mns demo``, ``mns bench graph`` and the graph tests. Every child is stopped
by its own PID; nothing else is touched."""

from __future__ import annotations

import os
import subprocess
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from ..nodes.graph import NodeSpec, command
from .procs import stop


@dataclass
class Child:
    spec: NodeSpec
    proc: subprocess.Popen
    log_path: str

    def tail(self, lines: int = 8) -> str:
        try:
            with open(self.log_path, errors="replace") as f:
                return "".join(f.readlines()[-lines:])
        except OSError:
            return ""


class GraphProcesses:
    """``start()`` every node of ``specs``, ``wait_ready()`` until each is in the ROS graph,
    ``check()`` for children that died, ``stop()`` them all (reverse order)."""

    def __init__(
        self,
        specs: Sequence[NodeSpec],
        log_dir: str,
        params_file: str | None,
        overrides: Mapping[str, Mapping[str, object]] | None = None,
        env: Mapping[str, str] | None = None,
    ):
        self.specs = tuple(specs)
        self.log_dir = log_dir
        self.params_file = params_file
        self.overrides = dict(overrides or {})
        self.env = dict(os.environ if env is None else env)
        self.children: list[Child] = []

    def start(self) -> None:
        os.makedirs(self.log_dir, exist_ok=True)
        for spec in self.specs:
            self.start_one(spec)

    def start_one(self, spec: NodeSpec) -> Child:
        log_path = os.path.join(self.log_dir, f"{spec.name}.log")
        log = open(log_path, "a", buffering=1)
        env = dict(self.env, PYTHONUNBUFFERED="1", RCUTILS_COLORIZED_OUTPUT="0")
        proc = subprocess.Popen(
            command(spec, self.params_file, self.overrides.get(spec.name, {})),
            stdout=log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env=env,
        )
        log.close()
        child = Child(spec, proc, log_path)
        self.children = [c for c in self.children if c.spec.name != spec.name] + [child]
        return child

    def child(self, name: str) -> Child:
        return next(c for c in self.children if c.spec.name == name)

    def dead(self) -> list[Child]:
        return [c for c in self.children if c.proc.poll() is not None]

    def wait_ready(self, node, timeout: float) -> list[str]:
        """Poll the graph (through ``node``) until every child's node name is visible or
        a child dies; returns the names still missing (empty when all are up)."""
        want = {c.spec.name for c in self.children}
        deadline = time.monotonic() + timeout
        while True:
            seen = set(node.get_node_names())
            missing = sorted(want - seen)
            if not missing or self.dead() or time.monotonic() >= deadline:
                return missing
            time.sleep(0.05)

    def stop(self, names: Sequence[str] | None = None) -> None:
        for c in reversed(self.children):
            if names is None or c.spec.name in names:
                stop(c.proc)


class GraphStartError(RuntimeError):
    """The graph did not come up: a node exited or did not appear in time."""


def others_running(node, specs: Sequence[NodeSpec], wait: float = 1.5) -> list[str]:
    """Names of ``specs`` already in the ROS graph (another graph on this domain), polled
    for up to ``wait`` seconds while discovery finds them (best effort)."""
    deadline = time.monotonic() + wait
    while True:
        seen = set(node.get_node_names())
        found = [s.name for s in specs if s.name in seen]
        if found or time.monotonic() >= deadline:
            return found
        time.sleep(0.05)


def start_and_wait(graph: GraphProcesses, node, timeout: float) -> None:
    """Start every node of ``graph`` and wait until all are in the ROS graph (seen through
    ``node``); GraphStartError naming the node and its last log line otherwise. The caller
    stops the graph (``graph.stop()``) in every case."""
    graph.start()
    missing = graph.wait_ready(node, timeout)
    dead = graph.dead()
    if dead:
        c = dead[0]
        last = c.tail(3).strip().splitlines()
        raise GraphStartError(
            f"node {c.spec.name} exited with status {c.proc.returncode}: "
            f"{last[-1] if last else 'no output'} (log: {c.log_path})"
        )
    if missing:
        raise GraphStartError(
            f"nodes not in the graph after {timeout:g} s: {', '.join(missing)} "
            f"(logs in {graph.log_dir})"
        )
