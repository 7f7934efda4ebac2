"""``mns up``: start the node graph, each node its own process with the params file, say
where the logs go, and stop them all on Ctrl-C or SIGTERM."""

from __future__ import annotations

import argparse
import os
import signal
import time

from ._errors import CliError

ORDER = 20


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "up",
        help="start the node graph (each node its own process)",
        description="Start arm_sim, cacla_motor, camera, f5, stsp, bal_pf and stsa "
        "as separate processes; Ctrl-C or SIGTERM stops them all.",
    )
    p.add_argument(
        "--run",
        metavar="RUN_DIR",
        help="trained run directory the nodes load "
        "(default: the run_dir of the params file, i.e. the shipped run)",
    )
    p.add_argument("--params", metavar="FILE", help="parameters file (default: config/mns.yaml)")
    p.add_argument("--only", metavar="NAMES", help="comma-separated node names to start")
    p.add_argument(
        "--log-dir",
        metavar="DIR",
        help="where each node's log goes "
        "(default: $ROS_LOG_DIR or ~/.ros/log, in a folder per start)",
    )
    p.add_argument(
        "--ready-timeout",
        type=float,
        default=60.0,
        metavar="S",
        help="seconds for every node to appear in the graph (default 60)",
    )
    p.add_argument("--duration", type=float, metavar="S", help="stop after S seconds")
    p.add_argument(
        "--respawn",
        action="store_true",
        help="start a node again when it exits (as launch_ros respawn); without it, a node "
        "that exits stops the whole graph with status 1",
    )
    p.set_defaults(func=run)


def default_log_dir() -> str:
    base = os.environ.get("ROS_LOG_DIR") or os.path.join(os.path.expanduser("~"), ".ros", "log")
    return os.path.join(base, time.strftime("mns_up-%Y%m%d-%H%M%S") + f"-{os.getpid()}")


def run(args: argparse.Namespace) -> int:
    from ..nodes.graph import RUN_DIR_NODES, default_params_file, select
    from ..ros.cli_node import cli_node
    from ..ros.launcher import GraphProcesses

    params = args.params or default_params_file()
    if not os.path.exists(params):
        raise CliError(f"parameters file {params} does not exist")
    try:
        specs = select(args.only.split(",") if args.only else None)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    overrides = {}
    if args.run:
        from ..pipeline.rundir import RunDir, RunDirError

        try:
            RunDir(args.run).validate()
        except RunDirError as exc:
            raise CliError(str(exc)) from None
        overrides = {
            s.name: {"run_dir": os.path.abspath(args.run)} for s in specs if s.name in RUN_DIR_NODES
        }
    else:
        _check_shipped_run(params, specs)
    log_dir = args.log_dir or default_log_dir()
    graph = GraphProcesses(specs, log_dir, params, overrides)
    stopping = False

    def on_term(signum, frame):
        nonlocal stopping
        stopping = True

    old = signal.signal(signal.SIGTERM, on_term)
    try:
        with cli_node("up") as node:
            refuse_second_graph(node, specs)
        graph.start()
        print(f"mns up: {len(graph.children)} nodes, params {params}")
        print(f"logs: {log_dir}/<node>.log")
        for c in graph.children:
            print(f"  {c.spec.name:<12} pid {c.proc.pid:<8} {c.log_path}")
        with cli_node("up") as node:
            missing = graph.wait_ready(node, args.ready_timeout)
        if graph.dead():
            raise CliError(_died(graph), code=1)
        if missing:
            raise CliError(
                f"nodes not in the graph after {args.ready_timeout:g} s: {', '.join(missing)} "
                f"(see their logs in {log_dir})",
                code=1,
            )
        print("all nodes up; Ctrl-C stops them", flush=True)
        started = time.monotonic()
        respawns = Respawns()
        while not stopping:
            if graph.dead():
                if not args.respawn:
                    raise CliError(_died(graph), code=1)
                for c in graph.dead():
                    why = respawns.refuse(c)
                    if why:
                        raise CliError(f"{_died(graph, c)}; {why}", code=1)
                    new = graph.start_one(c.spec)
                    print(
                        f"node {c.spec.name} exited with status {c.proc.returncode}; started again: "
                        f"pid {new.proc.pid}",
                        flush=True,
                    )
            if args.duration is not None and time.monotonic() - started >= args.duration:
                break
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, old)
        graph.stop()
        print("mns up: all nodes stopped", flush=True)
    return 0


def _check_shipped_run(params: str, specs) -> None:
    """Nodes whose run_dir is empty in the params file load the shipped run: say so at
    once if there is none, instead of seven nodes failing to start."""
    import yaml

    from ..nodes._common import shipped_run_dir
    from ..nodes.graph import RUN_DIR_NODES

    try:
        data = yaml.safe_load(open(params)) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise CliError(f"parameters file {params}: {exc}") from None
    empty = [
        s.name
        for s in specs
        if s.name in RUN_DIR_NODES
        and not ((data.get(f"/{s.name}") or {}).get("ros__parameters") or {}).get("run_dir")
    ]
    if empty and not os.path.isdir(shipped_run_dir()):
        raise CliError(
            f"no shipped run at {shipped_run_dir()} (the default run_dir of {', '.join(empty)}); "
            f"pass --run RUN_DIR, a directory made by `mns train --out`"
        )


class Respawns:
    """Respawn bookkeeping: a node that keeps dying right after its start is given up."""

    QUICK_S = 5.0  # a death this soon after the start counts as a failed start
    LIMIT = 3  # failed starts in a row

    def __init__(self) -> None:
        self.started: dict[str, float] = {}
        self.failed: dict[str, int] = {}

    def refuse(self, child) -> str | None:
        name = child.spec.name
        now = time.monotonic()
        quick = now - self.started.get(name, -1e9) < self.QUICK_S
        self.failed[name] = self.failed.get(name, 0) + 1 if quick else 0
        self.started[name] = now
        if self.failed[name] >= self.LIMIT:
            return f"it failed {self.LIMIT} times within {self.QUICK_S:g} s of starting; not starting it again"
        return None


def _died(graph, c=None) -> str:
    c = c or graph.dead()[0]
    last = c.tail(3).strip().splitlines()
    why = last[-1] if last else "no output"
    return f"node {c.spec.name} exited with status {c.proc.returncode}: {why} (log: {c.log_path})"


def refuse_second_graph(node, specs) -> None:
    """CliError (exit 1) when nodes of ``specs`` already run on this ROS domain: two graphs
    on one domain would answer each other's grasps."""
    from ..ros.launcher import others_running

    already = others_running(node, specs)
    if already:
        raise CliError(
            f"a graph is already running on this ROS domain (nodes {', '.join(already)}); "
            f"stop it or set another ROS_DOMAIN_ID",
            code=1,
        )
