"""``mns develop``: the mirror system develops live in the graph (mns_ros.client.develop).

From untrained maps, the robot performs N own grasps; F5, STSp, BAL and STSa learn from
each as it completes; every M grasps the demonstrator performs probe grasps the robot
only watches, and their recognition from the mirror code is the learning curve. Ends with
a run directory like any other, a learning-curve PNG and JSON, and the same grasps
learned offline beside it.

``mns develop --replay DEV_RUN --out DIR`` plays a development's bag into fresh learning
nodes started as it started them and checks that they learn the same weights, bit for
bit (exit 1 if a model differs)."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from ..argtypes import positive_float, positive_int
from ._errors import CliError

ORDER = 12


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "develop",
        help="learn F5, STSp, BAL and STSa live from the robot's own grasps",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--grasps",
        type=positive_int,
        default=300,
        metavar="N",
        help="own grasps the robot performs and learns from (default 300)",
    )
    p.add_argument(
        "--probe-every",
        type=positive_int,
        default=50,
        metavar="M",
        help="own grasps between probe rounds (default 50)",
    )
    p.add_argument(
        "--probe-instances",
        type=positive_int,
        default=1,
        metavar="K",
        help="held-out instances per grasp type in a probe round (default 1)",
    )
    p.add_argument("--out", metavar="RUN_DIR", required=True, help="the developed run (new)")
    p.add_argument("--record", metavar="BAG", help="the development's bag (default RUN_DIR/bag)")
    p.add_argument(
        "--run",
        metavar="RUN_DIR",
        help="the run whose map shapes, encoding and "
        "executive policy the development uses (default: the shipped run)",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed of the untrained weights and the placements (default 0)",
    )
    p.add_argument(
        "--no-offline", action="store_true", help="skip learning the same grasps offline beside it"
    )
    p.add_argument(
        "--replay",
        metavar="DEV_RUN",
        help="replay this development run's bag into learning nodes writing into --out, "
        "and compare their models with its own",
    )
    p.add_argument(
        "--rate",
        type=positive_float,
        default=2.0,
        help="playback rate of --replay (default 2)",
    )
    p.add_argument("--force", action="store_true", help="replace an existing RUN_DIR")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON line last")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import shutil

    from ..client.demo import DemoError
    from ..client.develop import DevelopOptions, develop
    from ..paths import shipped_run_dir
    from ..pipeline.rundir import RunDir, RunDirError

    out = Path(args.out)
    if args.replay:
        return replay(args, out)
    if out.exists() and any(out.iterdir()):
        if not args.force:
            raise CliError(f"--out {out}: exists and is not empty (--force replaces it)")
        if not (out / "run.json").exists():
            raise CliError(f"--out {out}: not empty and not a run directory; refusing to delete it")
        shutil.rmtree(out)
    if args.record and os.path.lexists(args.record):
        raise CliError(f"--record {args.record}: exists already; a bag is never written over")
    if args.probe_every > args.grasps:
        raise CliError(f"--probe-every {args.probe_every} is more than --grasps {args.grasps}")
    try:
        base = RunDir(args.run or shipped_run_dir()).validate()
    except RunDirError as exc:
        raise CliError(str(exc)) from None
    opt = DevelopOptions(
        base,
        out,
        args.grasps,
        args.probe_every,
        args.probe_instances,
        args.record,
        args.seed,
        not args.no_offline,
    )
    try:
        result = develop(opt, say=lambda line: print(line, flush=True))
    except DemoError as exc:
        raise CliError(str(exc), code=exc.code) from None
    print(f"\nthe developed run: {result['run']}; learning curve: {out / 'learning_curve.png'}")
    if args.json:
        print(json.dumps(result))
    return 0


def replay(args: argparse.Namespace, out: Path) -> int:
    from ..client.demo import DemoError
    from ..client.develop_replay import replay_development

    dev = Path(args.replay)
    if out.resolve() == dev.resolve():
        raise CliError("--out must not be the development run it replays")
    if out.exists() and any(out.iterdir()):
        raise CliError(f"--out {out}: exists and is not empty")
    try:
        result = replay_development(dev, out, args.rate, say=lambda line: print(line, flush=True))
    except DemoError as exc:
        raise CliError(str(exc), code=exc.code) from None
    for f, same in result["identical"].items():
        print(f"  {f:<14} {'identical' if same else 'DIFFERS'}")
    if result["lost"]:
        print(f"  messages lost on the way: {result['lost']}")
    same = all(result["identical"].values())
    verdict = "equal the development's, bit for bit" if same else "differ from the development's"
    print(f"{result['own_grasps']} own grasps replayed: the models {verdict}")
    if args.json:
        print(json.dumps(result))
    return 0 if same else 1
