"""CACLA, the continuous actor-critic learning automaton (van Hasselt & Wiering 2007;
thesis 3.1.2, Algorithm 1, eq. 3.5-3.7).

Actor a(s) and critic V(s) are two-layer perceptrons (:class:`~mns_ros.models.mlp.MLP`;
the actor's tanh output bounds actions to [-1, 1]). At every step:

    a~ = a(s) + N(0, sigma^2)                       Gaussian exploration
    a  = clip(a~, -1, 1)                            the action executed (the actor's range)
    delta = r + gamma V(s') - V(s)                  TD error (gamma V(s') = 0 at a terminal s')
    theta_C += alpha_C delta dV(s)/dtheta_C         critic, eq. 3.6
    if delta > 0:  theta_A += alpha_A (a - a(s)) da(s)/dtheta_A      actor, eq. 3.7

Algorithm 1 writes the actor's condition as V_{t+1}(s_t) > V_t(s_t): the critic's value
of s_t rose. After the step of eq. 3.6 that difference is alpha_C delta |dV/dtheta|^2,
whose sign is the sign of delta, so ``delta > 0`` is the same test and needs no second
forward pass. The actor is never pushed away from an action on negative delta.

The actor learns toward the action that was executed, and so judged by the reward: the
explored sample clipped to the actor's tanh range. Learning toward the unclipped sample
would reward the network for outputs beyond what the environment carried out and drive
its tanh units into saturation. :meth:`act` therefore returns the clipped action, and
:meth:`update` expects it (values outside [-1, 1] are rejected).

:meth:`update` takes one transition or a batch of independent transitions (parallel
episodes); for a batch the per-sample updates of Algorithm 1 are summed, each computed
at the same parameters (``batch_mean=True`` averages them instead).

Beyond the thesis, switchable (``variance_scaled=True``, off by default): CACLA+Var
(van Hasselt & Wiering 2007). Plain CACLA moves the actor by the same amount for any
positive delta; +Var keeps a running variance of delta, var <- (1 - beta) var + beta
delta^2, and repeats the actor update ceil(delta / sqrt(var)) times (at most
``max_repeats``), so a rare large improvement counts for more than a small one.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .io import load_npz, save_npz
from .mlp import MLP

KIND = "cacla"
VERSION = 1


class CACLA:
    def __init__(
        self,
        n_state: int,
        n_action: int,
        n_hidden: int = 32,
        alpha_actor: float = 0.01,
        alpha_critic: float = 0.01,
        gamma: float = 0.9,
        sigma: float = 0.2,
        rng: np.random.Generator | int | None = None,
        batch_mean: bool = True,
        n_hidden_critic: int | None = None,
        variance_scaled: bool = False,
        beta: float = 0.01,
        max_repeats: int = 10,
    ):
        for name, v in (("alpha_actor", alpha_actor), ("alpha_critic", alpha_critic)):
            if not v > 0:
                raise ValueError(f"{name} must be > 0, got {v}")
        if not 0.0 <= gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {gamma}")
        if sigma < 0:
            raise ValueError(f"sigma must be >= 0, got {sigma}")
        self.rng = np.random.default_rng(rng)
        self.actor = MLP(n_state, n_hidden, n_action, "tanh", self.rng, init_scale=0.5)
        self.critic = MLP(n_state, n_hidden_critic or n_hidden, 1, "linear", self.rng)
        self.alpha_actor, self.alpha_critic = float(alpha_actor), float(alpha_critic)
        self.gamma, self.sigma = float(gamma), float(sigma)
        self.batch_mean = batch_mean
        self.variance_scaled, self.beta, self.max_repeats = (
            bool(variance_scaled),
            float(beta),
            int(max_repeats),
        )
        self.var = 1.0  # running variance of delta (CACLA+Var)
        self.actor_updates = 0  # how many transitions moved the actor (delta > 0)
        self.transitions = 0

    @property
    def n_state(self) -> int:
        return self.actor.shape[0]

    @property
    def n_action(self) -> int:
        return self.actor.shape[2]

    def act(self, s: np.ndarray, explore: bool = True) -> np.ndarray:
        """The action to execute: a(s), plus Gaussian noise of width sigma when exploring,
        clipped to [-1, 1] (the actor's range). Pass this same action to :meth:`update`."""
        a = self.actor(s)
        if explore and self.sigma > 0:
            a = np.clip(a + self.rng.normal(0.0, self.sigma, a.shape), -1.0, 1.0)
        return a

    def value(self, s: np.ndarray) -> np.ndarray:
        return self.critic(s)[..., 0]

    def update(
        self, s: np.ndarray, a_explored: np.ndarray, r, s_next: np.ndarray, terminal
    ) -> np.ndarray:
        """One step of Algorithm 1 for a transition (or a batch). ``a_explored`` is the
        executed action (as :meth:`act` returns it, within [-1, 1]). Returns delta."""
        s = np.atleast_2d(np.asarray(s, dtype=float))
        s_next = np.atleast_2d(np.asarray(s_next, dtype=float))
        a_explored = np.atleast_2d(np.asarray(a_explored, dtype=float))
        r = np.asarray(r, dtype=float).reshape(-1)
        terminal = np.broadcast_to(np.asarray(terminal, dtype=bool), r.shape)
        if not (s.shape[0] == s_next.shape[0] == a_explored.shape[0] == r.shape[0]):
            raise ValueError("update: s, a, r, s_next must have the same batch size")
        if np.abs(a_explored).max(initial=0.0) > 1.0 + 1e-12:
            raise ValueError(
                "update: actions must be the executed ones, within [-1, 1] "
                "(clip the explored sample before executing it)"
            )
        v = self.value(s)
        v_next = np.where(terminal, 0.0, self.value(s_next))
        delta = r + self.gamma * v_next - v  # eq. 3.5
        scale = 1.0 / len(r) if self.batch_mean else 1.0
        a = self.actor(s)
        self.critic.gradient_step(s, (self.alpha_critic * scale * delta)[:, None])  # eq. 3.6
        up = delta > 0
        if up.any():  # eq. 3.7
            step = self.alpha_actor * scale * (a_explored[up] - a[up])
            if self.variance_scaled:
                # CACLA+Var: ceil(delta / std) repeats of the same step (first order)
                reps = np.minimum(np.ceil(delta[up] / np.sqrt(self.var)), self.max_repeats)
                step = step * reps[:, None]
            self.actor.gradient_step(s[up], step)
        if self.variance_scaled:
            for d in delta:
                self.var = (1.0 - self.beta) * self.var + self.beta * d * d
        self.actor_updates += int(up.sum())
        self.transitions += len(r)
        return delta

    # --- files -----------------------------------------------------------------------
    def arrays(self, prefix: str = "") -> dict[str, np.ndarray]:
        return {**self.actor.arrays(f"{prefix}actor_"), **self.critic.arrays(f"{prefix}critic_")}

    def hyper(self) -> dict[str, Any]:
        return dict(
            alpha_actor=self.alpha_actor,
            alpha_critic=self.alpha_critic,
            gamma=self.gamma,
            sigma=self.sigma,
            batch_mean=self.batch_mean,
            variance_scaled=self.variance_scaled,
            beta=self.beta,
            max_repeats=self.max_repeats,
            var=self.var,
        )

    @classmethod
    def from_arrays(
        cls,
        arrays: dict[str, np.ndarray],
        hyper: dict[str, Any],
        prefix: str = "",
        source: str = "arrays",
        rng: np.random.Generator | int = 0,
    ) -> CACLA:
        """A network from its saved arrays. ``rng`` (a Generator or a seed, default 0)
        drives its exploration noise, so a loaded network explores reproducibly."""
        net = cls.__new__(cls)
        net.rng = np.random.default_rng(rng)
        net.actor = MLP.from_arrays(arrays, "tanh", f"{prefix}actor_", source)
        net.critic = MLP.from_arrays(arrays, "linear", f"{prefix}critic_", source)
        net.alpha_actor = float(hyper.get("alpha_actor", 0.01))
        net.alpha_critic = float(hyper.get("alpha_critic", 0.01))
        net.gamma = float(hyper.get("gamma", 0.9))
        net.sigma = float(hyper.get("sigma", 0.0))
        net.batch_mean = bool(hyper.get("batch_mean", True))
        net.variance_scaled = bool(hyper.get("variance_scaled", False))
        net.beta = float(hyper.get("beta", 0.01))
        net.max_repeats = int(hyper.get("max_repeats", 10))
        net.var = float(hyper.get("var", 1.0))
        net.actor_updates = net.transitions = 0
        return net

    def save(self, path: str, meta: dict[str, Any] | None = None) -> None:
        save_npz(path, KIND, VERSION, self.arrays(), meta={"hyper": self.hyper(), **(meta or {})})

    @classmethod
    def load(cls, path: str, rng: np.random.Generator | int = 0) -> CACLA:
        arrays, meta, _ = load_npz(
            path,
            KIND,
            VERSION,
            required=(
                "actor_W1",
                "actor_b1",
                "actor_W2",
                "actor_b2",
                "critic_W1",
                "critic_b1",
                "critic_W2",
                "critic_b2",
            ),
        )
        return cls.from_arrays(arrays, meta.get("hyper", {}), source=str(path), rng=rng)
