"""STSa: SOM with lateral weights (eq. 5.1-5.3): hand-computed updates, the variants, files."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mns_ros.models.io import ModelFileError
from mns_ros.models.som import STSa

pytestmark = pytest.mark.unit


def _map(normalize="none", **kw):
    m = STSa(
        1,
        2,
        1,
        normalize=normalize,
        alpha=0.5,
        alpha_lat=0.5,
        lam=0.2,
        sigma_start=1.0,
        sigma_end=1.0,
        seed=0,
        **kw,
    )
    m.w[:] = [[0.0], [1.0]]
    return m


def test_hand_computed_som_and_lateral_updates():
    e = math.exp(-1.0)
    m = _map()
    m.train(np.array([[0.25]]), 1, progress=False)
    a0, a1 = math.exp(-0.25), math.exp(-0.75)  # a = a^SOM: the lateral weights start at 0
    assert np.allclose(m.w[:, 0], [0.5 * 0.25, 1.0 + 0.5 * e * (0.25 - 1.0)])
    expected = np.array(
        [[0.0, 0.5 * (0.2 * e + 0.8 * a0) * a1], [0.5 * (0.2 * e + 0.8 * a1) * a0, 0.0]]
    )
    assert np.allclose(m.w_lat, expected)
    # eq. 5.1 with one lateral round: a = a^SOM + W^lat a^SOM
    x = np.array([0.6])
    a_som = np.exp(-np.abs(x[0] - m.w[:, 0]))
    assert np.allclose(m.activation(x), a_som + expected @ a_som)
    assert np.allclose(m.som_activation(x), a_som)
    assert m.winner(x) == int(np.argmax(a_som + expected @ a_som))
    assert m.som_winner(x) == int(np.argmin(np.abs(x[0] - m.w[:, 0])))


def test_a_b_as_the_winner_activation():
    e = math.exp(-1.0)
    m = _map(a_b="winner")
    m.train(np.array([[0.25]]), 1, progress=False)
    a0, a1 = math.exp(-0.25), math.exp(-0.75)
    assert np.allclose(
        m.w_lat, [[0.0, 0.5 * (0.2 * e + 0.8 * a0) * a1], [0.5 * (0.2 * e + 0.8 * a0) * a0, 0.0]]
    )


def _clusters(seed=0):
    rng = np.random.default_rng(seed)
    centres = rng.random((3, 12))
    return np.clip(np.repeat(centres, 8, axis=0) + rng.normal(0, 0.05, (24, 12)), 0, 1)


def test_as_written_lateral_weights_only_grow_and_sum_normalisation_bounds_them():
    X = _clusters()
    raw = STSa(4, 4, 12, seed=1, normalize="none")
    hist = raw.train(X[::8], 2, progress=False)
    assert hist[0]["lat_row_sum"] < hist[1]["lat_row_sum"] and hist[0]["a_max"] < hist[1]["a_max"]
    with pytest.raises(FloatingPointError, match="use normalize='sum'"):
        raw.train(X, 20, progress=False)  # positive feedback: a grows with w^lat, dw^lat with a
    norm = STSa(4, 4, 12, seed=1)
    hist = norm.train(X, 6, progress=False)
    assert np.allclose(norm.w_lat.sum(axis=1), 1.0) and (np.diag(norm.w_lat) == 0).all()
    a_som = norm.som_activation(X)
    assert (norm.activation(X) <= 2 * a_som.max(axis=1, keepdims=True) + 1e-12).all()
    # the SOM part separates the three clusters
    win = norm.som_winner(X).reshape(3, 8)
    assert len({frozenset(r) for r in win}) == 3
    assert not set(win[0]) & set(win[1]) and not set(win[1]) & set(win[2])
    assert set(hist[-1]) >= {"wd", "entropy", "qe", "te", "sigma"}


def test_settle_steps_iterate_eq_5_1():
    m = STSa(2, 2, 3, seed=0, settle_steps=3, normalize="none")
    m.w_lat[:] = 0.1 * (1 - np.eye(4))
    x = np.array([0.2, 0.5, 0.1])
    a_som = m.som_activation(x)
    a = a_som
    for _ in range(3):
        a = a_som + m.w_lat @ a
    assert np.allclose(m.activation(x), a)


def test_files_and_bad_input(tmp_path):
    m = STSa(3, 3, 5, normalize="sum", sigma_lat=1.5, seed=4)
    m.train(np.random.default_rng(0).random((6, 5)), 2, progress=False)
    m.save(tmp_path / "stsa.npz")
    n = STSa.load(tmp_path / "stsa.npz")
    assert n.params() == m.params()
    x = np.full(5, 0.3)
    assert np.array_equal(n.activation(x), m.activation(x))
    (tmp_path / "stsa.npz").write_bytes(b"not a zip")
    with pytest.raises(ModelFileError, match="not a readable stsa_som"):
        STSa.load(tmp_path / "stsa.npz")
    with pytest.raises(ValueError, match=r"x: expected shape \(5,\)"):
        m.activation(np.zeros(4))
    with pytest.raises(ValueError, match="X: holds NaN"):
        m.train(np.full((2, 5), np.nan), 1, progress=False)
    with pytest.raises(ValueError, match="a_b"):
        STSa(2, 2, 2, a_b="sender")
    with pytest.raises(ValueError, match="normalize"):
        STSa(2, 2, 2, normalize="max")
    with pytest.raises(ValueError, match="lam"):
        STSa(2, 2, 2, lam=1.5)
