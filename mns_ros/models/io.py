"""One file per model: an ``.npz`` archive read with ``allow_pickle=False``, carrying its
kind and format version, written atomically (temporary file, fsync, rename) so a crash
never leaves a half-written model where a good one was."""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from collections.abc import Mapping
from typing import Any

import numpy as np

_KIND = "__kind__"
_VERSION = "__format_version__"
_META = "__meta_json__"


class ModelFileError(ValueError):
    """A model or dataset file that is missing, damaged, of another kind or version."""


def save_npz(
    path: str | os.PathLike,
    kind: str,
    version: int,
    arrays: Mapping[str, np.ndarray],
    meta: Mapping[str, Any] | None = None,
) -> None:
    """Write ``arrays`` (no object arrays) plus kind, version and JSON ``meta`` to ``path``
    atomically."""
    path = os.fspath(path)
    payload: dict[str, np.ndarray] = {}
    for name, value in arrays.items():
        if name.startswith("__"):
            raise ValueError(f"array name '{name}' is reserved")
        arr = np.asarray(value)
        if arr.dtype == object:
            raise ValueError(f"array '{name}' has dtype object, which would need pickle")
        payload[name] = arr
    payload[_KIND] = np.array(kind)
    payload[_VERSION] = np.array(int(version))
    payload[_META] = np.array(json.dumps(dict(meta or {}), sort_keys=True))
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".npz", dir=directory)
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez_compressed(f, **payload)
            f.flush()
            os.fsync(f.fileno())
        # mkstemp makes the file private (0600); give it the mode a plain open() would
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def load_npz(
    path: str | os.PathLike,
    kind: str,
    versions: int | tuple[int, ...],
    required: tuple[str, ...] = (),
) -> tuple[dict[str, np.ndarray], dict[str, Any], int]:
    """Read a file written by :func:`save_npz`; returns (arrays, meta, version). Raises
    :class:`ModelFileError` naming the file and what is wrong with it."""
    path = os.fspath(path)
    accepted = (versions,) if isinstance(versions, int) else tuple(versions)
    if not os.path.exists(path):
        raise ModelFileError(f"{path}: no such file (expected a {kind} file)")
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {name: npz[name] for name in npz.files}
    except (zipfile.BadZipFile, OSError, EOFError, ValueError, KeyError) as exc:
        raise ModelFileError(
            f"{path}: not a readable {kind} file ({type(exc).__name__}: {exc})"
        ) from None
    if _KIND not in arrays or _VERSION not in arrays:
        raise ModelFileError(f"{path}: not an mns_ros model file (no kind/format version)")
    found = str(arrays.pop(_KIND))
    if found != kind:
        raise ModelFileError(f"{path}: holds a {found}, expected a {kind}")
    version = int(arrays.pop(_VERSION))
    if version not in accepted:
        raise ModelFileError(
            f"{path}: {kind} format version {version}, this mns_ros reads "
            f"version {', '.join(map(str, accepted))}"
        )
    try:
        meta = json.loads(str(arrays.pop(_META))) if _META in arrays else {}
    except json.JSONDecodeError as exc:
        raise ModelFileError(f"{path}: damaged metadata ({exc})") from None
    missing = [name for name in required if name not in arrays]
    if missing:
        raise ModelFileError(f"{path}: {kind} file lacks {', '.join(missing)}")
    return arrays, meta, version
