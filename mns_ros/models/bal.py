"""Bidirectional Activation-based Learning (BAL; Farkas and Rebrova 2013; thesis 3.1.6,
Table 3.2, eq. 3.22-3.23): the PF pathway between F5 (x) and STSp (y) codes.

A batch of ``n_nets`` independent networks is held and trained at once (the thesis runs
50-100 nets per experiment); each has four weight matrices, all units sigmoid with a
trainable bias (a constant input 1):

    forward  (x clamped):  h^F = s(W_IH' [x;1]),   y^F = s(W_HO' [h^F;1])
    backward (y clamped):  h^B = s(W_OH' [y;1]),   x^B = s(W_HI' [h^B;1])
    weights of the x->y direction (W_IH, W_HO):  dw_pq = lambda a_p^F (a_q^B - a_q^F)  (3.22)
    weights of the y->x direction (W_OH, W_HI):  dw_pq = lambda a_p^B (a_q^F - a_q^B)  (3.23)

with x^F = x and y^B = y (the stimuli). Training is online: every epoch presents each pair
once, in a fresh random order drawn independently for every net, and the four matrices
are updated after each pair from the activations of both phases computed before the
update. Calling ``train`` again continues from the current weights (thesis phase 2
continues phase-1 nets on the 1:4 pair set).

Initial weights: N(0, sigma) with sigma = 1/sqrt(n_I + 1) (thesis 5.2). The thesis calls
n_I "the input data dimension"; ``init="fan_in"`` (default) reads it as the number of
sending units of each matrix (n_x for W_IH, n_h for W_HO and W_HI, n_y for W_OH),
``init="input"`` as n_x for all four. Both are documented in docs/NEURAL_CORE.md.
The thesis writes the normal distribution as N(0; 1/sqrt(n_I + 1)), which may also give
the variance (the common N(mu; sigma^2) notation): ``init="fan_in_var"`` and
``"input_var"`` draw with variance 1/sqrt(n_I + 1), i.e. sigma = (n_I + 1)^(-1/4) (about
0.25 instead of 0.06 for n_I = 256; docs/MIND.md, "Readings and measures worth knowing",
measures the difference on map codes).

Variant (named, off by default): ``lam_hidden`` gives the weights into the hidden layer
(W_IH, W_OH) their own learning rate, as in the two-learning-rate BAL of Csiba and Farkas
(2015); ``lam`` then applies to the weights into the visible layers (W_HO, W_HI).
"""

from __future__ import annotations

import os

import numpy as np

from . import _bal_kernels as K
from ._online import (
    check_patterns,
    numba_threads,
    positive_float,
    positive_int,
    rng_state_restore,
    train_loop,
)
from .io import ModelFileError, load_npz, save_npz

KIND = "bal"
VERSION = 1
MEASURES = ("mse_F", "mse_B", "pat_succ_F", "pat_succ_B", "bit_succ_F", "bit_succ_B")
INITS = ("fan_in", "input", "fan_in_var", "input_var")


def _sigmoid(v):
    return 1.0 / (1.0 + np.exp(-v))


def _layer(W, a):
    """s(W' [a; 1]) for every net: W (n, p+1, q), a (P, p) or (n, P, p) -> (n, P, q)."""
    return _sigmoid(np.matmul(a, W[:, :-1, :]) + W[:, -1, None, :])


