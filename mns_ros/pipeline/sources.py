"""Where ``mns train`` gets its grasp dataset: a GraspDataset file, a CSV export (read by
mns_ros.data.csv_io, the project's one CSV format), or level 1 itself - the robot learns
its grasps and records them (mns_ros.pipeline.level1). Bags of the robot's own grasps are
the fourth source (mns_ros.bags.dataset.source_from_bags, a layer above)."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..data import csv_io
from ..data.dataset import GraspDataset
from ..files import dir_sha256, file_sha256
from ..models.io import ModelFileError
from .level1 import generate_dataset


class SourceError(ValueError):
    """The dataset source cannot be used (the message names it and why)."""


def from_file(path: str) -> tuple[GraspDataset, dict[str, Any]]:

    p = Path(path)
    if not p.is_file():
        raise SourceError(f"--dataset {path}: no such file")
    try:
        ds = GraspDataset.load(str(p))
    except ModelFileError as exc:
        raise SourceError(f"--dataset {exc}") from None
    return ds, {"kind": "file", "path": os.path.abspath(p), "sha256": file_sha256(p)}


def from_csv(path: str) -> tuple[GraspDataset, dict[str, Any]]:
    p = Path(path)
    if not p.is_dir():
        raise SourceError(f"--csv {path}: no such directory")
    try:
        ds = csv_io.import_csv(str(p))
    except csv_io.CsvFormatError as exc:  # names file and line already
        raise SourceError(f"--csv {exc}") from None
    except (ValueError, OSError) as exc:  # the dataset container's own checks
        raise SourceError(f"--csv {path}: {exc}") from None
    return ds, {"kind": "csv", "path": os.path.abspath(p), "sha256": dir_sha256(p)}


def load_source(
    dataset: str | None,
    csv: str | None,
    *,
    out: Path,
    params: dict[str, Any],
    seed: int,
    progress: bool,
    log: Callable[[str], None],
) -> tuple[GraspDataset, dict]:
    """(dataset, source description for run.json). Without a file or CSV directory,
    level 1 runs into ``out`` (which must have been prepared: train.prepare_out). Bags are
    a source too: mns_ros.bags.dataset.source_from_bags."""
    if dataset is not None:
        return from_file(dataset)
    if csv is not None:
        return from_csv(csv)
    return generate_dataset(out=out, params=params, seed=seed, progress=progress, log=log)
