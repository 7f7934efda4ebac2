"""MLP and CACLA (thesis 3.1.2, Algorithm 1): a hand-computed update, the sign rule of
the actor update, a 1-D continuous task solved, and the model file round trip."""

import numpy as np
import pytest

from mns_ros.models.cacla import CACLA
from mns_ros.models.io import ModelFileError
from mns_ros.models.mlp import MLP

pytestmark = pytest.mark.unit


def tiny(w1, b1, w2, b2, output):
    net = MLP(1, 1, 1, output, rng=0)
    net.W1[:], net.b1[:], net.W2[:], net.b2[:] = w1, b1, w2, b2
    return net


def test_hand_computed_cacla_step():
    # critic V(s) = 0.5 tanh(0.8 s + 0.1) + 0.2; actor a(s) = tanh(-0.3 tanh(0.4 s) + 0.05)
    agent = CACLA(1, 1, n_hidden=1, alpha_actor=0.1, alpha_critic=0.2, gamma=0.9, sigma=0.0)
    agent.critic = tiny(0.8, 0.1, 0.5, 0.2, "linear")
    agent.actor = tiny(0.4, 0.0, -0.3, 0.05, "tanh")
    s, s2, r, a_tilde = 1.0, -0.5, 1.0, 0.3
    hc = np.tanh(0.9)  # critic hidden at s
    V = 0.5 * hc + 0.2
    V2 = 0.5 * np.tanh(0.8 * -0.5 + 0.1) + 0.2
    delta = r + 0.9 * V2 - V  # eq. 3.5
    ha = np.tanh(0.4)
    a = np.tanh(-0.3 * ha + 0.05)
    got = agent.update([s], [a_tilde], r, [s2], False)
    assert got[0] == pytest.approx(delta)
    assert delta > 0
    # eq. 3.6: theta_C += alpha delta dV/dtheta_C
    g = 0.2 * delta
    assert agent.critic.b2[0] == pytest.approx(0.2 + g)
    assert agent.critic.W2[0, 0] == pytest.approx(0.5 + g * hc)
    assert agent.critic.b1[0] == pytest.approx(0.1 + g * 0.5 * (1 - hc**2))
    assert agent.critic.W1[0, 0] == pytest.approx(0.8 + g * 0.5 * (1 - hc**2) * s)
    # eq. 3.7: theta_A += alpha (a~ - a) da/dtheta_A (tanh output unit)
    ga = 0.1 * (a_tilde - a) * (1 - a**2)
    assert agent.actor.b2[0] == pytest.approx(0.05 + ga)
    assert agent.actor.W2[0, 0] == pytest.approx(-0.3 + ga * ha)
    assert agent.actor.W1[0, 0] == pytest.approx(0.4 + ga * -0.3 * (1 - ha**2) * s)


def test_actor_moves_only_on_positive_td_error():
    agent = CACLA(3, 2, n_hidden=5, sigma=0.0, rng=1)
    s = np.ones((4, 3))
    before = agent.actor.arrays()
    before = {k: v.copy() for k, v in before.items()}
    critic_before = agent.critic.W2.copy()
    # a reward far below V(s): delta < 0 for every sample
    delta = agent.update(s, np.full((4, 2), 0.9), np.full(4, -100.0), s, True)
    assert (delta < 0).all()
    for k, v in agent.actor.arrays().items():
        np.testing.assert_array_equal(v, before[k])
    assert not np.array_equal(agent.critic.W2, critic_before)  # the critic still learned
    delta = agent.update(s, np.full((4, 2), 0.9), np.full(4, 100.0), s, True)
    assert (delta > 0).all()
    assert not np.array_equal(agent.actor.W2, before["W2"])
    assert agent.actor_updates == 4 and agent.transitions == 8


def run_toy(agent, episodes, rng, explore):
    """1-D reaching: state (x, goal) in [-1, 1]^2, action moves x by 0.25 a per step,
    reward -|x' - goal|, 8 steps. Returns the final distances of a batch."""
    x = rng.uniform(-1, 1, episodes)
    goal = rng.uniform(-0.8, 0.8, episodes)
    for _ in range(8):
        s = np.stack([x, goal], axis=1)
        a = agent.act(s, explore=explore)[:, 0]
        x2 = np.clip(x + 0.25 * np.clip(a, -1, 1), -1, 1)
        r = -np.abs(x2 - goal)
        if explore:
            agent.update(s, a[:, None], r, np.stack([x2, goal], axis=1), False)
        x = x2
    return np.abs(x - goal)


