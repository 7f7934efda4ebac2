"""The STSa map (thesis 5.1.4, 5.3.3, eq. 5.1-5.3): a Kohonen SOM (3.2.1, eq. 3.24-3.26)
whose units also excite each other through learned lateral weights, fed with the STSp
code together with the F5 code of the same observation (motor information helps the map
form view-invariant representations).

    d_j      = ||x - w_j||                      (eq. 3.24, Euclidean, not squared)
    a^SOM_j  = exp(-d_j)                        (eq. 5.2)
    a_i      = a^SOM_i + sum_{j != i} w^lat_ij a_j          (eq. 5.1)
    SOM:     i* = argmin_j d_j,   w_j += alpha h(j, i*) (x - w_j),
             h(j, i*) = exp(-||r_j - r_i*||^2 / sigma(t)^2)   (eq. 3.25, 3.26)
    lateral: dw^lat_ij = alpha_lat (lam g(i, j) + (1 - lam) a_b) a_j,  i != j   (eq. 5.3)
             g(i, j) = exp(-||r_i - r_j||^2 / sigma_lat^2)    (the "Gaussian distance", 3.26)

Readings of what the thesis leaves open (each a parameter; docs/NEURAL_CORE.md):
- the parameters of 5.3.3: SOM rate alpha' = 0.1, alpha_lat = 0.5 and "gamma = 0.01":
  eq. 5.3 has no gamma, and its only unvalued symbol is the trade-off lam, so
  ``lam = 0.01`` (the distance term gets 1 %, the activation term 99 %);
- a_b, "the activation of the receiving neuron" (text after eq. 5.3): a_i, the unit the
  weight w^lat_ij leads into (``a_b="receiving"``); ``a_b="winner"`` reads the subscript
  as the best-matching unit's activation instead;
- sigma_lat, "variance sigma for the Gaussian distance (Eq. 3.26)", no value given: by
  default the SOM's own current neighbourhood width sigma(t); a number fixes it;
- eq. 5.1 is implicit (a on both sides). It is settled by ``settle_steps`` synchronous
  rounds a <- a^SOM + W^lat a from a = a^SOM; the default, one round, is a single lateral
  pass. (Iterating to the fixed point a = (I - W^lat)^-1 a^SOM diverges as soon as the
  spectral radius of W^lat reaches 1, which eq. 5.3, whose changes are never negative, is
  bound to do.)
- the activations in eq. 5.3 are those of eq. 5.1 for the current input, computed before
  any weight of this step changes; the SOM and lateral weights learn at every step;
- eq. 5.3 only ever increases weights, and its increments grow with the activations that
  the weights raise: ``normalize="none"`` keeps it as written, and training then overflows
  within a few epochs (tested); ``normalize="sum"`` (the default, a named addition,
  LISSOM-style divisive normalisation) rescales each unit's incoming lateral weights to sum
  to 1 after every update, which keeps a_i <= 2 max_j a^SOM_j with one settling round;
- the STSa winner (``winner``) is the unit of largest final activation a; ``som_winner``
  is the plain SOM winner argmin d.
"""

from __future__ import annotations

import os

import numpy as np
from tqdm import tqdm

from ._online import positive_float, positive_int, rng_state_restore
from .io import ModelFileError, load_npz, save_npz
from .metrics import map_measures

KIND = "stsa_som"
VERSION = 1
A_B = ("receiving", "winner")
NORMALIZE = ("none", "sum")


