"""``mns imitate``: the robot imitates what it sees (mns_ros.client.imitate). The
demonstrator performs held-out grasps from each perspective; the robot reads the grasp
type from its mirror activity and performs that grasp itself. Per trial: what it was
shown, what it saw, the mirror code's overlap with the demonstrator's own motor code,
what it performed and whether it held; then imitation success per perspective."""

from __future__ import annotations

import argparse
import json

from ..argtypes import positive_float, positive_int
from ._errors import CliError

ORDER = 11


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "imitate",
        help="the robot imitates the demonstrator's grasps",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--run", metavar="RUN_DIR", help="trained (or developed) run; default: the shipped run"
    )
    p.add_argument(
        "--instances",
        type=positive_int,
        default=2,
        metavar="N",
        help="held-out instances per grasp type, each from every perspective (default 2)",
    )
    p.add_argument(
        "--perspectives",
        default="0,90,180,270",
        metavar="DEGS",
        help="comma-separated perspectives (default 0,90,180,270)",
    )
    p.add_argument(
        "--rate",
        type=positive_float,
        default=2.0,
        metavar="R",
        help="simulated seconds per wall second (default 2)",
    )
    p.add_argument("--attach", action="store_true", help="drive a graph already running")
    p.add_argument("--namespace", default="", metavar="NS", help="the graph's namespace")
    p.add_argument(
        "--timeout",
        type=positive_float,
        default=120.0,
        metavar="S",
        help="seconds one grasp may take (default 120)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as one JSON line last")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..client.demo import DemoError, graph_session
    from ..client.imitate import imitate, summary
    from ..paths import shipped_run_dir
    from ..pipeline.rundir import RunDir, RunDirError

    try:
        views = tuple(int(v) for v in args.perspectives.split(","))
    except ValueError:
        raise CliError(
            f"--perspectives {args.perspectives!r}: expected degrees like 0,90"
        ) from None
    if not all(0 <= v < 360 for v in views):
        raise CliError(f"--perspectives {args.perspectives}: each must be 0..359")
    try:
        rd = RunDir(args.run or shipped_run_dir()).validate()
    except RunDirError as exc:
        raise CliError(str(exc)) from None
    try:
        with graph_session(rd, args.attach, args.namespace, args.rate) as (client, _):
            print(
                f"mns imitate: run {rd.path}; the demonstrator shows, the robot imitates:",
                flush=True,
            )
            trials = imitate(
                client,
                rd,
                args.instances,
                views,
                args.timeout,
                say=lambda line: print(line, flush=True),
            )
    except DemoError as exc:
        raise CliError(str(exc), code=exc.code) from None
    if not trials:
        raise CliError(f"{rd.path}: no held-out instances to demonstrate")
    s = summary(trials)
    print("\nimitation (the grasp performed is the grasp shown, and it held) per perspective:")
    for v, share in s["imitation"].items():
        n = sum(1 for t in trials if str(t.perspective) == v)
        print(
            f"  {v:>3} deg  {share:.2f} of {n}  (seen right {s['seen_right'][v]:.2f}, "
            f"held {s['held'][v]:.2f})"
        )
    if args.json:
        print(json.dumps(s))
    return 0
