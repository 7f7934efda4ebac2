"""``mns train``: levels 2-4 of the model from a grasp dataset (or level 1 first) into a run
directory the live nodes load (mns_ros.pipeline.train, docs/MIND.md)."""

from __future__ import annotations

import argparse
import sys

from ._errors import CliError
from ._progress import bars

ORDER = 20


def register(sub: argparse._SubParsersAction) -> None:
    from ..pipeline.profiles import PROFILES

    p = sub.add_parser(
        "train",
        help="train F5, STSp, BAL and STSa (levels 2-4) into a run directory",
        description="Train the F5 and STSp MSOMs, the PF BAL nets (phases 1 and 2) and STSa on "
        "a grasp dataset, hold out a share of the instances, evaluate on both splits and write a "
        "report. Without --dataset/--csv the robot first learns its grasps and records the "
        "dataset (level 1).",
    )
    p.add_argument(
        "--profile",
        choices=sorted(PROFILES),
        default="quick",
        help="parameter set: 'thesis' (Table 5.1/5.2, BAL 1200+3600 epochs, 50 nets), "
        "'faithful' (the thesis's model at quick's cost) or 'quick' (faithful plus "
        "named improvements, docs/MIND.md; default)",
    )
    src = p.add_mutually_exclusive_group()
    src.add_argument("--dataset", metavar="FILE", help="a GraspDataset .npz (mns dataset generate)")
    src.add_argument(
        "--csv", metavar="DIR", help="a dataset exported as CSV (mns dataset import format)"
    )
    src.add_argument(
        "--from-bag",
        nargs="+",
        metavar="BAG",
        dest="bags",
        help="rosbag2 bags of the robot's own grasps (mns record)",
    )
    p.add_argument(
        "--encoding",
        metavar="RUN_DIR",
        default=None,
        help="with --from-bag: the run the graph ran on while recording: its encoding.json "
        "rescales the joint states, its eye and executive policy come along "
        "(default: runs/default)",
    )
    p.add_argument("--out", metavar="RUN_DIR", required=True, help="run directory to create")
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        metavar="S",
        help="seed of the split and every model (default 0)",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        dest="overrides",
        help="override one profile parameter, e.g. --set bal.nets=4 (repeatable)",
    )
    p.add_argument("--force", action="store_true", help="replace an existing run directory")
    p.add_argument("--no-report", action="store_true", help="skip the PNG/Markdown report")
    p.add_argument("--quiet", action="store_true", help="no progress bars or stage messages")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..bags.dataset import adopt_policy, source_from_bags
    from ..models.io import ModelFileError
    from ..paths import shipped_run_dir
    from ..pipeline import profiles
    from ..pipeline.rundir import RunDir
    from ..pipeline.sources import SourceError, load_source
    from ..pipeline.train import TrainError, command_line, run_dir_for, train_run

    if args.encoding is not None and not args.bags:
        raise CliError("--encoding goes with --from-bag only")
    try:
        params = profiles.override(profiles.get(args.profile), args.overrides)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    log = (
        (lambda msg: None)
        if args.quiet
        else (lambda msg: print(f"mns train: {msg}", file=sys.stderr, flush=True))
    )
    out = Path(args.out)
    try:
        with run_dir_for(out, args.force) as work:  # the old run stays until the new is done
            if args.bags:
                dataset, source = source_from_bags(args.bags, args.encoding or shipped_run_dir())
            else:  # without a dataset, level 1 writes into the run directory first
                dataset, source = load_source(
                    args.dataset,
                    args.csv,
                    out=work,
                    params=params,
                    seed=args.seed,
                    progress=bars(args.quiet),
                    log=log,
                )
            train_run(
                dataset,
                work,
                params,
                args.seed,
                command=command_line(),
                source=source,
                profile=args.profile,
                progress=bars(args.quiet),
                log=log,
                report=not args.no_report,
                prepared=True,
            )
            if args.bags:
                copied = adopt_policy(source, work)
                if copied is not None:
                    log(f"the recording run's executive policy is the run's: {copied}")
        rd = RunDir(out)
    except (ModelFileError, SourceError, TrainError) as exc:
        raise CliError(str(exc)) from None
    m = rd.metrics()
    rec = m["mirror"].get("heldout", {}).get("all", {}).get("recognition")
    b = m["bal"]
    print(
        f"{rd.path}: BAL phase 1 patSucc F {b['phase1']['F']['pat_succ']['mean']:.3f} "
        f"B {b['phase1']['B']['pat_succ']['mean']:.3f}, phase 2 B "
        f"{b['phase2']['B']['pat_succ']['mean']:.3f}"
        + (f"; held-out recognition from mirror activity {rec:.3f}" if rec is not None else "")
    )
    return 0