class BAL:
    """``n_nets`` independent BAL networks n_x - n_h - n_y (see the module docstring)."""

    def __init__(
        self,
        n_x: int,
        n_h: int,
        n_y: int,
        n_nets: int = 1,
        lam: float = 0.2,
        seed: int | None = 0,
        lam_hidden: float | None = None,
        init: str = "fan_in",
    ):
        self.n_x = positive_int("n_x", n_x)
        self.n_h = positive_int("n_h", n_h)
        self.n_y = positive_int("n_y", n_y)
        self.n_nets = positive_int("n_nets", n_nets)
        self.lam = positive_float("lam", lam)
        self.lam_hidden = None if lam_hidden is None else positive_float("lam_hidden", lam_hidden)
        if init not in INITS:
            raise ValueError(f"init: expected one of {', '.join(INITS)}, got {init!r}")
        self.init = init
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.epochs_trained = 0
        self.meta: dict = {}
        n = self.n_nets

        def draw(n_in, n_out):
            fan = n_in if init.startswith("fan_in") else self.n_x
            sigma = (fan + 1.0) ** (-0.25 if init.endswith("_var") else -0.5)
            return self.rng.normal(0.0, sigma, (n, n_in + 1, n_out))

        self.W_IH = draw(self.n_x, self.n_h)
        self.W_HO = draw(self.n_h, self.n_y)
        self.W_OH = draw(self.n_y, self.n_h)
        self.W_HI = draw(self.n_h, self.n_x)

    def __repr__(self) -> str:
        lam = f"lam={self.lam}" + (
            "" if self.lam_hidden is None else f", lam_hidden={self.lam_hidden}"
        )
        return (
            f"BAL({self.n_x}-{self.n_h}-{self.n_y}, n_nets={self.n_nets}, {lam}, "
            f"epochs_trained={self.epochs_trained})"
        )

    @property
    def rates(self) -> tuple[float, float]:
        """(rate of W_IH and W_OH, rate of W_HO and W_HI)."""
        return (self.lam if self.lam_hidden is None else self.lam_hidden), self.lam

    # ------------------------------------------------------------------ activation
    def _stimulus(self, a, n: int, name: str) -> np.ndarray:
        arr = np.asarray(a, dtype=np.float64)
        if arr.ndim not in (1, 2) or arr.shape[-1] != n:
            raise ValueError(f"{name}: expected shape ({n},) or (P, {n}), got {arr.shape}")
        if not np.isfinite(arr).all():
            raise ValueError(f"{name}: holds NaN or infinite values")
        return arr

    def forward(self, x) -> tuple[np.ndarray, np.ndarray]:
        """F phase for every net: x (n_x,) or (P, n_x) -> h^F (n_nets, [P,] n_h), y^F
        (n_nets, [P,] n_y)."""
        x = self._stimulus(x, self.n_x, "x")
        h = _layer(self.W_IH, np.atleast_2d(x))
        y = _layer(self.W_HO, h)
        return (h[:, 0], y[:, 0]) if x.ndim == 1 else (h, y)

    def backward(self, y) -> tuple[np.ndarray, np.ndarray]:
        """B phase for every net: y (n_y,) or (P, n_y) -> h^B (n_nets, [P,] n_h), x^B
        (n_nets, [P,] n_x). x^B is the mirror activity when y is an STSp code."""
        y = self._stimulus(y, self.n_y, "y")
        h = _layer(self.W_OH, np.atleast_2d(y))
        x = _layer(self.W_HI, h)
        return (h[:, 0], x[:, 0]) if y.ndim == 1 else (h, x)

    def select(self, index) -> BAL:
        """A BAL holding copies of the chosen net(s) (an int or a sequence of ints), e.g.
        the one net a live node runs."""
        idx = np.atleast_1d(np.asarray(index))
        if idx.ndim != 1 or idx.size == 0 or not np.issubdtype(idx.dtype, np.integer):
            raise ValueError(f"index: expected a net index or indices, got {index!r}")
        if idx.min() < -self.n_nets or idx.max() >= self.n_nets:
            raise ValueError(f"index: nets are 0..{self.n_nets - 1}, got {index!r}")
        out = BAL.__new__(BAL)
        out.__dict__.update(
            {
                k: v
                for k, v in self.__dict__.items()
                if k not in ("W_IH", "W_HO", "W_OH", "W_HI", "rng", "meta")
            }
        )
        out.n_nets = int(idx.size)
        for name in ("W_IH", "W_HO", "W_OH", "W_HI"):
            setattr(out, name, np.ascontiguousarray(getattr(self, name)[idx]))
        out.rng = np.random.default_rng(self.rng.integers(2**63))
        out.meta = dict(self.meta, selected_from=[int(i) for i in idx])
        return out

    # ------------------------------------------------------------------ learning
    def evaluate(self, X, Y, threads: int | None = None) -> dict[str, np.ndarray]:
        """Per net (arrays of shape (n_nets,)): mse_F, mse_B, pat_succ_F, pat_succ_B,
        bit_succ_F, bit_succ_B on the pairs (X, Y) (see mns_ros.models.metrics)."""
        X, Y = check_patterns(X, Y, self.n_x, self.n_y)
        stats = np.empty((self.n_nets, K.N_STATS))
        with numba_threads(threads):
            K.evaluate(self.W_IH, self.W_HO, self.W_OH, self.W_HI, X, Y, stats)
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
        """Train every net online on the pairs (X, Y) for ``epochs`` epochs.

        Returns the history: ``epoch`` (E,) and, if measuring, each of MEASURES as an
        (E, n_nets) array and ``converged_epoch`` (n_nets,): the first measured epoch
        after which patSucc was 1 in both directions (-1 if never). ``measure=True``
        measures after every epoch, an int m after every m-th epoch of the nets' training
        and after the last (rows not measured, and rows of nets that had stopped, are NaN).
        With ``stop_at_success`` a net stops training at its first success (the thesis's
        stopping criterion in the encoder task). ``callback(epoch, measures)`` is called
        after every epoch with the weights of that epoch (e.g. to evaluate held-out
        pairs), measures a dict of (n_nets,) arrays (NaN where not measured). ``threads``: numba
        threads
        (nets are spread over them). ``shuffle=False`` presents the pairs in their given
        order every epoch (a named variant; the thesis draws a fresh random order).
        Calling again continues training (e.g. phase 2 on a new pair set)."""
        X, Y = check_patterns(X, Y, self.n_x, self.n_y)
        lam_h, lam_v = self.rates
        W = (self.W_IH, self.W_HO, self.W_OH, self.W_HI)

        def kernel(order, active, mask, stats, stop, converged, epoch0):
            K.train(*W, X, Y, order, lam_h, lam_v, active, mask, stats, stop, converged, epoch0)

        flops = 4.0 * sum(w[0].size for w in W) * X.shape[0] * self.n_nets
        return train_loop(
            self,
            X.shape[0],
            epochs,
            MEASURES,
            (2, 3),
            kernel,
            flops,
            progress,
            callback,
            stop_at_success,
            measure,
            threads,
            shuffle,
            f"BAL x{self.n_nets}",
        )

    # ------------------------------------------------------------------ files
    def params(self) -> dict:
        return {
            "n_x": self.n_x,
            "n_h": self.n_h,
            "n_y": self.n_y,
            "n_nets": self.n_nets,
            "lam": self.lam,
            "lam_hidden": self.lam_hidden,
            "init": self.init,
        }

    def save(self, path: str | os.PathLike, meta: dict | None = None) -> None:
        """One ``.npz`` file (kind ``bal``): the four weight arrays (n_nets, n_in+1, n_out),
        parameters, epochs trained, generator state and any extra ``meta``."""
        info = {
            "params": self.params(),
            "epochs_trained": self.epochs_trained,
            "seed": self.seed,
            "rng_state": self.rng.bit_generator.state,
            "user": dict(self.meta, **(meta or {})),
        }
        save_npz(
            path,
            KIND,
            VERSION,
            {"W_IH": self.W_IH, "W_HO": self.W_HO, "W_OH": self.W_OH, "W_HI": self.W_HI},
            info,
        )

    @classmethod
    def load(cls, path: str | os.PathLike) -> BAL:
        arrays, meta, _ = load_npz(path, KIND, VERSION, required=("W_IH", "W_HO", "W_OH", "W_HI"))
        where = os.fspath(path)
        try:
            p = meta["params"]
            b = cls(
                p["n_x"],
                p["n_h"],
                p["n_y"],
                1,
                p["lam"],
                seed=meta.get("seed"),
                lam_hidden=p.get("lam_hidden"),
                init=p.get("init", "fan_in"),
            )
            n = positive_int("n_nets", p["n_nets"])
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(f"{where}: damaged BAL parameters ({exc})") from None
        b.n_nets = n
        for name, (n_in, n_out) in (
            ("W_IH", (b.n_x, b.n_h)),
            ("W_HO", (b.n_h, b.n_y)),
            ("W_OH", (b.n_y, b.n_h)),
            ("W_HI", (b.n_h, b.n_x)),
        ):
            w = arrays[name]
            if w.shape != (n, n_in + 1, n_out):
                raise ModelFileError(
                    f"{where}: {name} has shape {w.shape}, expected {(n, n_in + 1, n_out)}"
                )
            if not np.isfinite(w).all():
                raise ModelFileError(f"{where}: {name} holds NaN or infinite values")
            setattr(b, name, np.ascontiguousarray(w, dtype=np.float64))
        b.epochs_trained = int(meta.get("epochs_trained", 0))
        if "rng_state" in meta:
            rng_state_restore(b.rng, meta["rng_state"], where, ModelFileError)
        b.meta = meta.get("user", {})
        return b


def reference_step(W_IH, W_HO, W_OH, W_HI, x, y, lam_h, lam_v) -> None:
    """One online BAL step for one net in plain numpy, eq. 3.22-3.23 transcribed: the
    reference the compiled kernel is tested against. Updates the weights in place."""
    x1 = np.append(x, 1.0)
    y1 = np.append(y, 1.0)
    hF = _sigmoid(x1 @ W_IH)
    yF = _sigmoid(np.append(hF, 1.0) @ W_HO)
    hB = _sigmoid(y1 @ W_OH)
    xB = _sigmoid(np.append(hB, 1.0) @ W_HI)
    W_IH += lam_h * np.outer(x1, hB - hF)
    W_HO += lam_v * np.outer(np.append(hF, 1.0), y - yF)
    W_OH += lam_h * np.outer(y1, hF - hB)
    W_HI += lam_v * np.outer(np.append(hB, 1.0), x - xB)
