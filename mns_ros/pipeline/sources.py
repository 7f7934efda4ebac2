"""Where ``mns train`` gets its grasp dataset: a GraspDataset file, a CSV export (read by
the body's mns_ros.data.csv_io, the project's one CSV format), bags of the robot's own
grasps (mns_ros.bags), or level 1 itself - the robot learns its grasps and records them
(mns_ros.pipeline.level1)."""

from __future__ import annotations

import hashlib
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..data.dataset import GraspDataset
from ..models.io import ModelFileError


class SourceError(ValueError):
    """The dataset source cannot be used (the message names it and why)."""


def dir_sha256(path: Path) -> str:
    """sha256 over the relative names and contents of every file under ``path``."""
    h = hashlib.sha256()
    for p in sorted(q for q in path.rglob("*") if q.is_file()):
        h.update(str(p.relative_to(path)).encode() + b"\0")
        h.update(p.read_bytes())
    return h.hexdigest()


def from_file(path: str) -> tuple[GraspDataset, dict[str, Any]]:
    from .train import file_sha256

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
        from ..data import csv_io
    except ImportError:
        raise SourceError(
            "--csv: this build has no CSV reader (mns_ros.data.csv_io, the body's "
            "`mns dataset import` format); pass --dataset FILE"
        ) from None
    try:
        ds = csv_io.import_csv(str(p))
    except csv_io.CsvFormatError as exc:  # names file and line already
        raise SourceError(f"--csv {exc}") from None
    except (ValueError, OSError) as exc:  # the dataset container's own checks
        raise SourceError(f"--csv {path}: {exc}") from None
    return ds, {"kind": "csv", "path": os.path.abspath(p), "sha256": dir_sha256(p)}


def from_bags(bags: list[str], encoding_run: str) -> tuple[GraspDataset, dict[str, Any]]:
    """The robot's own complete grasps in rosbag2 bags (mns_ros.bags.dataset_from_bags);
    joint states are rescaled with the encoding of the run the graph ran on when recording
    (the retina values in the bag already are)."""
    from ..bags.dataset import dataset_from_bags
    from ..bags.reader import BagError
    from .rundir import RunDir, RunDirError

    rd = RunDir(encoding_run)
    try:
        enc = rd.encoding()
    except RunDirError as exc:
        raise SourceError(f"--encoding {exc}") from None
    for b in bags:
        if not Path(b).exists():
            raise SourceError(f"--from-bag {b}: no such bag")
    try:
        ds = dataset_from_bags(
            bags, enc.joint_names, enc.joint_range, enc.retina_range, actor="self"
        )
    except (BagError, ValueError) as exc:
        raise SourceError(f"--from-bag: {exc}") from None
    # The retina values in the bag come from the eye of the recording run's camera node
    # (its dataset's): a run trained on them must look through the same eye.
    if rd.file("dataset.npz").is_file():
        try:
            recorded_with = rd.dataset().meta
        except RunDirError as exc:
            raise SourceError(f"--encoding {exc}") from None
        for key in ("camera", "workspace_axis", "control_dt"):
            if key in recorded_with:
                ds.meta[key] = recorded_with[key]
    policy = recording_policy(Path(encoding_run))
    h = hashlib.sha256()
    for b in bags:
        p = Path(b)
        h.update(dir_sha256(p).encode() if p.is_dir() else p.read_bytes())
    return ds, {
        "kind": "bags",
        "path": [os.path.abspath(b) for b in bags],
        "sha256": h.hexdigest(),
        "encoding_from": os.path.abspath(encoding_run),
        "skipped": ds.meta.get("skipped", []),
        "executive_policy": None if policy is None else str(policy.resolve()),
    }


POLICY_FILE = "executive.npz"


def recording_policy(run: Path) -> Path | None:
    """The executive policy a run's graph moves the arm with (the cacla_motor node's
    choice within the run: RUN/executive.npz, else RUN/level1/motor/executive.npz), or None."""
    for p in (run / POLICY_FILE, run / "level1" / "motor" / POLICY_FILE):
        if p.is_file():
            return p
    return None


def adopt_policy(source: dict[str, Any], out: Path) -> Path | None:
    """A run trained on bags moves the arm as the graph that recorded them did: the
    recording run's executive policy (``source['executive_policy']``) is copied into
    ``out`` as executive.npz, which cacla_motor loads with the run. Returns the copy."""
    policy = source.get("executive_policy")
    if not policy:
        return None
    dest = out / POLICY_FILE
    tmp = out / (POLICY_FILE + ".tmp")
    try:
        shutil.copyfile(policy, tmp)
        os.replace(tmp, dest)
    except OSError as exc:
        raise SourceError(
            f"cannot copy the recording run's executive policy {policy} into {out}: {exc}"
        ) from None
    return dest


def load_source(
    dataset: str | None,
    csv: str | None,
    *,
    out: Path,
    params: dict[str, Any],
    seed: int,
    progress: bool,
    log: Callable[[str], None],
    bags: list[str] | None = None,
    encoding_run: str | None = None,
) -> tuple[GraspDataset, dict]:
    """(dataset, source description for run.json). Without a file, CSV directory or bags,
    level 1 runs into ``out`` (which must have been prepared: train.prepare_out)."""
    if dataset is not None:
        return from_file(dataset)
    if csv is not None:
        return from_csv(csv)
    if bags:
        return from_bags(bags, encoding_run)
    from .level1 import Level1Unavailable, generate_dataset

    try:
        return generate_dataset(out=out, params=params, seed=seed, progress=progress, log=log)
    except Level1Unavailable as exc:
        raise SourceError(str(exc)) from None
