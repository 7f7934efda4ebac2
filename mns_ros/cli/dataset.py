"""``mns dataset generate|export|import|stats``: the grasp sequence dataset (thesis 5.1.1)."""

from __future__ import annotations

import argparse
import json
import os

from ..argtypes import positive_int
from ._errors import CliError
from ._progress import bars

ORDER = 25
DEFAULT_MODEL = os.path.join("data", "motor")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "dataset",
        help="generate, convert and summarise grasp datasets",
        description="Motor and visual grasp sequences: generate them with the trained arm, "
        "convert to and from CSV, print statistics.",
    )
    verbs = p.add_subparsers(dest="dataset_verb", metavar="VERB")
    verbs.required = True
    g = verbs.add_parser(
        "generate",
        help="record grasps of the trained arm",
        description="N grasps per type of random placements by the trained executive "
        "module, with four perspectives of each.",
    )
    g.add_argument(
        "--instances",
        type=positive_int,
        required=True,
        metavar="N",
        help="instances per grasp type",
    )
    g.add_argument("--out", required=True, metavar="FILE", help="dataset file (.npz) to write")
    g.add_argument("--seed", type=int, default=0, metavar="S", help="placement seed (default 0)")
    g.add_argument(
        "--model",
        default=None,
        metavar="DIR",
        help=f"motor model directory (default: the packaged {DEFAULT_MODEL})",
    )
    g.add_argument("--quiet", action="store_true", help="no progress bar")
    g.set_defaults(func=run_generate)
    e = verbs.add_parser(
        "export",
        help="write a dataset as CSV files",
        description="Write motor.csv, visual.csv, ranges.csv and meta.json into DIR.",
    )
    e.add_argument("file", metavar="FILE")
    e.add_argument("--csv", required=True, metavar="DIR")
    e.set_defaults(func=run_export)
    i = verbs.add_parser(
        "import",
        help="read CSV files into a dataset",
        description="Read motor.csv, visual.csv, ranges.csv (and meta.json) from DIR.",
    )
    i.add_argument("--csv", required=True, metavar="DIR")
    i.add_argument("--out", required=True, metavar="FILE")
    i.set_defaults(func=run_import)
    s = verbs.add_parser("stats", help="counts, lengths and diversity of a dataset")
    s.add_argument("file", metavar="FILE")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.set_defaults(func=run_stats)


def default_model() -> str:
    """The committed default motor model (repository data/motor)."""
    here = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    return os.path.join(here, DEFAULT_MODEL)


def _shown_path(path: str) -> str:
    rel = os.path.relpath(path)
    return rel if not rel.startswith("..") else os.path.abspath(path)


def _load(path: str):
    from ..data.dataset import GraspDataset
    from ..models.io import ModelFileError

    try:
        return GraspDataset.load(path)
    except ModelFileError as exc:
        raise CliError(str(exc)) from None


def run_generate(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from ..body import GRASPS
    from ..models.io import ModelFileError
    from ..motor.train import load_policy
    from ..pipeline.generate import generate

    model = args.model or default_model()
    try:
        policy = load_policy(model)
    except ModelFileError as exc:
        raise CliError(f"{exc} (train one with: mns motor train --out DIR)") from None
    with tqdm(
        total=args.instances * len(GRASPS),
        desc="grasps",
        unit="grasp",
        disable=not bars(args.quiet),
    ) as bar:
        ds = generate(
            policy,
            args.instances,
            args.seed,
            progress=bar,
            meta=dict(model=_shown_path(model), model_meta=policy.meta),
        )
    ds.save(args.out)
    rates = ", ".join(f"{g} {v:.2f}" for g, v in ds.meta["success_rate"].items())
    print(
        f"wrote {args.out}: {len(ds)} instances, steps {ds.lengths.min()}-{ds.lengths.max()}, "
        f"success {rates}"
    )
    return 0


def run_export(args: argparse.Namespace) -> int:
    from ..data.csv_io import export_csv

    ds = _load(args.file)
    export_csv(ds, args.csv)
    print(f"wrote {args.csv}/motor.csv, visual.csv, ranges.csv, meta.json ({len(ds)} sequences)")
    return 0


def run_import(args: argparse.Namespace) -> int:
    from ..data.csv_io import CsvFormatError, import_csv

    if not os.path.isdir(args.csv):
        raise CliError(f"--csv {args.csv}: no such directory")
    try:
        ds = import_csv(args.csv)
    except CsvFormatError as exc:
        raise CliError(str(exc)) from None
    except ValueError as exc:  # the container's own checks
        raise CliError(f"{args.csv}: {exc}") from None
    ds.save(args.out)
    print(f"wrote {args.out}: {len(ds)} instances")
    return 0


def run_stats(args: argparse.Namespace) -> int:
    from ..data.stats import dataset_stats, format_stats

    s = dataset_stats(_load(args.file))
    print(json.dumps(s) if args.json else format_stats(s))
    return 0
