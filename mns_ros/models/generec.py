"""Generalized Recirculation (GeneRec; O'Reilly 1996; thesis 3.1.5, Table 3.1, eq. 3.19):
the error-driven baseline BAL was derived from, kept for the encoder comparison.

A three-layer net input s -> hidden h -> output o with sigmoid units and trainable biases.
The hidden layer receives the input and, through the reciprocal connections, the output:

    minus phase (settled): h^- = s(W_ih' [s;1] + W_ho[:n_h] o^-),  o^- = s(W_ho' [h^-;1])
    plus phase:            o^+ = target,  h^+ = s(W_ih' [s;1] + W_ho[:n_h] o^+)
    dw_pq = lambda a_p^- (a_q^+ - a_q^-)                                     (eq. 3.19)
      i.e. W_ih += lambda [s;1] (h^+ - h^-)',  W_ho += lambda [h^-;1] (o^+ - o^-)'

Choices where the thesis is terse (docs/NEURAL_CORE.md):
- "reciprocal connectivity between hidden and output layer with symmetric weights": the
  output->hidden weights are the transpose of W_ho (one tied matrix, no biases on the
  feedback path), updated only through eq. 3.19 on W_ho;
- the minus phase is settled by alternating h and o updates from o = 0 until no activity
  changes by more than ``settle_tol`` (at most ``settle_max`` rounds);
- training is online, pattern by pattern, each epoch in a fresh random order per net, and
  weights start from N(0, 1/sqrt(fan_in + 1)) as for BAL.

GeneRec maps input to output only, so its measures exist for the F direction alone.
"""

from __future__ import annotations

import os

import numpy as np

from . import _generec_kernels as K
from ._online import (
    check_patterns,
    numba_threads,
    positive_float,
    positive_int,
    rng_state_restore,
    train_loop,
)
from .io import ModelFileError, load_npz, save_npz

KIND = "generec"
VERSION = 1
MEASURES = ("mse_F", "pat_succ_F", "bit_succ_F")


def _sigmoid(v):
    return 1.0 / (1.0 + np.exp(-v))


def reference_step(W_ih, W_ho, s, target, lam, tol=1e-12, max_rounds=10000) -> None:
    """One online GeneRec step for one net in plain numpy (Table 3.1, eq. 3.19): the
    reference the compiled kernel is tested against. Updates the weights in place."""
    n_h = W_ih.shape[1]
    drive = np.append(s, 1.0) @ W_ih
    o = np.zeros(W_ho.shape[1])
    for _ in range(max_rounds):
        h = _sigmoid(drive + W_ho[:n_h] @ o)
        o_new = _sigmoid(np.append(h, 1.0) @ W_ho)
        done = np.abs(o_new - o).max() < tol
        o = o_new
        if done:
            break
    h_plus = _sigmoid(drive + W_ho[:n_h] @ target)
    W_ih += lam * np.outer(np.append(s, 1.0), h_plus - h)
    W_ho += lam * np.outer(np.append(h, 1.0), target - o)


