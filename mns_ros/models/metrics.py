"""Measures of maps and associators, next to the models they measure.

Map measures (thesis 5.3.1, after Vanco and Farkas 2010), computed over winners, one per
presented input (for an MSOM: one per sequence step):
- winner discrimination WD = distinct winners / units;
- entropy of the winner frequencies, in bits (maximum log2(units): every unit wins equally);
- quantization error QE = mean ||s - w_winner|| (Euclidean, input weights only);
- topographic error TE = share of inputs whose best and second-best units are not grid
  neighbours (8-neighbourhood: row and column each differ by at most one).

Associator measures (thesis 5.2), per direction, with every unit judged correct when it
lies in the same half of [0, 1] as its target (threshold 0.5):
- patSucc = share of patterns with every unit correct; bitSucc = share of correct units;
- MSE = mean over patterns and units of the squared error.

Invariance measures for STSa (the thesis judged invariance by eye, Fig. 5.21b):
- perspective_invariance: how often the perspectives of one grasp instance share a winner;
- label_purity: how well a map's units separate labels (grasp types).

Early recognition (MNS-family models are judged by how early they recognise a grasp):
- stable_step: the step from which a recognition read after every step is right to the
  end of the sequence.
"""

from __future__ import annotations

import numpy as np


def _winners(winners, n_units: int) -> np.ndarray:
    w = np.asarray(winners)
    if w.ndim != 1 or w.size == 0:
        raise ValueError(f"winners: expected a non-empty 1-D array, got shape {w.shape}")
    if not np.issubdtype(w.dtype, np.integer):
        raise ValueError(f"winners: expected integer unit indices, got dtype {w.dtype}")
    if int(n_units) < 1:
        raise ValueError(f"n_units: expected >= 1, got {n_units}")
    if w.min() < 0 or w.max() >= n_units:
        raise ValueError(f"winners: unit indices must be in 0..{n_units - 1}")
    return w


def winner_discrimination(winners, n_units: int) -> float:
    """Distinct winners / units."""
    w = _winners(winners, n_units)
    return float(np.unique(w).size / n_units)


def winner_entropy(winners, n_units: int) -> float:
    """Entropy (bits) of how often each unit wins: -sum_i p_i log2 p_i."""
    w = _winners(winners, n_units)
    p = np.bincount(w, minlength=n_units) / w.size
    p = p[p > 0]
    return float(-(p * np.log2(p)).sum())


def topographic_error(best, second, cols: int) -> float:
    """Share of inputs whose best and second-best units are not 8-neighbours on a grid with
    ``cols`` columns (unit index = row * cols + col)."""
    b = np.asarray(best)
    s = np.asarray(second)
    if b.shape != s.shape or b.ndim != 1 or b.size == 0:
        raise ValueError(
            f"best/second: expected equal non-empty 1-D arrays, got {b.shape} and {s.shape}"
        )
    if int(cols) < 1:
        raise ValueError(f"cols: expected >= 1, got {cols}")
    adjacent = (np.abs(b // cols - s // cols) <= 1) & (np.abs(b % cols - s % cols) <= 1) & (b != s)
    return float(1.0 - adjacent.mean())


def map_measures(winners, second, qerr, n_units: int, cols: int) -> dict[str, float]:
    """WD, entropy, QE and TE of one pass over the data (see the module docstring)."""
    q = np.asarray(qerr, dtype=float)
    return {
        "wd": winner_discrimination(winners, n_units),
        "entropy": winner_entropy(winners, n_units),
        "qe": float(q.mean()),
        "te": topographic_error(winners, second, cols),
    }


def association_measures(output, target) -> dict[str, np.ndarray]:
    """patSucc, bitSucc, MSE of ``output`` (..., P, n) against ``target`` (P, n) (binary
    targets in {0, 1}); leading axes (e.g. nets) are kept: every measure has shape (...)."""
    out = np.asarray(output, dtype=float)
    tgt = np.asarray(target, dtype=float)
    if out.shape[-2:] != tgt.shape:
        raise ValueError(
            f"output: shape {out.shape} does not end with the target shape {tgt.shape}"
        )
    correct = (out > 0.5) == (tgt > 0.5)
    return {
        "pat_succ": correct.all(axis=-1).mean(axis=-1),
        "bit_succ": correct.mean(axis=(-2, -1)),
        "mse": ((out - tgt) ** 2).mean(axis=(-2, -1)),
    }


def perspective_invariance(winners) -> dict[str, float]:
    """``winners`` (instances, perspectives): the winning unit of each view of each grasp
    instance. ``all_same`` = share of instances whose views all share one winner;
    ``pairwise`` = share of view pairs (within an instance) with the same winner."""
    w = np.asarray(winners)
    if w.ndim != 2 or w.shape[0] == 0 or w.shape[1] < 2:
        raise ValueError(f"winners: expected (instances, perspectives >= 2), got shape {w.shape}")
    n_views = w.shape[1]
    same = w[:, :, None] == w[:, None, :]
    iu = np.triu_indices(n_views, 1)
    return {
        "all_same": float((w == w[:, :1]).all(axis=1).mean()),
        "pairwise": float(same[:, iu[0], iu[1]].mean()),
    }


def label_purity(winners, labels) -> float:
    """Classify each input by the majority label of the inputs its winner also wins (the
    unit's label), and return the share classified right: 1.0 when no unit is shared by
    two labels. Measured on the same data the labels came from (a purity, not a test)."""
    w = np.asarray(winners)
    y = np.asarray(labels)
    if w.shape != y.shape or w.ndim != 1 or w.size == 0:
        raise ValueError(
            f"winners/labels: expected equal non-empty 1-D arrays, got {w.shape} and {y.shape}"
        )
    _, y_idx = np.unique(y, return_inverse=True)
    _, w_idx = np.unique(w, return_inverse=True)
    counts = np.zeros((w_idx.max() + 1, y_idx.max() + 1), dtype=np.int64)
    np.add.at(counts, (w_idx, y_idx), 1)
    return float(counts.max(axis=1).sum() / w.size)


def stable_step(right) -> int | None:
    """The step (1-based) from which ``right`` (one bool per step of a sequence: was the
    recognition read after that step right?) stays True to the end; None when the last
    step is wrong (never stable) or the sequence is empty."""
    r = np.asarray(right, dtype=bool)
    if r.ndim != 1:
        raise ValueError(f"right: expected one bool per step, got shape {r.shape}")
    if not r.size or not r[-1]:
        return None
    wrong = np.flatnonzero(~r)
    return int(wrong[-1]) + 2 if wrong.size else 1
