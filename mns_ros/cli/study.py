"""``mns study``: a profile trained and evaluated over several seeds, with baselines, unseen
perspectives, early recognition and STSa invariance, every figure a mean with a 95 %
t-interval (mns_ros.pipeline.study, docs/MIND.md "The study")."""

from __future__ import annotations

import argparse
import json
import sys

from ..argtypes import positive_int
from ._errors import CliError
from ._progress import bars

ORDER = 21


def register(sub: argparse._SubParsersAction) -> None:
    from ..pipeline.profiles import PROFILES

    p = sub.add_parser(
        "study",
        help="train and evaluate a profile over seeds, with baselines and intervals",
        description="Train the profile with seeds 0..N-1 (split, maps, BAL, STSa), measure the "
        "mirror pathway beside baselines on the same splits, leave-one-perspective-out, "
        "intermediate angles, early recognition and STSa invariance; write study.json, "
        "study.md and PNG figures into DIR. Resumable: seeds already in DIR/seeds are skipped.",
    )
    p.add_argument("--profile", choices=sorted(PROFILES), default="quick")
    p.add_argument("--seeds", type=positive_int, default=5, metavar="N", help="seeds 0..N-1")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--dataset", metavar="FILE", help="GraspDataset .npz (default: data/grasps.npz)")
    p.add_argument(
        "--final",
        action="store_true",
        help="also evaluate on the frozen test set (only once the settings are fixed)",
    )
    p.add_argument(
        "--angles",
        metavar="FILE",
        default=None,
        help="fresh grasps at eight angles (default: the packaged data/angles_7204.npz, "
        "recorded if missing; 'none' to skip)",
    )
    p.add_argument(
        "--demonstrator",
        metavar="FILE",
        default=None,
        help="the same fresh grasps by the demonstrator arm standing at each angle (default: "
        "the packaged data/angles_demonstrator_7204.npz, recorded if missing; 'none' to skip)",
    )
    p.add_argument(
        "--frozen",
        metavar="FILE",
        default=None,
        help="frozen test set (default: the packaged data/frozen_test_7203.npz, recorded if "
        "missing)",
    )
    p.add_argument("--instances", type=positive_int, default=10, metavar="N",
                   help="grasps per type when recording a view set (default 10)")  # fmt: skip
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", dest="overrides")
    p.add_argument("--json", action="store_true", help="print study.json as the last line")
    p.add_argument("--quiet", action="store_true", help="no progress or stage messages")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..models.io import ModelFileError
    from ..paths import default_dataset, share_path
    from ..pipeline import profiles
    from ..pipeline.sources import SourceError, from_file
    from ..pipeline.study import (
        ANGLES_FILE,
        ANGLES_SEED,
        DEMONSTRATOR_FILE,
        FROZEN_FILE,
        FROZEN_SEED,
        StudyError,
        ensure_view_set,
        run_study,
    )

    try:
        params = profiles.override(profiles.get(args.profile), args.overrides)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    progress = bars(args.quiet)
    say = (lambda m: None) if args.quiet else (lambda m: print(f"mns study: {m}", file=sys.stderr))
    out = Path(args.out)
    try:
        ds, source = from_file(args.dataset or default_dataset())
        angles = angles_sha = frozen = demonstrator = None
        if args.angles != "none":
            path = Path(args.angles or share_path(*ANGLES_FILE))
            if not path.exists():
                say(f"recording the intermediate-angle grasps into {path}")
            angles, angles_sha = ensure_view_set(path, args.instances, ANGLES_SEED, progress)
        if args.demonstrator != "none":
            path = Path(args.demonstrator or share_path(*DEMONSTRATOR_FILE))
            if not path.exists():
                say(f"recording the demonstrator arm's grasps at every angle into {path}")
            demonstrator, _ = ensure_view_set(
                path, args.instances, ANGLES_SEED, progress, demonstrator=True
            )
        if args.final:
            path = Path(args.frozen or share_path(*FROZEN_FILE))
            if not path.exists():
                say(f"recording the frozen test set into {path}")
            frozen, _ = ensure_view_set(path, args.instances, FROZEN_SEED, progress)
        study = run_study(
            ds,
            source["sha256"],
            args.profile,
            params,
            list(range(args.seeds)),
            out,
            final=args.final,
            angles=angles,
            angles_sha=angles_sha,
            frozen=frozen,
            demonstrator=demonstrator,
            progress=progress,
            say=say,
        )
    except (StudyError, SourceError, ModelFileError, ValueError) as exc:
        raise CliError(str(exc)) from None
    say(f"wrote {out / 'study.json'}, {out / 'study.md'} and figures")
    if args.json:
        print(json.dumps(study))
    return 0
