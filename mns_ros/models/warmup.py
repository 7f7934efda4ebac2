"""Compile every numba kernel once, on a tiny problem: ``python -m mns_ros.models.warmup``.

The kernels are cached on disk (``cache=True``), so the first process that calls them
pays the compilation (about a minute on two cores) and every later one loads it in
milliseconds. ``make setup`` runs this, so neither the tests nor the first node start
pay it. The calls go through the public API with the types real use passes."""

from __future__ import annotations

import time

import numpy as np

from .bal import BAL
from .generec import GeneRec
from .msom import MSOM


def warm_up() -> float:
    """Call every kernel once; the seconds it took."""
    t0 = time.perf_counter()
    rng = np.random.default_rng(0)
    seqs = [rng.uniform(-1, 1, (5, 4)) for _ in range(3)]
    m = MSOM(3, 3, 4, seed=0)
    m.train(seqs, 2, progress=False)
    m.responses(seqs)
    m.reset()
    m.step(seqs[0][0])
    X = (rng.random((4, 6)) < 0.3).astype(np.float64)
    Y = (rng.random((4, 5)) < 0.3).astype(np.float64)
    for net in (BAL(6, 3, 5, n_nets=2, seed=0), GeneRec(6, 3, 5, n_nets=2, seed=0)):
        net.train(X, Y, 2, progress=False)
        net.evaluate(X, Y)
    return time.perf_counter() - t0


if __name__ == "__main__":
    print(f"numba kernels ready ({warm_up():.1f} s)")
