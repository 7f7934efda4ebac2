"""Merge self-organising map (MSOM; Strickert and Hammer 2005; thesis 3.2.2, eq. 3.28-3.32):
the F5 (12x12, 16 joint angles) and STSp (16x16, 40 retina values) maps.

Unit i has input weights w_i and context weights c_i (both in R^dim). At step t of a
sequence, with i*(t-1) the previous winner:

    q(t)   = (1 - beta) w_{i*(t-1)} + beta c_{i*(t-1)}                      (eq. 3.30)
    d_i(t) = (1 - alpha) ||s(t) - w_i||^2 + alpha ||q(t) - c_i||^2          (eq. 3.29)
    y_i(t) = exp(-d_i(t))                                                    (eq. 3.28)
    i*(t)  = argmin_i d_i(t)
    dw_i   = gamma h(i, i*) (s(t) - w_i),  dc_i = gamma h(i, i*) (q(t) - c_i)  (eq. 3.31-3.32)
    h(i, i*) = exp(-||r_i - r_i*||^2 / sigma^2)      (r: (row, col) of the unit on the grid)

Choices where the thesis is silent (documented in docs/NEURAL_CORE.md):
- context reset: at the first step of every sequence there is no previous winner and
  q(1) = 0 (the zero vector); the context weights of that step's winner are still trained
  towards it, as eq. 3.32 says for every step;
- a tie in d goes to the lowest unit index;
- sigma shrinks linearly, step by step, from sigma_start at the first presentation of a
  ``train`` call to sigma_end at its last; gamma is constant (Table 5.1 gives one value);
- presentation order: every epoch presents every sequence once, the sequences in a fresh
  random order (``shuffle``), each in its natural order from its start;
- initial weights: uniform in [-init_scale, init_scale] (default 0.1), w and c alike;
- the sequence response is the distance vector d after the last step (the thesis group's
  code does the same); k-WTA over it gives the sparse code.
"""

from __future__ import annotations

import os

import numpy as np
from tqdm import tqdm

from . import _msom_kernels as K
from .io import ModelFileError, load_npz, save_npz
from .metrics import map_measures

KIND = "msom"
VERSION = 1


def _check_rate(name: str, value, low_open: bool = True, high_open: bool = True) -> float:
    v = float(value)
    ok = (v > 0 if low_open else v >= 0) and (v < 1 if high_open else v <= 1)
    if not np.isfinite(v) or not ok:
        lo = "(0" if low_open else "[0"
        hi = "1)" if high_open else "1]"
        raise ValueError(f"{name}: expected a number in {lo}, {hi}, got {value!r}")
    return v


def _check_positive_int(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name}: expected a positive integer, got {value!r}")
    return int(value)


