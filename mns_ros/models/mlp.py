"""Two-layer perceptron (one hidden layer of tanh units), the function approximator of
the CACLA actor and critic (thesis 3.1.2: "typically, standard two-layer perceptrons").

    h = tanh(W1 x + b1),   y = f(W2 h + b2),   f = identity (critic) or tanh (actor)

Works on one input (n_in,) or a batch (B, n_in). :meth:`gradient_step` moves the weights
along ``sum_b g_b . dy_b/dtheta`` for per-sample output "directions" g (B, n_out): with
g = alpha * delta it is eq. 3.6 for the critic, with g = alpha * (a~ - a) eq. 3.7 for the
actor. Pure numpy.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .io import ModelFileError, load_npz, save_npz

KIND = "mlp"
VERSION = 1
OUTPUTS = ("linear", "tanh")


class MLP:
    def __init__(
        self,
        n_in: int,
        n_hidden: int,
        n_out: int,
        output: str = "linear",
        rng: np.random.Generator | int | None = None,
        init_scale: float = 1.0,
    ):
        for name, v in (("n_in", n_in), ("n_hidden", n_hidden), ("n_out", n_out)):
            if int(v) < 1:
                raise ValueError(f"{name} must be >= 1, got {v}")
        if output not in OUTPUTS:
            raise ValueError(f"output must be one of {', '.join(OUTPUTS)}, got '{output}'")
        rng = np.random.default_rng(rng)
        self.output = output
        # Fan-in scaled uniform init ("small random values", Alg. 1).
        self.W1 = rng.uniform(-1, 1, (n_hidden, n_in)) * init_scale / np.sqrt(n_in)
        self.b1 = np.zeros(n_hidden)
        self.W2 = rng.uniform(-1, 1, (n_out, n_hidden)) * init_scale / np.sqrt(n_hidden)
        self.b2 = np.zeros(n_out)

    @property
    def shape(self) -> tuple[int, int, int]:
        return self.W1.shape[1], self.W1.shape[0], self.W2.shape[0]

    def _check(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape[-1] != self.shape[0] or x.ndim not in (1, 2):
            raise ValueError(
                f"MLP input must be ({self.shape[0]},) or (B, {self.shape[0]}), got {x.shape}"
            )
        return x

    def forward(self, x: np.ndarray) -> np.ndarray:
        """y for x (n_in,) -> (n_out,) or (B, n_in) -> (B, n_out)."""
        return self._forward(self._check(x))[1]

    __call__ = forward

    def _forward(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        h = np.tanh(x @ self.W1.T + self.b1)
        z = h @ self.W2.T + self.b2
        return h, (np.tanh(z) if self.output == "tanh" else z)

    def gradient_step(self, x: np.ndarray, g: np.ndarray) -> None:
        """theta += sum over the batch of g_b . dy(x_b)/dtheta (g already holds the
        learning rate and the TD error or the exploration offset)."""
        x = self._check(x)
        single = x.ndim == 1
        X = x[None] if single else x
        G = np.asarray(g, dtype=float).reshape(X.shape[0], self.shape[2])
        h, y = self._forward(X)
        gz = G * (1.0 - y * y) if self.output == "tanh" else G  # (B, n_out)
        gh = (gz @ self.W2) * (1.0 - h * h)  # (B, n_hidden)
        self.W2 += gz.T @ h
        self.b2 += gz.sum(axis=0)
        self.W1 += gh.T @ X
        self.b1 += gh.sum(axis=0)

    # --- files -----------------------------------------------------------------------
    def arrays(self, prefix: str = "") -> dict[str, np.ndarray]:
        return {
            f"{prefix}W1": self.W1,
            f"{prefix}b1": self.b1,
            f"{prefix}W2": self.W2,
            f"{prefix}b2": self.b2,
        }

    @classmethod
    def from_arrays(
        cls, arrays: dict[str, np.ndarray], output: str, prefix: str = "", source: str = "arrays"
    ) -> MLP:
        try:
            W1, b1, W2, b2 = (
                np.asarray(arrays[f"{prefix}{k}"], dtype=float) for k in ("W1", "b1", "W2", "b2")
            )
        except KeyError as exc:
            raise ModelFileError(f"{source}: missing MLP weights {exc}") from None
        if (
            W1.ndim != 2
            or W2.ndim != 2
            or b1.shape != (W1.shape[0],)
            or W2.shape[1] != W1.shape[0]
            or b2.shape != (W2.shape[0],)
        ):
            raise ModelFileError(
                f"{source}: MLP weights of inconsistent shapes "
                f"{W1.shape}, {b1.shape}, {W2.shape}, {b2.shape}"
            )
        net = cls.__new__(cls)
        if output not in OUTPUTS:
            raise ModelFileError(f"{source}: unknown MLP output '{output}'")
        net.output, net.W1, net.b1, net.W2, net.b2 = (
            output,
            W1.copy(),
            b1.copy(),
            W2.copy(),
            b2.copy(),
        )
        return net

    def save(self, path: str, meta: dict[str, Any] | None = None) -> None:
        save_npz(path, KIND, VERSION, self.arrays(), meta={"output": self.output, **(meta or {})})

    @classmethod
    def load(cls, path: str) -> MLP:
        arrays, meta, _ = load_npz(path, KIND, VERSION, required=("W1", "b1", "W2", "b2"))
        return cls.from_arrays(arrays, meta.get("output", "linear"), source=str(path))