class GeneRec:
    """``n_nets`` independent GeneRec nets n_x - n_h - n_y, trained at once."""

    def __init__(
        self,
        n_x: int,
        n_h: int,
        n_y: int,
        n_nets: int = 1,
        lam: float = 0.9,
        seed: int | None = 0,
        settle_tol: float = 1e-6,
        settle_max: int = 200,
    ):
        self.n_x = positive_int("n_x", n_x)
        self.n_h = positive_int("n_h", n_h)
        self.n_y = positive_int("n_y", n_y)
        self.n_nets = positive_int("n_nets", n_nets)
        self.lam = positive_float("lam", lam)
        self.settle_tol = positive_float("settle_tol", settle_tol)
        self.settle_max = positive_int("settle_max", settle_max)
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.epochs_trained = 0
        self.meta: dict = {}
        self.W_ih = self.rng.normal(
            0.0, 1.0 / np.sqrt(self.n_x + 1.0), (self.n_nets, self.n_x + 1, self.n_h)
        )
        self.W_ho = self.rng.normal(
            0.0, 1.0 / np.sqrt(self.n_h + 1.0), (self.n_nets, self.n_h + 1, self.n_y)
        )

    def __repr__(self) -> str:
        return f"GeneRec({self.n_x}-{self.n_h}-{self.n_y}, n_nets={self.n_nets}, lam={self.lam})"

    # ------------------------------------------------------------------ activation
    def _settled(self, X, threads=None) -> tuple[np.ndarray, np.ndarray]:
        """Settled outputs (n_nets, P, n_y) and measures (n_nets, 3) against zero targets."""
        stats = np.empty((self.n_nets, K.N_STATS))
        outputs = np.empty((self.n_nets, X.shape[0], self.n_y))
        with numba_threads(threads):
            K.evaluate(
                self.W_ih,
                self.W_ho,
                X,
                np.zeros((X.shape[0], self.n_y)),
                self.settle_tol,
                self.settle_max,
                stats,
                outputs,
            )
        return outputs, stats

    def forward(self, x) -> np.ndarray:
        """Settled minus-phase output o^- of every net: x (n_x,) or (P, n_x) -> (n_nets, [P,]
        n_y)."""
        arr = np.asarray(x, dtype=np.float64)
        if arr.ndim not in (1, 2) or arr.shape[-1] != self.n_x:
            raise ValueError(f"x: expected shape ({self.n_x},) or (P, {self.n_x}), got {arr.shape}")
        if not np.isfinite(arr).all():
            raise ValueError("x: holds NaN or infinite values")
        o, _ = self._settled(np.ascontiguousarray(np.atleast_2d(arr)))
        return o[:, 0] if arr.ndim == 1 else o

    # ------------------------------------------------------------------ learning
    def evaluate(self, X, Y, threads: int | None = None) -> dict[str, np.ndarray]:
        """Per net (n_nets,): mse_F, pat_succ_F, bit_succ_F of the settled output."""
        X, Y = check_patterns(X, Y, self.n_x, self.n_y)
        stats = np.empty((self.n_nets, K.N_STATS))
        outputs = np.empty((self.n_nets, X.shape[0], self.n_y))
        with numba_threads(threads):
            K.evaluate(self.W_ih, self.W_ho, X, Y, self.settle_tol, self.settle_max, stats, outputs)
        return {name: stats[:, i].copy() for i, name in enumerate(MEASURES)}

    def train(
        self,
        X,
        Y,
        epochs: int,
        progress: bool = True,
        callback=None,
        stop_at_success: bool = False,
        measure: bool | int = True,
        threads: int | None = None,
        shuffle: bool = True,
    ) -> dict[str, np.ndarray]:
        """As :meth:`mns_ros.models.bal.BAL.train`, for the F direction only
        (``converged_epoch``: the first epoch with patSucc_F = 1)."""
        X, Y = check_patterns(X, Y, self.n_x, self.n_y)

        def kernel(order, active, mask, stats, stop, converged, epoch0):
            K.train(
                self.W_ih,
                self.W_ho,
                X,
                Y,
                order,
                self.lam,
                self.settle_tol,
                self.settle_max,
                active,
                mask,
                stats,
                stop,
                converged,
                epoch0,
            )

        flops = 40.0 * (self.W_ih[0].size + self.W_ho[0].size) * X.shape[0] * self.n_nets
        return train_loop(
            self,
            X.shape[0],
            epochs,
            MEASURES,
            (1,),
            kernel,
            flops,
            progress,
            callback,
            stop_at_success,
            measure,
            threads,
            shuffle,
            f"GeneRec x{self.n_nets}",
        )

    # ------------------------------------------------------------------ files
    def params(self) -> dict:
        return {
            "n_x": self.n_x,
            "n_h": self.n_h,
            "n_y": self.n_y,
            "n_nets": self.n_nets,
            "lam": self.lam,
            "settle_tol": self.settle_tol,
            "settle_max": self.settle_max,
        }

    def save(self, path: str | os.PathLike, meta: dict | None = None) -> None:
        info = {
            "params": self.params(),
            "epochs_trained": self.epochs_trained,
            "seed": self.seed,
            "rng_state": self.rng.bit_generator.state,
            "user": dict(self.meta, **(meta or {})),
        }
        save_npz(path, KIND, VERSION, {"W_ih": self.W_ih, "W_ho": self.W_ho}, info)

    @classmethod
    def load(cls, path: str | os.PathLike) -> GeneRec:
        arrays, meta, _ = load_npz(path, KIND, VERSION, required=("W_ih", "W_ho"))
        where = os.fspath(path)
        try:
            p = meta["params"]
            g = cls(
                p["n_x"],
                p["n_h"],
                p["n_y"],
                p["n_nets"],
                p["lam"],
                seed=meta.get("seed"),
                settle_tol=p["settle_tol"],
                settle_max=p["settle_max"],
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(f"{where}: damaged GeneRec parameters ({exc})") from None
        for name, shape in (("W_ih", g.W_ih.shape), ("W_ho", g.W_ho.shape)):
            if arrays[name].shape != shape:
                raise ModelFileError(
                    f"{where}: {name} has shape {arrays[name].shape}, expected {shape}"
                )
            if not np.isfinite(arrays[name]).all():
                raise ModelFileError(f"{where}: {name} holds NaN or infinite values")
            setattr(g, name, np.ascontiguousarray(arrays[name], dtype=np.float64))
        g.epochs_trained = int(meta.get("epochs_trained", 0))
        if "rng_state" in meta:
            rng_state_restore(g.rng, meta["rng_state"], where, ModelFileError)
        g.meta = meta.get("user", {})
        return g