class MSOM:
    """A merge SOM on a rows x cols grid for inputs of ``dim`` components.

    Online use (one message at a time): ``reset()`` at a sequence start, then ``step(s)``
    per input; it returns the distances d (N,) of eq. 3.29, whose k-WTA is the code.
    Offline: ``train(sequences, epochs)``, ``distances(seq)``, ``response(seq)``,
    ``responses(sequences)``, ``winners(seq)``, ``measures(sequences)``.
    """

    def __init__(
        self,
        rows: int,
        cols: int,
        dim: int,
        alpha: float = 0.3,
        beta: float = 0.5,
        gamma: float = 0.1,
        sigma_start: float | None = None,
        sigma_end: float = 0.5,
        seed: int | None = 0,
        init_scale: float = 0.1,
    ):
        self.rows = _check_positive_int("rows", rows)
        self.cols = _check_positive_int("cols", cols)
        self.dim = _check_positive_int("dim", dim)
        self.alpha = _check_rate("alpha", alpha)
        self.beta = _check_rate("beta", beta)
        self.gamma = _check_rate("gamma", gamma, high_open=False)
        if sigma_start is None:
            sigma_start = max(self.rows, self.cols) / 2.0
        for name, v in (("sigma_start", sigma_start), ("sigma_end", sigma_end)):
            if not np.isfinite(float(v)) or float(v) <= 0:
                raise ValueError(f"{name}: expected a positive number, got {v!r}")
        self.sigma_start = float(sigma_start)
        self.sigma_end = float(sigma_end)
        if not np.isfinite(float(init_scale)) or float(init_scale) < 0:
            raise ValueError(f"init_scale: expected a number >= 0, got {init_scale!r}")
        self.init_scale = float(init_scale)
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        n = self.rows * self.cols
        self.w = self.rng.uniform(-self.init_scale, self.init_scale, (n, self.dim))
        self.c = self.rng.uniform(-self.init_scale, self.init_scale, (n, self.dim))
        self.epochs_trained = 0
        self._prev = -1
        self._d = np.empty(n)
        self.meta: dict = {}

    # ------------------------------------------------------------------ shape and inputs
    @property
    def n_units(self) -> int:
        return self.rows * self.cols

    def __repr__(self) -> str:
        return (
            f"MSOM({self.rows}x{self.cols}, dim={self.dim}, alpha={self.alpha}, beta={self.beta}, "
            f"gamma={self.gamma}, epochs_trained={self.epochs_trained})"
        )

    def _check_input(self, s, name: str = "s") -> np.ndarray:
        x = np.asarray(s, dtype=np.float64)
        if x.shape != (self.dim,):
            raise ValueError(f"{name}: expected shape ({self.dim},), got {x.shape}")
        if not np.isfinite(x).all():
            raise ValueError(f"{name}: holds NaN or infinite values")
        return x

    def _pack(self, sequences, name: str = "sequences"):
        """Sequences -> (data (total, dim) float64, starts, lengths)."""
        if isinstance(sequences, np.ndarray) and sequences.ndim == 2:
            raise ValueError(
                f"{name}: expected a list of (T, {self.dim}) arrays; for one sequence pass [seq]"
            )
        seqs = [np.asarray(s, dtype=np.float64) for s in sequences]
        if not seqs:
            raise ValueError(f"{name}: no sequences")
        for i, s in enumerate(seqs):
            if s.ndim != 2 or s.shape[1] != self.dim or s.shape[0] < 1:
                raise ValueError(f"{name}[{i}]: expected shape (T >= 1, {self.dim}), got {s.shape}")
            if not np.isfinite(s).all():
                raise ValueError(f"{name}[{i}]: holds NaN or infinite values")
        lengths = np.array([len(s) for s in seqs], dtype=np.int64)
        starts = np.zeros(len(seqs), dtype=np.int64)
        starts[1:] = np.cumsum(lengths)[:-1]
        return np.ascontiguousarray(np.concatenate(seqs)), starts, lengths

    # ------------------------------------------------------------------ online
    def reset(self) -> None:
        """Start a new sequence: no previous winner, so the next step has q = 0."""
        self._prev = -1

    def step(self, s) -> np.ndarray:
        """Distances d_i(t) (eq. 3.29, shape (N,)) for one input, given the winner of the
        previous step; the new winner becomes the context of the next step. No learning.
        Returns a new array (the caller may keep it)."""
        x = self._check_input(s)
        self._prev = int(K.step(self.w, self.c, x, self._prev, self.alpha, self.beta, self._d))
        return self._d.copy()

    @property
    def last_winner(self) -> int:
        """Winner of the last ``step`` (-1 right after ``reset``)."""
        return self._prev

    # ------------------------------------------------------------------ offline
    def _run(self, sequences, keep_all: bool):
        data, starts, lengths = self._pack(sequences)
        n = self.n_units
        d_all = np.empty((len(data), n)) if keep_all else np.empty((1, n))
        d_last = np.empty((len(starts), n))
        win = np.empty(len(data), dtype=np.int64)
        second = np.empty(len(data), dtype=np.int64)
        qerr = np.empty(len(data))
        K.run(
            self.w,
            self.c,
            data,
            starts,
            lengths,
            self.alpha,
            self.beta,
            d_all,
            keep_all,
            d_last,
            win,
            second,
            qerr,
        )
        return d_all, d_last, win, second, qerr, starts, lengths

    def distances(self, seq) -> np.ndarray:
        """(T, N): d(t) for every step of one sequence, from a reset context. Leaves the
        online state (``step``) untouched."""
        return self._run([seq], True)[0]

    def activations(self, seq) -> np.ndarray:
        """(T, N): y(t) = exp(-d(t)) (eq. 3.28)."""
        return np.exp(-self.distances(seq))

    def response(self, seq) -> np.ndarray:
        """(N,): the sequence response, d after its last step."""
        return self._run([seq], False)[1][0]

    def responses(self, sequences) -> np.ndarray:
        """(n, N): the response of each sequence (each from a reset context)."""
        return self._run(sequences, False)[1]

    def winners(self, seq) -> np.ndarray:
        """(T,): the winner of every step of one sequence."""
        return self._run([seq], False)[2]

    def measures(self, sequences) -> dict[str, float]:
        """WD, entropy, QE, TE (mns_ros.models.metrics) over every step of the sequences,
        with the weights frozen."""
        _, _, win, second, qerr, _, _ = self._run(sequences, False)
        return map_measures(win, second, qerr, self.n_units, self.cols)

    def train(
        self,
        sequences,
        epochs: int,
        rng: np.random.Generator | int | None = None,
        progress: bool = True,
        shuffle: bool = True,
        callback=None,
    ) -> list[dict]:
        """Train on ``sequences`` (list of (T, dim) arrays) for ``epochs`` epochs (see the
        module docstring for the order and the sigma schedule). Returns the history: per
        epoch ``{epoch, sigma, wd, entropy, qe, te}``, measured on the winners of that
        epoch while it learned. ``callback(entry)`` is called after every epoch. ``rng``
        defaults to the map's own generator (seeded at construction)."""
        epochs = _check_positive_int("epochs", epochs)
        data, starts, lengths = self._pack(sequences)
        gen = self.rng if rng is None else np.random.default_rng(rng)
        per_epoch = int(lengths.sum())
        total = per_epoch * epochs
        win = np.empty(per_epoch, dtype=np.int64)
        second = np.empty(per_epoch, dtype=np.int64)
        qerr = np.empty(per_epoch)
        history: list[dict] = []
        bar = _progress(epochs, f"MSOM {self.rows}x{self.cols}", progress)
        s = 0
        try:
            for _e in range(epochs):
                order = gen.permutation(len(starts)) if shuffle else np.arange(len(starts))
                s = K.train_epoch(
                    self.w,
                    self.c,
                    data,
                    starts,
                    lengths,
                    order.astype(np.int64),
                    self.alpha,
                    self.beta,
                    self.gamma,
                    self.cols,
                    self.sigma_start,
                    self.sigma_end,
                    s,
                    total,
                    win,
                    second,
                    qerr,
                )
                self.epochs_trained += 1
                entry = {"epoch": self.epochs_trained, "sigma": self._sigma_at(s - 1, total)}
                entry.update(map_measures(win, second, qerr, self.n_units, self.cols))
                history.append(entry)
                if callback is not None:
                    callback(entry)
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(wd=f"{entry['wd']:.2f}", qe=f"{entry['qe']:.3f}")
        finally:
            if bar is not None:
                bar.close()
        self.reset()
        return history

    def _sigma_at(self, s: int, total: int) -> float:
        span = max(total - 1, 1)
        return self.sigma_start + (self.sigma_end - self.sigma_start) * min(s, span) / span

    # ------------------------------------------------------------------ files
    def params(self) -> dict:
        return {
            "rows": self.rows,
            "cols": self.cols,
            "dim": self.dim,
            "alpha": self.alpha,
            "beta": self.beta,
            "gamma": self.gamma,
            "sigma_start": self.sigma_start,
            "sigma_end": self.sigma_end,
            "init_scale": self.init_scale,
        }

    def save(self, path: str | os.PathLike, meta: dict | None = None) -> None:
        """One ``.npz`` file (kind ``msom``): weights, parameters, epochs trained, the
        generator state (so training resumes reproducibly) and any extra ``meta``."""
        info = {
            "params": self.params(),
            "epochs_trained": self.epochs_trained,
            "seed": self.seed,
            "rng_state": self.rng.bit_generator.state,
            "user": dict(meta or {}),
        }
        save_npz(path, KIND, VERSION, {"w": self.w, "c": self.c}, info)

    @classmethod
    def load(cls, path: str | os.PathLike) -> MSOM:
        """Read a file written by :meth:`save`; ModelFileError if it is not one."""
        arrays, meta, _ = load_npz(path, KIND, VERSION, required=("w", "c"))
        try:
            p = meta["params"]
            m = cls(
                p["rows"],
                p["cols"],
                p["dim"],
                p["alpha"],
                p["beta"],
                p["gamma"],
                p["sigma_start"],
                p["sigma_end"],
                seed=meta.get("seed"),
                init_scale=p["init_scale"],
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(f"{os.fspath(path)}: damaged MSOM parameters ({exc})") from None
        shape = (m.n_units, m.dim)
        if arrays["w"].shape != shape or arrays["c"].shape != shape:
            raise ModelFileError(
                f"{os.fspath(path)}: MSOM weights have shape {arrays['w'].shape}/"
                f"{arrays['c'].shape}, expected {shape}"
            )
        m.w = np.ascontiguousarray(arrays["w"], dtype=np.float64)
        m.c = np.ascontiguousarray(arrays["c"], dtype=np.float64)
        if not (np.isfinite(m.w).all() and np.isfinite(m.c).all()):
            raise ModelFileError(f"{os.fspath(path)}: MSOM weights hold NaN or infinite values")
        m.epochs_trained = int(meta.get("epochs_trained", 0))
        if "rng_state" in meta:
            try:
                m.rng.bit_generator.state = meta["rng_state"]
            except (TypeError, ValueError, KeyError):
                raise ModelFileError(f"{os.fspath(path)}: damaged generator state") from None
        m.meta = meta.get("user", {})
        return m


def reference_train_step(
    w: np.ndarray,
    c: np.ndarray,
    s: np.ndarray,
    prev: int,
    alpha: float,
    beta: float,
    gamma: float,
    sigma: float,
    cols: int,
) -> int:
    """One training step in plain per-step numpy, eq. 3.29-3.32 written out as array
    expressions: the reference the compiled kernel is tested and benchmarked against.
    Updates w, c in place and returns the winner."""
    q = np.zeros(w.shape[1]) if prev < 0 else (1.0 - beta) * w[prev] + beta * c[prev]
    d = (1.0 - alpha) * ((s - w) ** 2).sum(axis=1) + alpha * ((q - c) ** 2).sum(axis=1)
    best = int(np.argmin(d))
    idx = np.arange(w.shape[0])
    g2 = (idx // cols - best // cols) ** 2 + (idx % cols - best % cols) ** 2
    h = gamma * np.exp(-g2 / sigma**2)
    w += h[:, None] * (s - w)
    c += h[:, None] * (q - c)
    return best


def _progress(total: int, desc: str, enabled: bool):
    if not enabled:
        return None

    return tqdm(total=total, desc=desc, unit="epoch", leave=False, dynamic_ncols=True)
