"""Start the node graph as separate processes and stop it again - the engine of
``mns up``, ``mns demo``, ``mns bench graph`` and the graph tests. Every child is stopped
by its own PID; nothing else is touched."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from ..graph import NodeSpec
from .dds import loopback_env
from .procs import PARENT_ENV, stop

__all__ = [
    "Child",
    "GraphProcesses",
    "GraphStartError",
    "Respawns",
    "command",
    "default_log_dir",
    "others_running",
    "refuse_second_graph",
    "ros_args",
    "start_and_wait",
]


class GraphStartError(RuntimeError):
    """The graph did not come up: a node exited or did not appear in time, or another
    graph runs already."""


def _param_text(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def ros_args(
    spec: NodeSpec,
    params_file: str | None,
    overrides: Mapping[str, object] = {},
    namespace: str = "",
) -> list[str]:
    """The ``--ros-args`` of one node: its name (and namespace), the params file, then the
    values the graph fixes and the given ones."""
    args = ["--ros-args", "-r", f"__node:={spec.name}"]
    if namespace:
        args += ["-r", f"__ns:={namespace if namespace.startswith('/') else '/' + namespace}"]
    if params_file:
        args += ["--params-file", params_file]
    for key, value in {**spec.fixed, **overrides}.items():
        args += ["-p", f"{key}:={_param_text(value)}"]
    return args


def command(
    spec: NodeSpec,
    params_file: str | None,
    overrides: Mapping[str, object] = {},
    namespace: str = "",
) -> list[str]:
    """argv that runs one node with this interpreter (``python -m``, so no PATH is needed)."""
    return [
        sys.executable,
        "-m",
        "mns_ros.nodes",
        spec.executable,
        *ros_args(spec, params_file, overrides, namespace),
    ]


def default_log_dir(prefix: str = "mns_up") -> str:
    """A new folder for one start's node logs, under $ROS_LOG_DIR (else ~/.ros/log)."""
    base = os.environ.get("ROS_LOG_DIR") or os.path.join(os.path.expanduser("~"), ".ros", "log")
    return os.path.join(base, time.strftime(f"{prefix}-%Y%m%d-%H%M%S") + f"-{os.getpid()}")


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

    def died(self) -> str:
        """One line: how it ended and its last log line."""
        last = self.tail(3).strip().splitlines()
        why = last[-1] if last else "no output"
        return (
            f"node {self.spec.name} exited with status {self.proc.returncode}: {why} "
            f"(log: {self.log_path})"
        )


class GraphProcesses:
    """``start()`` every node of ``specs``, ``wait_ready()`` until each is in the ROS graph,
    ``dead()`` for children that died, ``stop()`` them all (reverse order). ``run_dir``
    goes to every node that loads a run; ``overrides`` are per-node parameter values."""

    def __init__(
        self,
        specs: Sequence[NodeSpec],
        log_dir: str,
        params_file: str | None,
        overrides: Mapping[str, Mapping[str, object]] | None = None,
        env: Mapping[str, str] | None = None,
        run_dir: str | None = None,
        namespace: str = "",
    ):
        self.specs = tuple(specs)
        self.log_dir = log_dir
        self.params_file = params_file
        self.namespace = namespace.strip("/")
        self.overrides = {s.name: {} for s in self.specs}
        for s in self.specs:
            if run_dir and s.loads_run:
                self.overrides[s.name]["run_dir"] = os.path.abspath(run_dir)
            self.overrides[s.name].update((overrides or {}).get(s.name, {}))
        self.env = dict(os.environ if env is None else env)
        self.children: list[Child] = []

    @property
    def names(self) -> list[str]:
        """The nodes' fully qualified names without the leading '/' (as /diagnostics names
        them): ``robot1/f5`` in namespace robot1."""
        return [f"{self.namespace}/{s.name}" if self.namespace else s.name for s in self.specs]

    def start(self) -> None:
        os.makedirs(self.log_dir, exist_ok=True)
        for spec in self.specs:
            self.start_one(spec)

    def start_one(self, spec: NodeSpec) -> Child:
        log_path = os.path.join(self.log_dir, f"{spec.name}.log")
        env = loopback_env(dict(self.env, PYTHONUNBUFFERED="1", RCUTILS_COLORIZED_OUTPUT="0"))
        env[PARENT_ENV] = str(os.getpid())  # the node exits with us, however we end
        argv = command(spec, self.params_file, self.overrides.get(spec.name, {}), self.namespace)
        with open(log_path, "a", buffering=1) as log:
            proc = subprocess.Popen(
                argv, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env
            )
        child = Child(spec, proc, log_path)
        self.children = [c for c in self.children if c.spec.name != spec.name] + [child]
        return child

    def child(self, name: str) -> Child:
        return next(c for c in self.children if c.spec.name == name)

    def dead(self) -> list[Child]:
        return [c for c in self.children if c.proc.poll() is not None]

    def wait_ready(self, node, timeout: float) -> list[str]:
        """Poll the graph (through ``node``) until every child's node is visible or a child
        dies; returns the names still missing (empty when all are up)."""
        ns = "/" + self.namespace if self.namespace else "/"
        want = {c.spec.name for c in self.children}
        deadline = time.monotonic() + timeout
        while True:
            seen = {n for n, space in node.get_node_names_and_namespaces() if space == ns}
            missing = sorted(want - seen)
            if not missing or self.dead() or time.monotonic() >= deadline:
                return missing
            time.sleep(0.05)

    def stop(self, names: Sequence[str] | None = None) -> None:
        for c in reversed(self.children):
            if names is None or c.spec.name in names:
                stop(c.proc)


