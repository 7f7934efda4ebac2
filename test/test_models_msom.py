"""MSOM (eq. 3.28-3.32): hand-computed updates, the compiled kernel against the numpy
transcription, online stepping, suffix-sensitive sequence codes, files and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mns_ros.models.io import ModelFileError
from mns_ros.models.kwta import kwta
from mns_ros.models.msom import MSOM, reference_train_step

pytestmark = pytest.mark.unit


def test_two_hand_computed_steps():
    # 1x2 map, one input component; sigma fixed at 1, so h(neighbour) = exp(-1).
    m = MSOM(1, 2, 1, alpha=0.5, beta=0.25, gamma=0.5, sigma_start=1.0, sigma_end=1.0, seed=0)
    m.w[:] = [[0.0], [1.0]]
    m.c[:] = [[0.0], [0.0]]
    m.train([np.array([[0.4], [0.9]])], epochs=1, progress=False, shuffle=False)
    e = math.exp(-1.0)
    # t=1: q = 0 (reset); d = [0.5*0.16, 0.5*0.36] -> unit 0 wins.
    w0, w1 = 0.0 + 0.5 * 0.4, 1.0 + 0.5 * e * (0.4 - 1.0)
    c0 = c1 = 0.0
    # t=2: q = 0.75 w0 + 0.25 c0 (weights after step 1); d_i = 0.5 (0.9 - w_i)^2 + 0.5 (q - c_i)^2.
    q = 0.75 * w0 + 0.25 * c0
    d = [0.5 * (0.9 - w0) ** 2 + 0.5 * (q - c0) ** 2, 0.5 * (0.9 - w1) ** 2 + 0.5 * (q - c1) ** 2]
    win = int(np.argmin(d))
    h = [1.0, e] if win == 0 else [e, 1.0]
    w = [w0 + 0.5 * h[0] * (0.9 - w0), w1 + 0.5 * h[1] * (0.9 - w1)]
    c = [c0 + 0.5 * h[0] * (q - c0), c1 + 0.5 * h[1] * (q - c1)]
    assert np.allclose(m.w[:, 0], w, atol=1e-14)
    assert np.allclose(m.c[:, 0], c, atol=1e-14)


def test_kernel_matches_numpy_transcription():
    rng = np.random.default_rng(3)
    seqs = [rng.uniform(-1, 1, (int(rng.integers(1, 7)), 5)) for _ in range(6)]
    m = MSOM(3, 4, 5, alpha=0.3, beta=0.7, gamma=0.1, sigma_start=2.0, sigma_end=0.5, seed=1)
    w, c = m.w.copy(), m.c.copy()
    order_rng = np.random.default_rng(7)
    m.train(seqs, epochs=3, rng=np.random.default_rng(7), progress=False)
    total = 3 * sum(len(s) for s in seqs)
    k = 0
    for _ in range(3):
        for j in order_rng.permutation(len(seqs)):
            prev = -1
            for x in seqs[j]:
                sigma = 2.0 + (0.5 - 2.0) * k / (total - 1)
                prev = reference_train_step(w, c, x, prev, 0.3, 0.7, 0.1, sigma, 4)
                k += 1
    assert np.allclose(m.w, w, atol=1e-12) and np.allclose(m.c, c, atol=1e-12)


def test_online_steps_equal_offline_distances_and_leave_weights():
    rng = np.random.default_rng(0)
    m = MSOM(4, 4, 3, seed=2)
    m.train([rng.uniform(-1, 1, (8, 3)) for _ in range(5)], epochs=3, progress=False)
    seq = rng.uniform(-1, 1, (6, 3))
    w, c = m.w.copy(), m.c.copy()
    m.reset()
    online = np.array([m.step(s) for s in seq])
    assert np.array_equal(online, m.distances(seq))
    assert np.array_equal(m.response(seq), online[-1])
    assert np.array_equal(m.responses([seq, seq[:2]]), np.array([online[-1], online[1]]))
    assert m.last_winner == int(np.argmin(online[-1]))
    assert np.array_equal(m.winners(seq), online.argmin(axis=1))
    assert np.array_equal(m.w, w) and np.array_equal(m.c, c)
    # reset really restarts the context: the first step after it is context-free (q = 0)
    m.reset()
    first = m.step(seq[0])
    assert np.allclose(first, 0.7 * ((seq[0] - m.w) ** 2).sum(1) + 0.3 * (m.c**2).sum(1))
    assert np.allclose(m.activations(seq), np.exp(-online))


def _sequences(rng, prefix, suffix, n, noise=0.03):
    """n noisy copies of prefix followed by suffix (arrays (T, dim))."""
    base = np.concatenate([prefix, suffix])
    return [np.clip(base + rng.normal(0, noise, base.shape), -1, 1) for _ in range(n)]


def test_responses_separate_sequences_by_their_suffixes():
    # Like the grasps: a shared reach (prefix) and type-specific endings (suffixes).
    rng = np.random.default_rng(4)
    dim = 6
    reach = np.linspace(-0.8, 0.2, 10)[:, None] * np.ones(dim)
    endings = [rng.uniform(-1, 1, (4, dim)) for _ in range(3)]
    train, labels = [], []
    for g, end in enumerate(endings):
        train += _sequences(rng, reach, end, 6)
        labels += [g] * 6
    m = MSOM(8, 8, dim, alpha=0.3, beta=0.5, gamma=0.1, seed=5)
    history = m.train(train, epochs=40, progress=False)
    assert history[-1]["sigma"] == pytest.approx(0.5)
    assert history[0]["sigma"] > history[-1]["sigma"]
    codes = kwta(m.responses(train), 8).astype(float)
    labels = np.array(labels)
    # Fresh instances are recognised by the overlap of their code with each type's codes.
    for g, end in enumerate(endings):
        for seq in _sequences(rng, reach, end, 3):
            code = kwta(m.response(seq), 8).astype(float)
            overlap = [(codes[labels == h] @ code).mean() for h in range(3)]
            assert int(np.argmax(overlap)) == g
    # Suffix bias: same ending after different beginnings looks alike; same beginning
    # with different endings does not.
    other_start = rng.uniform(-1, 1, (10, dim))
    r_same_end = np.linalg.norm(
        m.response(np.concatenate([reach, endings[0]]))
        - m.response(np.concatenate([other_start, endings[0]]))
    )
    r_same_start = np.linalg.norm(
        m.response(np.concatenate([reach, endings[0]]))
        - m.response(np.concatenate([reach, endings[1]]))
    )
    assert r_same_end < 0.5 * r_same_start
    meas = m.measures(train)
    assert 0 < meas["wd"] <= 1 and 0 < meas["entropy"] <= np.log2(64)
    assert meas["qe"] >= 0 and 0 <= meas["te"] <= 1


def test_training_is_deterministic_and_resumes_from_a_file(tmp_path):
    rng = np.random.default_rng(1)
    seqs = [rng.uniform(-1, 1, (5, 4)) for _ in range(4)]
    a = MSOM(3, 3, 4, seed=11)
    b = MSOM(3, 3, 4, seed=11)
    a.train(seqs, 2, progress=False)
    b.train(seqs, 2, progress=False)
    assert np.array_equal(a.w, b.w) and np.array_equal(a.c, b.c)
    a.save(tmp_path / "f5.npz", meta={"area": "F5"})
    loaded = MSOM.load(tmp_path / "f5.npz")
    assert loaded.params() == a.params() and loaded.epochs_trained == 2
    assert loaded.meta == {"area": "F5"}
    assert np.array_equal(loaded.response(seqs[0]), a.response(seqs[0]))
    a.train(seqs, 1, progress=False)
    loaded.train(seqs, 1, progress=False)  # the generator state travelled in the file
    assert np.array_equal(a.w, loaded.w)


def test_damaged_and_foreign_files(tmp_path):
    m = MSOM(2, 2, 3)
    path = tmp_path / "m.npz"
    m.save(path)
    path.write_bytes(path.read_bytes()[:40])
    with pytest.raises(ModelFileError, match="not a readable msom"):
        MSOM.load(path)
    from mns_ros.models.io import save_npz

    save_npz(
        path, "msom", 1, {"w": np.zeros((4, 3)), "c": np.zeros((5, 3))}, {"params": m.params()}
    )
    with pytest.raises(ModelFileError, match="expected \\(4, 3\\)"):
        MSOM.load(path)
    save_npz(path, "bal", 1, {"w": np.zeros(1)})
    with pytest.raises(ModelFileError, match="holds a bal, expected a msom"):
        MSOM.load(path)


def test_bad_arguments_name_the_argument():
    m = MSOM(2, 3, 4)
    with pytest.raises(ValueError, match="s: expected shape \\(4,\\)"):
        m.step(np.zeros(3))
    with pytest.raises(ValueError, match="s: holds NaN"):
        m.step(np.array([0, np.nan, 0, 0]))
    with pytest.raises(ValueError, match=r"sequences\[1\]: expected shape"):
        m.train([np.zeros((3, 4)), np.zeros((3, 5))], 1, progress=False)
    with pytest.raises(ValueError, match="sequences: expected a list"):
        m.responses(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="epochs"):
        m.train([np.zeros((3, 4))], 0, progress=False)
    with pytest.raises(ValueError, match="alpha"):
        MSOM(2, 2, 2, alpha=1.5)
    with pytest.raises(ValueError, match="rows"):
        MSOM(0, 2, 2)
    with pytest.raises(ValueError, match="sigma_end"):
        MSOM(2, 2, 2, sigma_end=0)
