"""``mns up``: start the node graph, each node its own process with the params file, say
where the logs go, keep it running (starting nodes again that exit, with ``--respawn``),
and stop them all on Ctrl-C, SIGTERM or SIGHUP; killed otherwise (SIGKILL), its nodes
exit by themselves (mns_ros.ros.procs.exit_with_parent)."""

from __future__ import annotations

import argparse
import os
import signal
import time

from ._errors import CliError

ORDER = 20


def register(sub: argparse._SubParsersAction) -> None:
    from ..graph import GRAPH

    names = ", ".join(s.name for s in GRAPH)
    p = sub.add_parser(
        "up",
        help="start the node graph (each node its own process)",
        description=f"Start {names} as separate processes; Ctrl-C or SIGTERM stops them all.",
    )
    p.add_argument(
        "--run",
        metavar="RUN_DIR",
        help="trained run directory the nodes load "
        "(default: the run_dir of the params file, i.e. the shipped run)",
    )
    p.add_argument(
        "--params",
        "--params-file",
        dest="params",
        metavar="FILE",
        help="parameters file (default: config/mns.yaml)",
    )
    p.add_argument("--only", metavar="NAMES", help="comma-separated node names to start")
    p.add_argument("--namespace", default="", metavar="NS", help="start the graph in namespace NS")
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
        help="start a node again when it exits (as launch_ros respawn); without it, a "
        "node that exits stops the whole graph with status 1",
    )
    p.add_argument(
        "--respawn-max-retries",
        type=int,
        default=3,
        metavar="N",
        help="with --respawn: restarts per node before the graph is stopped with status 1 "
        "(default 3; negative: no limit)",
    )
    p.add_argument(
        "--respawn-delay",
        type=float,
        default=1.0,
        metavar="S",
        help="with --respawn: seconds before a node that exited is started again (default 1)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..graph import select
    from ..params_file import ParamsFileError, check_params_file
    from ..paths import default_params_file
    from ..pipeline.rundir import RunDir, RunDirError
    from ..ros.cli_node import cli_node
    from ..ros.launcher import (
        GraphProcesses,
        GraphStartError,
        Respawns,
        default_log_dir,
        refuse_second_graph,
        start_and_wait,
    )

    if args.respawn_delay < 0:
        raise CliError(f"--respawn-delay must be >= 0, got {args.respawn_delay:g}")
    params = args.params or default_params_file()
    if not os.path.exists(params):
        raise CliError(f"parameters file {params} does not exist")
    try:
        check_params_file(params)
    except ParamsFileError as exc:
        raise CliError(str(exc)) from None
    try:
        specs = select(args.only.split(",") if args.only else None)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if args.run:
        try:
            RunDir(args.run).validate()
        except RunDirError as exc:
            raise CliError(str(exc)) from None
    else:
        _check_shipped_run(params, specs)
    log_dir = args.log_dir or default_log_dir()
    graph = GraphProcesses(specs, log_dir, params, run_dir=args.run, namespace=args.namespace)
    stopping = False

    def on_term(signum, frame):
        nonlocal stopping
        stopping = True

    old = {sig: signal.signal(sig, on_term) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        with cli_node("up") as node:
            try:
                refuse_second_graph(node, specs, args.namespace)
            except GraphStartError as exc:
                raise CliError(str(exc), code=1) from None
            where = f" in namespace /{graph.namespace}" if graph.namespace else ""
            print(f"mns up: {len(specs)} nodes{where}, params {params}")
            print(f"logs: {log_dir}/<node>.log", flush=True)
            try:
                start_and_wait(graph, node, args.ready_timeout)
            except GraphStartError as exc:
                raise CliError(str(exc), code=1) from None
            finally:
                for c in graph.children:
                    print(f"  {c.spec.name:<12} pid {c.proc.pid:<8} {c.log_path}", flush=True)
        print("all nodes up; Ctrl-C stops them", flush=True)
        started = time.monotonic()
        respawns = Respawns(args.respawn_max_retries, args.respawn_delay)
        while not stopping:
            for c in graph.dead():
                if not args.respawn:
                    raise CliError(c.died(), code=1)
                why = respawns.refuse(c)
                if why:
                    raise CliError(f"{c.died()}; {why}", code=1)
                if not respawns.ready(c):
                    continue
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
        for sig, handler in old.items():
            signal.signal(sig, handler)
        graph.stop()
        print("mns up: all nodes stopped", flush=True)
    return 0


def _check_shipped_run(params: str, specs) -> None:
    """Nodes whose run_dir is empty in the params file load the shipped run: say so at
    once if there is none, instead of seven nodes failing to start."""
    import yaml

    from ..paths import shipped_run_dir

    try:
        data = yaml.safe_load(open(params)) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise CliError(f"parameters file {params}: {exc}") from None
    empty = [s.name for s in specs if s.loads_run and not _value(data, s.name, "run_dir")]
    if empty and not os.path.isdir(shipped_run_dir()):
        raise CliError(
            f"no shipped run at {shipped_run_dir()} (the default run_dir of {', '.join(empty)}); "
            f"pass --run RUN_DIR, a directory made by `mns train --out`"
        )


def _value(data: dict, node: str, name: str):
    """A parameter's value in a params file's section for ``node`` (any key form)."""
    if not isinstance(data, dict):
        return None
    for key in (f"/{node}", node, f"/**/{node}", "/**"):
        section = data.get(key)
        if isinstance(section, dict):
            value = (section.get("ros__parameters") or {}).get(name)
            if value is not None:
                return value
    return None
