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
    p = sub.add_parser("up", help="start the node graph (each node its own process)",
                       description="Start arm_sim, cacla_motor, camera, f5, stsp, bal_pf and stsa "
                                   "as separate processes; Ctrl-C or SIGTERM stops them all.")
    p.add_argument("--run", metavar="RUN_DIR", help="trained run directory the nodes load "
                   "(default: the run_dir of the params file, i.e. the shipped run)")
    p.add_argument("--params", metavar="FILE", help="parameters file (default: config/mns.yaml)")
    p.add_argument("--only", metavar="NAMES", help="comma-separated node names to start")
    p.add_argument("--log-dir", metavar="DIR", help="where each node's log goes "
                   "(default: $ROS_LOG_DIR or ~/.ros/log, in a folder per start)")
    p.add_argument("--ready-timeout", type=float, default=60.0, metavar="S",
                   help="seconds for every node to appear in the graph (default 60)")
    p.add_argument("--duration", type=float, metavar="S", help="stop after S seconds")
    p.set_defaults(func=run)


def default_log_dir() -> str:
    base = os.environ.get("ROS_LOG_DIR") or os.path.join(os.path.expanduser("~"), ".ros", "log")
    return os.path.join(base, time.strftime("mns_up-%Y%m%d-%H%M%S") + f"-{os.getpid()}")


def run(args: argparse.Namespace) -> int:
    from ..nodes.graph import default_params_file, select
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
        overrides = {s.name: {"run_dir": os.path.abspath(args.run)} for s in specs}
    log_dir = args.log_dir or default_log_dir()
    graph = GraphProcesses(specs, log_dir, params, overrides)
    stopping = False

    def on_term(signum, frame):
        nonlocal stopping
        stopping = True

    old = signal.signal(signal.SIGTERM, on_term)
    try:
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
            raise CliError(f"nodes not in the graph after {args.ready_timeout:g} s: {', '.join(missing)} "
                           f"(see their logs in {log_dir})", code=1)
        print("all nodes up; Ctrl-C stops them", flush=True)
        started = time.monotonic()
        while not stopping:
            if graph.dead():
                raise CliError(_died(graph), code=1)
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


def _died(graph) -> str:
    c = graph.dead()[0]
    last = c.tail(3).strip().splitlines()
    why = last[-1] if last else "no output"
    return f"node {c.spec.name} exited with status {c.proc.returncode}: {why} (log: {c.log_path})"
