"""BAL (Table 3.2, eq. 3.22-3.23): hand-computed updates, the compiled kernel against a
numpy transcription, learning a 1:1 association, resuming, files and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mns_ros.models.bal import BAL, reference_step
from mns_ros.models.io import ModelFileError
from mns_ros.models.kwta import kwta
from mns_ros.models.metrics import association_measures

pytestmark = pytest.mark.unit


def s(v):
    return 1.0 / (1.0 + math.exp(-v))


def test_two_hand_computed_steps():
    # 1-1-1 net, two pairs presented in the given order (the second step takes the fused
    # update-and-propagate path of the kernel).
    lam = 0.5
    b = BAL(1, 1, 1, n_nets=1, lam=lam, seed=0)
    w = {
        "IH": [0.3, -0.2],
        "HO": [0.5, 0.1],
        "OH": [-0.4, 0.2],
        "HI": [0.7, -0.3],
    }  # [weight, bias]
    for name, (weight, bias) in w.items():
        getattr(b, f"W_{name}")[0, :, 0] = [weight, bias]
    pairs = [(1.0, 0.0), (0.0, 1.0)]
    for x, y in pairs:
        IH, HO, OH, HI = (w[k] for k in ("IH", "HO", "OH", "HI"))
        hF = s(IH[0] * x + IH[1])
        yF = s(HO[0] * hF + HO[1])
        hB = s(OH[0] * y + OH[1])
        xB = s(HI[0] * hB + HI[1])
        w = {
            "IH": [IH[0] + lam * x * (hB - hF), IH[1] + lam * (hB - hF)],
            "HO": [HO[0] + lam * hF * (y - yF), HO[1] + lam * (y - yF)],
            "OH": [OH[0] + lam * y * (hF - hB), OH[1] + lam * (hF - hB)],
            "HI": [HI[0] + lam * hB * (x - xB), HI[1] + lam * (x - xB)],
        }
    b.train(np.array([[1.0], [0.0]]), np.array([[0.0], [1.0]]), 1, progress=False, shuffle=False)
    for name, expected in w.items():
        assert np.allclose(getattr(b, f"W_{name}")[0, :, 0], expected, atol=1e-15), name


def test_kernel_matches_numpy_transcription_for_every_net():
    rng = np.random.default_rng(0)
    X = (rng.random((6, 7)) < 0.4).astype(float)
    Y = rng.random((6, 5))  # dense targets take the other branches
    b = BAL(7, 4, 5, n_nets=3, lam=0.6, lam_hidden=0.3, seed=2)
    ref = [[getattr(b, n)[k].copy() for n in ("W_IH", "W_HO", "W_OH", "W_HI")] for k in range(3)]
    replay = np.random.default_rng()
    replay.bit_generator.state = b.rng.bit_generator.state
    b.train(X, Y, 4, progress=False)
    order = (
        replay.permuted(np.tile(np.arange(6), (4 * 3, 1)), axis=1)
        .reshape(4, 3, 6)
        .transpose(1, 0, 2)
    )
    for k in range(3):
        for i in order[k].ravel():
            reference_step(*ref[k], X[i], Y[i], 0.3, 0.6)
        for n, W in zip(("W_IH", "W_HO", "W_OH", "W_HI"), ref[k]):
            assert np.allclose(getattr(b, n)[k], W, atol=1e-13), (k, n)


def _pairs(seed=0, n=10, dim=32, k=4):
    rng = np.random.default_rng(seed)
    return kwta(rng.random((n, dim)), k).astype(float), kwta(rng.random((n, dim)), k).astype(float)


def test_learns_a_one_to_one_association_both_ways():
    X, Y = _pairs()
    b = BAL(32, 40, 32, n_nets=6, lam=0.5, seed=1)
    before = b.evaluate(X, Y)
    seen = []
    hist = b.train(
        X,
        Y,
        400,
        progress=False,
        callback=lambda e, m: (
            seen.append(e) if e % 100 else seen.append((e, b.evaluate(X, Y)["mse_F"], m["mse_F"]))
        ),
    )
    after = b.evaluate(X, Y)
    assert [s if isinstance(s, int) else s[0] for s in seen] == list(range(1, 401))
    for _e, now, reported in (s for s in seen if not isinstance(s, int)):
        np.testing.assert_array_equal(now, reported)  # the callback sees its epoch's weights
    assert (before["pat_succ_F"] < 0.5).all() and (before["pat_succ_B"] < 0.5).all()
    for key in ("pat_succ_F", "pat_succ_B", "bit_succ_F", "bit_succ_B"):
        assert (after[key] == 1.0).all(), key
    assert (after["mse_F"] < before["mse_F"]).all() and (after["mse_B"] < before["mse_B"]).all()
    assert ((hist["converged_epoch"] > 0) & (hist["converged_epoch"] <= 400)).all()
    assert hist["pat_succ_F"].shape == (400, 6)
    np.testing.assert_array_equal(hist["mse_B"][-1], after["mse_B"])
    # forward/backward are the activations the measures are taken on
    _, yF = b.forward(X)
    _, xB = b.backward(Y)
    m_F, m_B = association_measures(yF, Y), association_measures(xB, X)
    assert np.allclose(m_F["mse"], after["mse_F"]) and np.allclose(
        m_B["pat_succ"], after["pat_succ_B"]
    )
    hF1, yF1 = b.forward(X[3])
    assert hF1.shape == (6, 40) and np.allclose(yF1, yF[:, 3])
    one = b.select(2)
    assert one.n_nets == 1 and np.allclose(one.backward(Y)[1][0], xB[2])


def test_hidden_net_inputs_of_the_encoder_are_conserved():
    # With one-hot patterns x = y = e_i, eq. 3.22-3.23 change eta^F_i and eta^B_i of every
    # hidden unit by opposite amounts: their sum is fixed at its initial value, so the
    # hidden codes converge to s(sum / 2), set by the initial weights alone.
    X = np.eye(4)
    b = BAL(4, 2, 4, n_nets=20, lam=0.9, seed=3)

    def sums(net):
        return (net.W_IH[:, :4, :] + net.W_IH[:, 4:, :]) + (net.W_OH[:, :4, :] + net.W_OH[:, 4:, :])

    start = sums(b)
    b.train(X, X, 300, progress=False)
    assert np.allclose(sums(b), start, atol=1e-10)
    hF, _ = b.forward(X)
    hB, _ = b.backward(X)
    np.testing.assert_allclose(hF, hB, atol=1e-6)
    np.testing.assert_allclose(hF, 1 / (1 + np.exp(-start / 2)), atol=1e-6)


def test_stop_at_success_freezes_converged_nets():
    X, Y = _pairs(seed=2, n=6)
    b = BAL(32, 40, 32, n_nets=4, lam=0.5, seed=4)
    hist = b.train(X, Y, 300, progress=False, stop_at_success=True)
    conv = hist["converged_epoch"]
    assert (conv > 0).all()
    frozen = [w.copy() for w in (b.W_IH, b.W_HO, b.W_OH, b.W_HI)]
    for k, e in enumerate(conv):
        assert np.isnan(hist["mse_F"][e:, k]).all() and not np.isnan(hist["mse_F"][e - 1, k])
    b.train(X, Y, 2, progress=False, stop_at_success=True)  # a new call starts afresh
    assert not np.array_equal(frozen[0], b.W_IH)


def test_resuming_equals_one_long_run_and_survives_a_file(tmp_path):
    X, Y = _pairs(seed=3, n=5, dim=12, k=3)
    a = BAL(12, 8, 12, n_nets=3, lam=0.4, seed=9)
    b = BAL(12, 8, 12, n_nets=3, lam=0.4, seed=9)
    a.train(X, Y, 30, progress=False)
    b.train(X, Y, 10, progress=False)
    b.save(tmp_path / "pf.npz", meta={"phase": 1})
    c = BAL.load(tmp_path / "pf.npz")
    assert c.params() == b.params() and c.epochs_trained == 10 and c.meta == {"phase": 1}
    c.train(X, Y, 20, progress=False)
    for n in ("W_IH", "W_HO", "W_OH", "W_HI"):
        assert np.array_equal(getattr(a, n), getattr(c, n)), n
    # phase 2: the same nets continue on a different pair set
    X2 = np.concatenate([X, X])
    Y2 = np.concatenate([Y, 1 - Y])
    c.train(X2, Y2, 3, progress=False)
    assert c.epochs_trained == 33


def test_two_learning_rates_variant_touches_only_its_matrices():
    X, Y = _pairs(seed=4, n=4, dim=10, k=2)
    b = BAL(10, 6, 10, n_nets=2, lam=0.5, lam_hidden=1e-12, seed=0)
    w_ih, w_ho = b.W_IH.copy(), b.W_HO.copy()
    b.train(X, Y, 5, progress=False)
    assert np.abs(b.W_IH - w_ih).max() < 1e-10 and np.abs(b.W_HO - w_ho).max() > 1e-3


def test_files_and_bad_input(tmp_path):
    b = BAL(4, 3, 5, n_nets=2)
    path = tmp_path / "b.npz"
    b.save(path)
    from mns_ros.models.io import load_npz, save_npz

    arrays, meta, _ = load_npz(path, "bal", 1)
    arrays["W_HO"] = arrays["W_HO"][:, :2]
    save_npz(path, "bal", 1, arrays, meta)
    with pytest.raises(ModelFileError, match="W_HO has shape"):
        BAL.load(path)
    with pytest.raises(ValueError, match=r"X: expected shape \(P >= 1, 4\)"):
        b.train(np.zeros((3, 5)), np.zeros((3, 5)), 1, progress=False)
    with pytest.raises(ValueError, match="X, Y: expected the same number of patterns"):
        b.train(np.zeros((3, 4)), np.zeros((2, 5)), 1, progress=False)
    with pytest.raises(ValueError, match="Y: holds NaN"):
        b.evaluate(np.zeros((1, 4)), np.full((1, 5), np.nan))
    with pytest.raises(ValueError, match=r"Y: values must lie in \[0, 1\]"):
        b.evaluate(np.zeros((1, 4)), np.full((1, 5), 2.0))
    with pytest.raises(ValueError, match=r"x: expected shape \(4,\)"):
        b.forward(np.zeros(5))
    with pytest.raises(ValueError, match="lam: expected a positive number"):
        BAL(2, 2, 2, lam=0)
    with pytest.raises(ValueError, match="n_nets"):
        BAL(2, 2, 2, n_nets=0)
    with pytest.raises(ValueError, match="init"):
        BAL(2, 2, 2, init="xavier")
    with pytest.raises(ValueError, match="index: nets are 0..1"):
        b.select(5)


def test_measuring_every_mth_epoch():
    X, Y = _pairs(seed=5, n=4, dim=10, k=2)
    b = BAL(10, 6, 10, n_nets=2, lam=0.3, seed=0)
    hist = b.train(X, Y, 12, progress=False, measure=5)
    measured = ~np.isnan(hist["mse_F"][:, 0])
    assert np.flatnonzero(measured).tolist() == [4, 9, 11]  # epochs 5, 10 and the last
    hist = b.train(X, Y, 4, progress=False, measure=5)  # epochs 13..16 of its life
    assert np.flatnonzero(~np.isnan(hist["mse_F"][:, 0])).tolist() == [2, 3]  # 15 and the last
    assert "mse_F" not in b.train(X, Y, 1, progress=False, measure=False)
