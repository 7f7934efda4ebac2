"""A plain backpropagation network, the baseline beside BAL's visual-to-motor direction
(issue 15): n_x - n_h - n_y sigmoid units with biases, trained online (pattern by
pattern, a fresh random order every epoch) by gradient descent on the squared error

    h = s(W1' [x;1]),  o = s(W2' [h;1]),  E = 1/2 |t - o|^2
    d_o = (t - o) o (1 - o),  d_h = (W2[:n_h] d_o) h (1 - h)
    W2 += lam [h;1] d_o',  W1 += lam [x;1] d_h'

Weights start from N(0, 1/sqrt(fan_in + 1)), as BAL's ``fan_in`` reading. Unlike BAL,
the hidden layer is error-driven and the mapping goes one way only. Pure numpy.
"""

from __future__ import annotations

import numpy as np


def _sigmoid(v: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-v))


class BackpropNet:
    def __init__(self, n_x: int, n_h: int, n_y: int, lam: float = 0.2, seed: int | None = 0):
        for name, v in (("n_x", n_x), ("n_h", n_h), ("n_y", n_y)):
            if int(v) < 1:
                raise ValueError(f"{name}: expected a positive integer, got {v!r}")
        if not np.isfinite(lam) or lam <= 0:
            raise ValueError(f"lam: expected a positive number, got {lam!r}")
        self.n_x, self.n_h, self.n_y = int(n_x), int(n_h), int(n_y)
        self.lam = float(lam)
        self.rng = np.random.default_rng(seed)
        self.W1 = self.rng.normal(0.0, 1.0 / np.sqrt(self.n_x + 1.0), (self.n_x + 1, self.n_h))
        self.W2 = self.rng.normal(0.0, 1.0 / np.sqrt(self.n_h + 1.0), (self.n_h + 1, self.n_y))
        self.epochs_trained = 0

    def _check(self, X, n: int, name: str) -> np.ndarray:
        a = np.asarray(X, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] != n:
            raise ValueError(f"{name}: expected shape (P, {n}), got {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError(f"{name}: holds NaN or infinite values")
        return a

    def forward(self, X) -> np.ndarray:
        """Outputs (P, n_y) of inputs X (P, n_x)."""
        X = self._check(X, self.n_x, "X")
        h = _sigmoid(X @ self.W1[:-1] + self.W1[-1])
        return _sigmoid(h @ self.W2[:-1] + self.W2[-1])

    def evaluate(self, X, Y) -> dict[str, float]:
        """mse, pat_succ and bit_succ (each unit judged by the correct half of [0, 1])."""
        o = self.forward(X)
        Y = self._check(Y, self.n_y, "Y")
        ok = (o > 0.5) == (Y > 0.5)
        return {
            "mse": float(((o - Y) ** 2).sum(axis=1).mean()),
            "pat_succ": float(ok.all(axis=1).mean()),
            "bit_succ": float(ok.mean()),
        }

    def train(self, X, Y, epochs: int) -> None:
        """``epochs`` epochs of online gradient descent on the pairs (X, Y)."""
        X = self._check(X, self.n_x, "X")
        Y = self._check(Y, self.n_y, "Y")
        if len(X) != len(Y):
            raise ValueError(f"X and Y: expected as many rows, got {len(X)} and {len(Y)}")
        W1, W2, lam, n_h = self.W1, self.W2, self.lam, self.n_h
        for _ in range(int(epochs)):
            for i in self.rng.permutation(len(X)):
                x, t = X[i], Y[i]
                h = _sigmoid(x @ W1[:-1] + W1[-1])
                o = _sigmoid(h @ W2[:-1] + W2[-1])
                d_o = (t - o) * o * (1.0 - o)
                d_h = (W2[:n_h] @ d_o) * h * (1.0 - h)
                W2[:-1] += lam * np.outer(h, d_o)
                W2[-1] += lam * d_o
                nz = np.flatnonzero(x)  # sparse binary codes: only active inputs change
                W1[nz] += lam * np.outer(x[nz], d_h)
                W1[-1] += lam * d_h
            self.epochs_trained += 1
