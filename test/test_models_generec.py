"""GeneRec (Table 3.1, eq. 3.19): the compiled kernel against a numpy transcription, the
4-2-4 encoder, files and bad input."""

from __future__ import annotations

import numpy as np
import pytest

from mns_ros.models.generec import GeneRec, reference_step
from mns_ros.models.io import ModelFileError

pytestmark = pytest.mark.unit


def test_kernel_matches_numpy_transcription():
    rng = np.random.default_rng(0)
    X = (rng.random((5, 4)) < 0.5).astype(float)
    Y = rng.random((5, 3))
    g = GeneRec(4, 3, 3, n_nets=2, lam=0.7, seed=1, settle_tol=1e-12, settle_max=5000)
    ref = [(g.W_ih[k].copy(), g.W_ho[k].copy()) for k in range(2)]
    replay = np.random.default_rng()
    replay.bit_generator.state = g.rng.bit_generator.state
    g.train(X, Y, 3, progress=False)
    order = (
        replay.permuted(np.tile(np.arange(5), (3 * 2, 1)), axis=1)
        .reshape(3, 2, 5)
        .transpose(1, 0, 2)
    )
    for k in range(2):
        for i in order[k].ravel():
            reference_step(*ref[k], X[i], Y[i], 0.7, tol=1e-12, max_rounds=5000)
        assert np.allclose(g.W_ih[k], ref[k][0], atol=1e-10)
        assert np.allclose(g.W_ho[k], ref[k][1], atol=1e-10)


def test_settled_minus_phase_is_a_fixed_point():
    g = GeneRec(4, 3, 4, n_nets=3, seed=2, settle_tol=1e-12, settle_max=10000)
    X = np.eye(4)
    o = g.forward(X)
    drive = np.matmul(X, g.W_ih[:, :-1]) + g.W_ih[:, -1, None]
    h = 1 / (1 + np.exp(-(drive + np.matmul(o, np.swapaxes(g.W_ho[:, :-1], 1, 2)))))
    o_again = 1 / (1 + np.exp(-(np.matmul(h, g.W_ho[:, :-1]) + g.W_ho[:, -1, None])))
    assert np.allclose(o, o_again, atol=1e-10)
    assert g.forward(X[1]).shape == (3, 4)


def test_encoder_4_2_4_converges_for_most_nets():
    X = np.eye(4)
    g = GeneRec(4, 2, 4, n_nets=40, lam=0.3, seed=0)
    hist = g.train(X, X, 1500, progress=False, stop_at_success=True)
    ok = hist["converged_epoch"] > 0
    assert ok.mean() >= 0.6
    ev = g.evaluate(X, X)
    assert (ev["pat_succ_F"][ok] == 1.0).all()
    assert set(ev) == {"mse_F", "pat_succ_F", "bit_succ_F"}


def test_files_and_bad_input(tmp_path):
    g = GeneRec(3, 2, 3, n_nets=2)
    g.save(tmp_path / "g.npz")
    h = GeneRec.load(tmp_path / "g.npz")
    assert np.array_equal(h.W_ho, g.W_ho) and h.params() == g.params()
    with pytest.raises(ModelFileError, match="holds a generec, expected a bal"):
        from mns_ros.models.bal import BAL

        BAL.load(tmp_path / "g.npz")
    with pytest.raises(ValueError, match="x: holds NaN"):
        g.forward(np.array([0.0, np.nan, 1.0]))
    with pytest.raises(ValueError, match=r"Y: expected shape \(P >= 1, 3\)"):
        g.train(np.zeros((2, 3)), np.zeros((2, 4)), 1, progress=False)


def test_one_hand_computed_step():
    # 1-1-1 net with plain floats: settle the minus phase to its fixed point, then eq. 3.19.
    import math

    def s(v):
        return 1.0 / (1.0 + math.exp(-v))

    w_ih, b_h, w_ho, b_o, lam, x, t = 0.8, -0.1, 0.6, 0.2, 0.5, 1.0, 0.0
    o = 0.0
    for _ in range(200):
        h = s(w_ih * x + b_h + w_ho * o)
        o = s(w_ho * h + b_o)
    h_minus, o_minus = s(w_ih * x + b_h + w_ho * o), o
    h_plus = s(w_ih * x + b_h + w_ho * t)
    g = GeneRec(1, 1, 1, n_nets=1, lam=lam, settle_tol=1e-14, settle_max=1000)
    g.W_ih[0] = [[w_ih], [b_h]]
    g.W_ho[0] = [[w_ho], [b_o]]
    g.train(np.array([[x]]), np.array([[t]]), 1, progress=False)
    assert np.allclose(
        g.W_ih[0, :, 0], [w_ih + lam * x * (h_plus - h_minus), b_h + lam * (h_plus - h_minus)]
    )
    assert np.allclose(
        g.W_ho[0, :, 0], [w_ho + lam * h_minus * (t - o_minus), b_o + lam * (t - o_minus)]
    )