def start_and_wait(graph: GraphProcesses, node, timeout: float) -> None:
    """Start every node of ``graph`` and wait until all are in the ROS graph (seen through
    ``node``); GraphStartError naming the node and its last log line otherwise. The caller
    stops the graph (``graph.stop()``) in every case."""
    graph.start()
    missing = graph.wait_ready(node, timeout)
    dead = graph.dead()
    if dead:
        raise GraphStartError(dead[0].died())
    if missing:
        raise GraphStartError(
            f"nodes not in the graph after {timeout:g} s: {', '.join(missing)} "
            f"(logs in {graph.log_dir})"
        )


def others_running(
    node, specs: Sequence[NodeSpec], namespace: str = "", wait: float = 1.5
) -> list[str]:
    """Names of ``specs`` already in the ROS graph in ``namespace`` (another graph on this
    domain), polled for up to ``wait`` seconds while discovery finds them (best effort)."""
    ns = "/" + namespace.strip("/") if namespace.strip("/") else "/"
    deadline = time.monotonic() + wait
    while True:
        seen = {n for n, space in node.get_node_names_and_namespaces() if space == ns}
        found = [s.name for s in specs if s.name in seen]
        if found or time.monotonic() >= deadline:
            return found
        time.sleep(0.05)


def refuse_second_graph(node, specs: Sequence[NodeSpec], namespace: str = "") -> None:
    """GraphStartError when nodes of ``specs`` already run in this namespace on this ROS
    domain: two graphs there would answer each other's grasps."""
    already = others_running(node, specs, namespace)
    if already:
        where = f"namespace /{namespace.strip('/')}" if namespace.strip("/") else "this ROS domain"
        raise GraphStartError(
            f"a graph is already running in {where} (nodes {', '.join(already)}); stop it, "
            f"attach to it (mns demo --attach) or use another namespace or ROS_DOMAIN_ID"
        )


class Respawns:
    """Bounded respawn, as launch_ros's ``respawn_max_retries`` and ``respawn_delay``: a
    node that exits is started again after ``delay`` seconds, at most ``max_retries``
    times (negative: without limit); then it is given up."""

    def __init__(self, max_retries: int = 3, delay: float = 1.0) -> None:
        if delay < 0:
            raise ValueError(f"respawn delay must be >= 0 s, got {delay:g}")
        self.max_retries = max_retries
        self.delay = delay
        self.retries: dict[str, int] = {}
        self.due: dict[str, float] = {}  # node -> when it is started again

    def refuse(self, child: Child) -> str | None:
        """Why ``child``, which exited, is not started again (None: it will be, once
        :meth:`ready` says so)."""
        name = child.spec.name
        if name in self.due:
            return None
        done = self.retries.get(name, 0)
        if 0 <= self.max_retries <= done:
            return f"given up after {done} restart{'s' * (done != 1)} (--respawn-max-retries)"
        self.retries[name] = done + 1
        self.due[name] = time.monotonic() + self.delay
        return None

    def ready(self, child: Child) -> bool:
        """True once ``child``'s delay has passed (it is then started again)."""
        name = child.spec.name
        if time.monotonic() < self.due.get(name, float("inf")):
            return False
        del self.due[name]
        return True
