"""Learning as experience comes: the same update rules as the batch training, one grasp at
a time (pure numpy and numba, like the batch code). The live graph's learning nodes use
these (mns_ros.pipeline.development); tests check each against its batch counterpart.

- :func:`experience_schedule`: a value that goes linearly from ``start`` to ``end`` over the
  first ``horizon`` experiences (grasps seen), then stays: the thesis's sigma schedule
  (linear over training) with training time counted in grasps instead of epochs.
- :func:`msom_learn`: one presentation of one sequence to an MSOM (eq. 3.29-3.32 at every
  step, from a reset context), sigma fixed for the sequence - exactly one epoch of
  ``MSOM.train`` over that one sequence with a constant sigma.
- :func:`bal_learn`: presentations of code pairs to a BAL net (eq. 3.22-3.23, Table 3.2):
  ``BAL.train`` on them, continuing the net's state and random stream.
- :func:`stsa_learn`: one presentation to STSa (eq. 3.25 and eq. 5.3): ``STSa.train_step``.
- :class:`ReplayMemory`: a bounded store of past experiences to present again (what BAL's
  many epochs over a fixed set become when the set grows one grasp at a time).
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from . import _msom_kernels as K
from .bal import BAL
from .msom import MSOM
from .som import STSa

__all__ = ["ReplayMemory", "bal_learn", "experience_schedule", "msom_learn", "stsa_learn"]


def experience_schedule(start: float, end: float, n: int, horizon: int) -> float:
    """``start`` at the first experience (n = 0), ``end`` from experience ``horizon`` on,
    linear in between."""
    if horizon <= 0:
        return float(end)
    f = min(max(n, 0), horizon) / horizon
    return float(start + (end - start) * f)


def msom_learn(m: MSOM, seq, sigma: float) -> dict[str, np.ndarray]:
    """Present one sequence (T, dim) to ``m`` once, in its natural order from a reset
    context, updating w and c (eq. 3.31-3.32) with neighbourhood width ``sigma``. Returns
    the per-step winners, runners-up and quantisation errors (as the batch training
    measures them)."""
    data, starts, lengths = m._pack([seq], "seq")
    T = int(lengths[0])
    win = np.empty(T, dtype=np.int64)
    second = np.empty(T, dtype=np.int64)
    qerr = np.empty(T)
    K.train_epoch(
        m.w,
        m.c,
        data,
        starts,
        lengths,
        np.zeros(1, dtype=np.int64),
        m.alpha,
        m.beta,
        m.gamma,
        m.cols,
        float(sigma),
        float(sigma),
        0,
        T,
        win,
        second,
        qerr,
    )
    m.reset()
    return {"winners": win, "second": second, "qe": qerr}


def bal_learn(bal: BAL, X, Y, epochs: int = 1) -> None:
    """Present the pairs (X, Y) to every net of ``bal`` for ``epochs`` epochs, each in a
    fresh random order from the net's own generator (as BAL.train)."""
    bal.train(X, Y, epochs, progress=False, measure=False)


def stsa_learn(stsa: STSa, x, sigma: float) -> int:
    """One presentation of an input to STSa (eq. 3.25, then eq. 5.3); the SOM winner."""
    return stsa.train_step(np.asarray(x, dtype=np.float64), float(sigma))


class ReplayMemory:
    """The ``size`` most recent experiences (oldest out first); ``sample(k, rng)`` draws up
    to k of them without replacement, in a random order."""

    def __init__(self, size: int):
        if size < 1:
            raise ValueError(f"size: expected a positive integer, got {size!r}")
        self.size = int(size)
        self._items: deque = deque(maxlen=self.size)

    def __len__(self) -> int:
        return len(self._items)

    def add(self, item: Any) -> None:
        self._items.append(item)

    def items(self) -> list:
        return list(self._items)

    def sample(self, k: int, rng: np.random.Generator) -> list:
        n = len(self._items)
        idx = rng.permutation(n)[: min(k, n)]
        return [self._items[i] for i in idx]

    def passes(self, k: int, rng: np.random.Generator) -> list:
        """``k`` experiences (none if empty): whole passes over the memory, each in a fresh
        random order, the last one cut short - a small memory is gone through many times."""
        out: list = []
        while self._items and len(out) < k:
            out += self.sample(k - len(out), rng)
        return out
