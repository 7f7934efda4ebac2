"""``mns demo``: the main job on embedded defaults (mns_ros.client.demo does the work).

The graph comes up with the shipped run (or one trained afresh, ``--retrain``, or any
``--run``), the robot performs each grasp itself, then watches the demonstrator perform
held-out grasps from 0, 90, 180 and 270 degrees, live; it ends with recognition accuracy
per perspective and a picture of every final mirror code. Exit 0 only if the graph ran
end to end (every grasp gave its final mirror code and recognitions, no node died).
``--attach`` drives a graph someone else started (``mns up``, ``ros2 launch``).

With ``--record BAG`` the graph's topics go into a rosbag2 bag from before the first grasp
to after the last; the bag is finished at the end, on Ctrl-C and on SIGTERM. Such a bag
replays into a graph without the simulator (docs/BAGS.md) and trains a run (``mns train
--from-bag``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

from ._errors import CliError

ORDER = 10


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "demo",
        help="run the main job on embedded defaults",
        description="Bring up the graph, let the robot grasp, let it watch the demonstrator "
        "grasp from four perspectives and show mirror activity live.",
    )
    p.add_argument(
        "--run", metavar="RUN_DIR", help="trained run to load (default: the shipped run)"
    )
    p.add_argument(
        "--retrain",
        action="store_true",
        help="train a run afresh with `mns train --profile quick` and use it",
    )
    p.add_argument(
        "--retrain-out",
        metavar="DIR",
        help="where --retrain writes its run "
        "(default: a new folder in the system's temporary directory)",
    )
    p.add_argument(
        "--own",
        type=int,
        default=1,
        metavar="N",
        help="the robot's own grasps per type, before it watches (default 1)",
    )
    p.add_argument(
        "--instances",
        type=int,
        default=2,
        metavar="N",
        help="held-out instances per grasp type the demonstrator performs, each from "
        "all four perspectives (default 2; 0 = every held-out instance)",
    )
    p.add_argument(
        "--rate",
        type=float,
        default=2.0,
        metavar="R",
        help="simulated seconds per wall second (default 2; 1 = real time)",
    )
    p.add_argument(
        "--attach",
        action="store_true",
        help="drive a graph already running (mns up, ros2 launch) instead of "
        "starting one; --rate and --log-dir then do not apply",
    )
    p.add_argument(
        "--namespace", default="", metavar="NS", help="the graph's namespace (default: none)"
    )
    p.add_argument(
        "--log-dir",
        metavar="DIR",
        help="node logs (default: $ROS_LOG_DIR or ~/.ros/log, a folder per demo)",
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=120.0,
        metavar="S",
        help="seconds one grasp may take before the demo gives up (default 120)",
    )
    p.add_argument(
        "--record",
        metavar="BAG",
        help="record the graph's topics during the grasps "
        "into this new rosbag2 bag (docs/BAGS.md lists the topics)",
    )
    p.add_argument(
        "-s",
        "--storage",
        choices=("mcap", "sqlite3"),
        default=None,
        help="with --record: the bag's storage format (default mcap)",
    )
    p.add_argument(
        "--imitate",
        type=int,
        default=0,
        metavar="N",
        help="then the robot imitates N held-out demonstrations per grasp type from "
        "every perspective (default 0: no imitation section)",
    )
    p.add_argument("--json", action="store_true", help="print the results as one JSON line last")
    p.add_argument(
        "--figure",
        metavar="PNG",
        help="where the picture of the codes goes (default: mirror_codes.png in the log folder)",
    )
    p.set_defaults(func=run)


def _check_args(args) -> None:
    if args.imitate < 0:
        raise CliError(f"--imitate must be >= 0, got {args.imitate}")
    if args.instances < 0:
        raise CliError(f"--instances must be >= 0, got {args.instances}")
    if args.own < 0:
        raise CliError(f"--own must be >= 0, got {args.own}")
    if args.storage and not args.record:
        raise CliError("--storage needs --record BAG")
    if args.record:
        if os.path.lexists(args.record):
            raise CliError(f"--record {args.record}: exists already; a bag is never written over")
        parent = os.path.dirname(os.path.abspath(args.record))
        if not os.path.isdir(parent):
            raise CliError(f"--record {args.record}: no directory {parent} to create the bag in")
    if not 0.0 < args.rate <= 1000.0:
        raise CliError(f"--rate must be in (0, 1000], got {args.rate:g}")
    if args.run and args.retrain:
        raise CliError("--run and --retrain exclude each other")
    if args.timeout <= 0:
        raise CliError(f"--timeout must be > 0, got {args.timeout:g}")


def _retrain(args) -> str:
    out = args.retrain_out or os.path.join(tempfile.mkdtemp(prefix="mns_demo-"), "run")
    mns = os.path.join(os.path.dirname(sys.executable), "mns")
    cmd = [
        mns if os.path.exists(mns) else "mns",
        "train",
        "--profile",
        "quick",
        "--out",
        out,
        "--force",
    ]
    print(f"mns demo: training afresh: {' '.join(cmd[1:])}", flush=True)
    status = subprocess.call(cmd)
    if status != 0:
        raise CliError(f"`mns train --profile quick` failed (exit status {status})", code=1)
    return out


def _run_dir(args):
    from ..paths import shipped_run_dir
    from ..pipeline.rundir import RunDir, RunDirError

    if args.retrain:
        path = _retrain(args)
    elif args.run:
        path = args.run
    else:
        path = shipped_run_dir()
        if not os.path.isdir(path):
            raise CliError(
                f"no shipped run at {path}; `mns demo --retrain` trains one (quick "
                f"profile), or pass --run RUN_DIR"
            )
    try:
        return RunDir(os.path.abspath(path)).validate()
    except RunDirError as exc:
        raise CliError(str(exc)) from None


def run(args: argparse.Namespace) -> int:
    from ..client.demo import DemoError, DemoOptions, accuracy, run_demo, summary

    _check_args(args)
    opt = DemoOptions(
        run=_run_dir(args),
        own=args.own,
        instances=args.instances,
        rate=args.rate,
        timeout=args.timeout,
        log_dir=args.log_dir,
        record=args.record,
        storage=args.storage or "mcap",
        figure=args.figure,
        attach=args.attach,
        namespace=args.namespace,
        imitate=args.imitate,
    )
    try:
        out = run_demo(opt, say=lambda line: print(line, flush=True))
    except DemoError as exc:
        raise CliError(str(exc), code=exc.code) from None
    if out.interrupted:
        print("\nmns demo: interrupted", flush=True)
        if out.recorded is not None:
            print(out.recorded["line"], flush=True)
        for failure in out.failures:
            print(f"mns demo: {failure}", flush=True)
        return 130
    print(
        "\nrecognition of the grasp type from the mirror code (F5 evoked by sight) and from STSa:"
    )
    print(summary(out.rows))
    if out.picture:
        print(f"\nthe codes as a picture: {out.picture}")
    if out.recorded is not None:
        print(f"\n{out.recorded['line']}")
    if out.imitation is not None:
        shares = "  ".join(f"{v}: {s:.2f}" for v, s in out.imitation["imitation"].items())
        print(f"\nimitation per perspective (grasp shown = grasp performed, and held): {shares}")
    if out.first_mirror_s is not None:
        print(
            f"\nfirst mirror activity {out.first_mirror_s:.1f} s after the demo started; "
            f"whole demo {out.seconds:.0f} s"
        )
    if args.json:
        bag = (
            None if out.recorded is None else {k: v for k, v in out.recorded.items() if k != "line"}
        )
        print(
            json.dumps(
                {
                    "run": str(opt.run.path),
                    "grasps": out.rows,
                    "accuracy": accuracy(out.rows),
                    "first_mirror_s": out.first_mirror_s,
                    "failures": out.failures,
                    "imitation": out.imitation,
                    "bag": bag,
                }
            )
        )
    if out.failures:
        raise CliError("the graph did not run end to end: " + "; ".join(out.failures[:3]), code=1)
    return 0