class STSa:
    """SOM with lateral weights on a rows x cols grid for ``dim``-dimensional inputs."""

    def __init__(
        self,
        rows: int,
        cols: int,
        dim: int,
        alpha: float = 0.1,
        alpha_lat: float = 0.5,
        lam: float = 0.01,
        sigma_start: float | None = None,
        sigma_end: float = 0.5,
        sigma_lat: float | None = None,
        a_b: str = "receiving",
        settle_steps: int = 1,
        normalize: str = "sum",
        seed: int | None = 0,
        init_scale: float = 0.1,
        alpha_end: float | None = None,
    ):
        self.rows = positive_int("rows", rows)
        self.cols = positive_int("cols", cols)
        self.dim = positive_int("dim", dim)
        self.alpha = positive_float("alpha", alpha)
        # eq. 3.25 writes alpha(t): ``alpha_end`` (a named option) lets the SOM rate fall
        # linearly from ``alpha`` to ``alpha_end`` over a training call, as sigma does;
        # None keeps it constant
        self.alpha_end = None if alpha_end is None else positive_float("alpha_end", alpha_end)
        self._alpha = self.alpha
        self.alpha_lat = float(alpha_lat)
        if not np.isfinite(self.alpha_lat) or self.alpha_lat < 0:
            raise ValueError(f"alpha_lat: expected a number >= 0, got {alpha_lat!r}")
        self.lam = float(lam)
        if not (0.0 <= self.lam <= 1.0):
            raise ValueError(f"lam: expected a number in [0, 1], got {lam!r}")
        if sigma_start is None:
            sigma_start = max(self.rows, self.cols) / 2.0
        self.sigma_start = positive_float("sigma_start", sigma_start)
        self.sigma_end = positive_float("sigma_end", sigma_end)
        self.sigma_lat = None if sigma_lat is None else positive_float("sigma_lat", sigma_lat)
        if a_b not in A_B:
            raise ValueError(f"a_b: expected one of {', '.join(A_B)}, got {a_b!r}")
        self.a_b = a_b
        self.settle_steps = positive_int("settle_steps", settle_steps)
        if normalize not in NORMALIZE:
            raise ValueError(
                f"normalize: expected one of {', '.join(NORMALIZE)}, got {normalize!r}"
            )
        self.normalize = normalize
        self.init_scale = float(init_scale)
        if not np.isfinite(self.init_scale) or self.init_scale < 0:
            raise ValueError(f"init_scale: expected a number >= 0, got {init_scale!r}")
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        n = self.rows * self.cols
        self.w = self.rng.uniform(-self.init_scale, self.init_scale, (n, self.dim))
        self.w_lat = np.zeros((n, n))
        self.epochs_trained = 0
        self.meta: dict = {}
        r, c = np.divmod(np.arange(n), self.cols)
        self._grid2 = (r[:, None] - r[None, :]) ** 2 + (c[:, None] - c[None, :]) ** 2
        self._sigma = self.sigma_end

    @property
    def n_units(self) -> int:
        return self.rows * self.cols

    def __repr__(self) -> str:
        return (
            f"STSa({self.rows}x{self.cols}, dim={self.dim}, alpha={self.alpha}, "
            f"alpha_lat={self.alpha_lat}, lam={self.lam}, normalize={self.normalize!r})"
        )

    # ------------------------------------------------------------------ activation
    def _inputs(self, x, name: str = "x") -> tuple[np.ndarray, bool]:
        arr = np.asarray(x, dtype=np.float64)
        if arr.ndim not in (1, 2) or arr.shape[-1] != self.dim or arr.size == 0:
            raise ValueError(
                f"{name}: expected shape ({self.dim},) or (P, {self.dim}), got {arr.shape}"
            )
        if not np.isfinite(arr).all():
            raise ValueError(f"{name}: holds NaN or infinite values")
        return np.atleast_2d(arr), arr.ndim == 1

    def _dist(self, X):
        """(P, N) Euclidean distances, ||x||^2 + ||w||^2 - 2 x.w, clipped at 0."""
        d2 = (X * X).sum(1)[:, None] + (self.w * self.w).sum(1)[None, :] - 2.0 * X @ self.w.T
        return np.sqrt(np.maximum(d2, 0.0))

    def _settle(self, a_som):
        a = a_som
        for _ in range(self.settle_steps):
            a = a_som + a @ self.w_lat.T
        return a

    def distances(self, x) -> np.ndarray:
        """d (eq. 3.24): (N,) or (P, N)."""
        X, one = self._inputs(x)
        d = self._dist(X)
        return d[0] if one else d

    def som_activation(self, x) -> np.ndarray:
        """a^SOM = exp(-d) (eq. 5.2): (N,) or (P, N)."""
        return np.exp(-self.distances(x))

    def activation(self, x) -> np.ndarray:
        """a of eq. 5.1 (with the lateral weights): (N,) or (P, N)."""
        X, one = self._inputs(x)
        a = self._settle(np.exp(-self._dist(X)))
        return a[0] if one else a

    def winner(self, x):
        """The STSa unit of largest a: int, or (P,) for a batch."""
        a = self.activation(x)
        return int(np.argmax(a)) if a.ndim == 1 else np.argmax(a, axis=1)

    def som_winner(self, x):
        """The SOM winner argmin d (eq. 3.24): int, or (P,) for a batch."""
        d = self.distances(x)
        return int(np.argmin(d)) if d.ndim == 1 else np.argmin(d, axis=1)

    def measures(self, X) -> dict[str, float]:
        """WD, entropy, QE, TE of the SOM part over the inputs X (P, dim)."""
        X, _ = self._inputs(X, "X")
        d = self._dist(X)
        part = np.argsort(d, axis=1, kind="stable")[:, :2]
        second = part[:, 1] if self.n_units > 1 else part[:, 0]
        return map_measures(
            part[:, 0], second, d[np.arange(len(X)), part[:, 0]], self.n_units, self.cols
        )

    # ------------------------------------------------------------------ learning
    def _sigma_at(self, s: int, total: int) -> float:
        span = max(total - 1, 1)
        return self.sigma_start + (self.sigma_end - self.sigma_start) * min(s, span) / span

    def train_step(self, x, sigma: float) -> int:
        """One presentation: SOM update (eq. 3.25) and lateral update (eq. 5.3), both from
        the activations before this step's changes. Returns the SOM winner."""
        d = np.sqrt(np.maximum(((x - self.w) ** 2).sum(1), 0.0))
        a_som = np.exp(-d)
        a = self._settle(a_som[None, :])[0]
        best = int(np.argmin(d))
        h = np.exp(-self._grid2[best] / sigma**2)
        self.w += (self._alpha * h)[:, None] * (x - self.w)
        if self.alpha_lat > 0:
            s_lat = sigma if self.sigma_lat is None else self.sigma_lat
            g = np.exp(-self._grid2 / s_lat**2)
            a_b = a[:, None] if self.a_b == "receiving" else a[best]
            with np.errstate(over="ignore", invalid="ignore"):
                dw = self.alpha_lat * (self.lam * g + (1.0 - self.lam) * a_b) * a[None, :]
                np.fill_diagonal(dw, 0.0)
                self.w_lat += dw
            if self.normalize == "sum":
                self.w_lat /= self.w_lat.sum(axis=1, keepdims=True)
        return best

    def train(
        self,
        X,
        epochs: int,
        rng: np.random.Generator | int | None = None,
        progress: bool = True,
        shuffle: bool = True,
        callback=None,
    ) -> list[dict]:
        """Train on the rows of X (P, dim) for ``epochs`` epochs, each presenting every row
        once in a fresh random order; sigma shrinks linearly over the whole call. Returns
        per-epoch ``{epoch, sigma, wd, entropy, qe, te, lat_row_sum, a_max}`` (map measures
        after the epoch; lat_row_sum: mean total lateral weight into a unit; a_max: largest
        activation on the data). Raises FloatingPointError when the lateral weights
        overflow (possible with normalize="none", eq. 5.3 as written)."""
        epochs = positive_int("epochs", epochs)
        X, _ = self._inputs(X, "X")
        gen = self.rng if rng is None else np.random.default_rng(rng)
        total = epochs * len(X)
        history = []
        bar = None
        if progress:
            bar = tqdm(
                total=epochs, desc=f"STSa {self.rows}x{self.cols}", unit="epoch", leave=False
            )
        s = 0
        try:
            for _ in range(epochs):
                order = gen.permutation(len(X)) if shuffle else np.arange(len(X))
                for i in order:
                    self._sigma = self._sigma_at(s, total)
                    if self.alpha_end is not None:
                        span = max(total - 1, 1)
                        self._alpha = self.alpha + (self.alpha_end - self.alpha) * s / span
                    self.train_step(X[i], self._sigma)
                    s += 1
                self.epochs_trained += 1
                if not np.isfinite(self.w_lat).all():
                    raise FloatingPointError(
                        f"STSa lateral weights overflowed in epoch {self.epochs_trained}: eq. 5.3 "
                        "as "
                        f"written only increases them (normalize='none'); use normalize='sum'"
                    )
                entry = {"epoch": self.epochs_trained, "sigma": self._sigma}
                entry.update(self.measures(X))
                entry["lat_row_sum"] = float(self.w_lat.sum(axis=1).mean())
                entry["a_max"] = float(self.activation(X).max())
                history.append(entry)
                if callback is not None:
                    callback(entry)
                if bar is not None:
                    bar.update(1)
        finally:
            if bar is not None:
                bar.close()
        return history

    # ------------------------------------------------------------------ files
    def params(self) -> dict:
        return {
            "rows": self.rows,
            "cols": self.cols,
            "dim": self.dim,
            "alpha": self.alpha,
            "alpha_end": self.alpha_end,
            "alpha_lat": self.alpha_lat,
            "lam": self.lam,
            "sigma_start": self.sigma_start,
            "sigma_end": self.sigma_end,
            "sigma_lat": self.sigma_lat,
            "a_b": self.a_b,
            "settle_steps": self.settle_steps,
            "normalize": self.normalize,
            "init_scale": self.init_scale,
        }

    def save(self, path: str | os.PathLike, meta: dict | None = None) -> None:
        info = {
            "params": self.params(),
            "epochs_trained": self.epochs_trained,
            "seed": self.seed,
            "sigma": self._sigma,
            "rng_state": self.rng.bit_generator.state,
            "user": dict(self.meta, **(meta or {})),
        }
        save_npz(path, KIND, VERSION, {"w": self.w, "w_lat": self.w_lat}, info)

    @classmethod
    def load(cls, path: str | os.PathLike) -> STSa:
        arrays, meta, _ = load_npz(path, KIND, VERSION, required=("w", "w_lat"))
        where = os.fspath(path)
        try:
            m = cls(**meta["params"], seed=meta.get("seed"))
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(f"{where}: damaged STSa parameters ({exc})") from None
        n = m.n_units
        if arrays["w"].shape != (n, m.dim) or arrays["w_lat"].shape != (n, n):
            raise ModelFileError(
                f"{where}: STSa weights have shape {arrays['w'].shape}/{arrays['w_lat'].shape}, "
                f"expected {(n, m.dim)}/{(n, n)}"
            )
        for name in ("w", "w_lat"):
            if not np.isfinite(arrays[name]).all():
                raise ModelFileError(f"{where}: {name} holds NaN or infinite values")
        m.w = np.ascontiguousarray(arrays["w"], dtype=np.float64)
        m.w_lat = np.ascontiguousarray(arrays["w_lat"], dtype=np.float64)
        m.epochs_trained = int(meta.get("epochs_trained", 0))
        m._sigma = float(meta.get("sigma", m.sigma_end))
        if "rng_state" in meta:
            rng_state_restore(m.rng, meta["rng_state"], where, ModelFileError)
        m.meta = meta.get("user", {})
        return m
