"""Learning as experience comes (mns_ros.models.online) is the batch learning, one grasp
at a time: each online update equals its batch counterpart or the equations written out."""

from __future__ import annotations

import numpy as np
import pytest

from mns_ros.models.bal import BAL, reference_step
from mns_ros.models.msom import MSOM, reference_train_step
from mns_ros.models.online import (
    ReplayMemory,
    bal_learn,
    experience_schedule,
    msom_learn,
    stsa_learn,
)
from mns_ros.models.som import STSa

pytestmark = pytest.mark.unit


def test_msom_online_presentation_is_one_batch_epoch_and_the_equations():
    rng = np.random.default_rng(3)
    seq = rng.uniform(-1, 1, (12, 5))
    a = MSOM(4, 5, 5, alpha=0.3, beta=0.7, gamma=0.1, sigma_start=1.7, sigma_end=1.7, seed=1)
    b = MSOM(4, 5, 5, alpha=0.3, beta=0.7, gamma=0.1, sigma_start=1.7, sigma_end=1.7, seed=1)
    c = MSOM(4, 5, 5, alpha=0.3, beta=0.7, gamma=0.1, seed=1)
    out = msom_learn(a, seq, 1.7)
    b.train([seq], 1, progress=False, shuffle=False)
    np.testing.assert_array_equal(a.w, b.w)
    np.testing.assert_array_equal(a.c, b.c)
    w, cc, prev, winners = c.w.copy(), c.c.copy(), -1, []
    for s in seq:
        prev = reference_train_step(w, cc, s, prev, 0.3, 0.7, 0.1, 1.7, 5)
        winners.append(prev)
    np.testing.assert_allclose(a.w, w, atol=1e-12)
    np.testing.assert_allclose(a.c, cc, atol=1e-12)
    assert out["winners"].tolist() == winners


def test_bal_online_presentation_of_one_pair_is_the_equations():
    x = np.zeros(6)
    x[[1, 4]] = 1.0
    y = np.zeros(5)
    y[2] = 1.0
    bal = BAL(6, 4, 5, n_nets=1, lam=0.3, seed=2)
    W = [w[0].copy() for w in (bal.W_IH, bal.W_HO, bal.W_OH, bal.W_HI)]
    bal_learn(bal, x[None], y[None], epochs=1)
    reference_step(*W, x, y, *bal.rates)
    for got, want in zip((bal.W_IH, bal.W_HO, bal.W_OH, bal.W_HI), W):
        np.testing.assert_allclose(got[0], want, atol=1e-12)


def test_stsa_online_presentation_is_one_batch_step():
    x = np.random.default_rng(0).random(8)
    kw = dict(alpha=0.1, alpha_lat=0.5, lam=0.01, sigma_start=1.5, sigma_end=1.5, seed=4)
    a, b = STSa(3, 3, 8, **kw), STSa(3, 3, 8, **kw)
    before = int(np.argmin(((x - a.w) ** 2).sum(1)))
    assert stsa_learn(a, x, 1.5) == before  # the winner it learned around
    b.train(x[None], 1, progress=False, shuffle=False)
    np.testing.assert_array_equal(a.w, b.w)
    np.testing.assert_array_equal(a.w_lat, b.w_lat)


def test_experience_schedule_and_bounded_replay():
    assert experience_schedule(8.0, 0.5, 0, 100) == 8.0
    assert experience_schedule(8.0, 0.5, 50, 100) == pytest.approx(4.25)
    assert experience_schedule(8.0, 0.5, 100, 100) == experience_schedule(8.0, 0.5, 999, 100) == 0.5
    mem = ReplayMemory(3)
    for i in range(10):
        mem.add(i)
    assert mem.items() == [7, 8, 9] and len(mem) == 3
    picked = mem.sample(5, np.random.default_rng(0))
    assert sorted(picked) == [7, 8, 9]
    # passes: whole shuffled passes over a small memory until k are drawn
    drawn = mem.passes(8, np.random.default_rng(1))
    assert len(drawn) == 8 and sorted(drawn[:3]) == sorted(drawn[3:6]) == [7, 8, 9]
    assert ReplayMemory(2).passes(4, np.random.default_rng(0)) == []
