"""Finishing what a killed recording left: every complete message of a bag (read with
``salvage``: storage files only, metadata.yaml ignored) written into a new, finished bag
(summary, footer, metadata.yaml) that any rosbag2 reader accepts. The original is never
changed."""

from __future__ import annotations

import shutil
from pathlib import Path

from tqdm import tqdm

from .reader import Bag, BagError, open_bag
from .types import digest_of
from .writer import BagWriter


def default_output(src: Path) -> Path:
    base = src.parent if src.is_file() else src
    return base.with_name(base.name + "_recovered")


def recover_bag(
    src: str | Path,
    dst: str | Path | None = None,
    storage: str | None = None,
    progress: bool = False,
) -> tuple[Bag, Bag]:
    """Copy the salvageable messages of ``src`` into a new bag ``dst`` (default:
    ``<src>_recovered``). Returns (salvaged source, new bag). ``progress``: a tqdm bar on
    a terminal."""
    src = Path(src)
    old = open_bag(src, salvage=True)
    if not old.message_count:
        raise BagError(f"bag '{src}': nothing to recover, no complete message in it ({old.note})")
    dst = Path(dst) if dst is not None else default_output(src)
    if dst.exists():
        raise BagError(f"'{dst}' exists already; choose another output (-o)")
    writer = BagWriter(dst, storage=storage or old.storage)
    writer.set_custom_data("mns_ros.recovered_from", str(src.resolve()))
    try:
        with writer:
            for info in old.topics.values():
                msgdef = info.msgdef or None
                digest = info.digest or (digest_of(info.type, msgdef) if msgdef else "")
                writer.add_topic(
                    info.name,
                    info.type,
                    info.offered_qos,
                    msgdef=msgdef if digest else None,
                    digest=digest or None,
                )

            for m in tqdm(
                old.raw(),
                total=old.message_count,
                unit="msg",
                desc="recovering",
                disable=None if progress else True,
            ):
                writer.write(m.topic, m.timestamp, m.data)
    except BaseException:
        shutil.rmtree(dst, ignore_errors=True)
        raise
    return old, open_bag(dst)
