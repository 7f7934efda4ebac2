"""k-WTA binarisation of a map response (thesis 5.1.2): the k units with the smallest
distance become 1, all others 0.

Exactly k ones, always: distances are ranked with a stable sort, so among equal distances
the lower unit index wins (deterministic, independent of platform and numpy version).
Both functions work over the last axis and keep any leading axes (a batch of responses).
"""

from __future__ import annotations

import numpy as np


def _check(d, k) -> tuple[np.ndarray, int]:
    a = np.asarray(d)
    if a.dtype == object or not (
        np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)
    ):
        raise ValueError(f"d: expected real distances, got dtype {a.dtype}")
    if a.ndim == 0 or a.shape[-1] == 0:
        raise ValueError(
            f"d: expected an array of distances over units (last axis), got shape {a.shape}"
        )
    if np.issubdtype(a.dtype, np.floating) and np.isnan(a).any():
        raise ValueError("d: holds NaN")
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
        raise ValueError(f"k: expected an integer, got {k!r}")
    if not 1 <= k <= a.shape[-1]:
        raise ValueError(f"k: expected 1 <= k <= {a.shape[-1]} (the number of units), got {k}")
    return a, int(k)


def kwta_indices(d, k: int) -> np.ndarray:
    """(..., k) int64: the k winning units of each response, in ascending unit order."""
    a, k = _check(d, k)
    idx = np.argsort(a, axis=-1, kind="stable")[..., :k]
    return np.sort(idx, axis=-1)


def kwta(d, k: int, dtype=np.uint8) -> np.ndarray:
    """Same shape as ``d``: 1 at the k smallest distances of each response, 0 elsewhere."""
    a, k = _check(d, k)
    idx = np.argsort(a, axis=-1, kind="stable")[..., :k]
    out = np.zeros(a.shape, dtype=dtype)
    np.put_along_axis(out, idx, 1, axis=-1)
    return out


def code_from_indices(indices, n_units: int, dtype=np.uint8) -> np.ndarray:
    """The binary code (n_units,) with ones at ``indices`` (e.g. ``SparseCode.active``)."""
    idx = np.asarray(indices)
    if idx.ndim != 1 or (idx.size and not np.issubdtype(idx.dtype, np.integer)):
        raise ValueError(
            f"indices: expected a 1-D array of unit indices, got shape {idx.shape} dtype "
            f"{idx.dtype}"
        )
    if idx.size and (idx.min() < 0 or idx.max() >= n_units):
        raise ValueError(f"indices: unit indices must be in 0..{n_units - 1}")
    if np.unique(idx).size != idx.size:
        raise ValueError("indices: repeated unit index")
    out = np.zeros(int(n_units), dtype=dtype)
    out[idx] = 1
    return out