def test_cacla_solves_one_dimensional_reaching():
    rng = np.random.default_rng(0)
    agent = CACLA(
        2,
        1,
        n_hidden=16,
        alpha_actor=0.05,
        alpha_critic=0.05,
        gamma=0.8,
        sigma=0.3,
        rng=0,
        batch_mean=False,
    )
    untrained = run_toy(agent, 500, np.random.default_rng(99), explore=False)
    assert (untrained < 0.05).mean() < 0.3
    for it in range(600):
        agent.sigma = 0.3 * (1 - it / 600) + 0.03
        run_toy(agent, 16, rng, explore=True)
    final = run_toy(agent, 500, np.random.default_rng(99), explore=False)
    # stated success level: 90 % of held-out episodes end within 5 cm of 2 m of track
    assert (final < 0.05).mean() >= 0.9, f"success {(final < 0.05).mean():.2f}"


def test_save_load_round_trip(tmp_path):
    agent = CACLA(4, 3, n_hidden=7, gamma=0.7, sigma=0.1, rng=3)
    path = tmp_path / "agent.npz"
    agent.save(path, meta={"note": "x"})
    back = CACLA.load(path)
    s = np.random.default_rng(0).normal(size=(5, 4))
    np.testing.assert_array_equal(back.actor(s), agent.actor(s))
    np.testing.assert_array_equal(back.value(s), agent.value(s))
    assert back.gamma == 0.7
    agent.actor.save(tmp_path / "mlp.npz")
    with pytest.raises(ModelFileError, match="holds a mlp, expected a cacla"):
        CACLA.load(tmp_path / "mlp.npz")


def test_bad_arguments():
    with pytest.raises(ValueError, match="n_hidden must be >= 1"):
        MLP(2, 0, 1)
    with pytest.raises(ValueError, match="output must be one of"):
        MLP(2, 2, 1, "relu")
    with pytest.raises(ValueError, match=r"MLP input must be \(3,\)"):
        MLP(3, 2, 1)(np.zeros(4))
    with pytest.raises(ValueError, match="gamma must be in"):
        CACLA(2, 1, gamma=1.5)


def test_cacla_var_scales_the_actor_step_by_the_size_of_the_improvement():
    plain = CACLA(1, 1, n_hidden=1, alpha_actor=0.1, sigma=0.0, rng=0)
    var = CACLA(1, 1, n_hidden=1, alpha_actor=0.1, sigma=0.0, rng=0, variance_scaled=True)
    var.var = 0.01  # std 0.1: a delta near 1 counts about 10 times
    for agent in (plain, var):
        agent.critic = tiny(0.0, 0.0, 0.0, 0.0, "linear")  # V = 0, so delta = r
        agent.actor = tiny(0.5, 0.0, 0.5, 0.0, "tanh")
    plain.update([1.0], [0.9], 1.0, [1.0], True)
    var.update([1.0], [0.9], 1.0, [1.0], True)
    moved_plain = plain.actor.b2[0]
    moved_var = var.actor.b2[0]
    assert moved_var == pytest.approx(10 * moved_plain)
    assert var.var > 0.01  # the running variance took delta^2 in


def test_actor_learns_toward_the_executed_clipped_action():
    # a(s) near 1 with wide noise: every explored action must be executable (in [-1, 1])
    agent = CACLA(2, 3, n_hidden=4, sigma=2.0, rng=1)
    a = agent.act(np.zeros((200, 2)), explore=True)
    assert np.abs(a).max() <= 1.0 and np.isclose(np.abs(a), 1.0).mean() > 0.3
    with pytest.raises(ValueError, match="executed ones, within"):
        agent.update(np.zeros((1, 2)), [[1.5, 0.0, 0.0]], 1.0, np.zeros((1, 2)), True)


def test_loaded_network_explores_reproducibly(tmp_path):
    agent = CACLA(2, 2, sigma=0.3, rng=4)
    agent.save(tmp_path / "a.npz")
    s = np.zeros((3, 2))
    draws = [CACLA.load(tmp_path / "a.npz", rng=7).act(s) for _ in range(2)]
    np.testing.assert_array_equal(draws[0], draws[1])
    assert not np.array_equal(draws[0], CACLA.load(tmp_path / "a.npz", rng=8).act(s))
