"""k-WTA: exactly k ones at the k smallest distances, lower index wins ties, batched."""

from __future__ import annotations

import numpy as np
import pytest

from mns_ros.models.kwta import code_from_indices, kwta, kwta_indices

pytestmark = pytest.mark.unit


def test_k_smallest_become_one():
    d = np.array([0.5, 0.1, 0.9, 0.3, 0.7])
    assert kwta(d, 2).tolist() == [0, 1, 0, 1, 0]
    assert kwta_indices(d, 3).tolist() == [0, 1, 3]  # ascending unit order
    assert kwta(d, 5).sum() == 5 and kwta(d, 1).tolist() == [0, 1, 0, 0, 0]
    assert kwta(d, 2).dtype == np.uint8 and kwta(d, 2, dtype=bool).dtype == bool


def test_ties_go_to_the_lower_unit_index_and_never_change_the_count():
    d = np.array([1.0, 0.0, 1.0, 1.0, 0.0, 1.0])
    assert kwta_indices(d, 3).tolist() == [0, 1, 4]  # 1 and 4 first, then the lowest of the 1.0s
    flat = np.zeros(144)
    assert kwta_indices(flat, 16).tolist() == list(range(16))
    rng = np.random.default_rng(0)
    coarse = rng.integers(0, 3, (50, 144)).astype(float)  # many ties
    codes = kwta(coarse, 16)
    assert (codes.sum(axis=1) == 16).all()
    for row, code in zip(coarse, codes):
        on = row[code == 1]
        off = row[code == 0]
        assert on.max() <= off.min()
        # among units at the cut-off value, the chosen ones precede the others
        cut = on.max()
        chosen = np.flatnonzero((code == 1) & (row == cut))
        left = np.flatnonzero((code == 0) & (row == cut))
        if left.size:
            assert chosen.max() < left.min()


def test_batched_over_leading_axes():
    rng = np.random.default_rng(1)
    d = rng.random((2, 3, 20))
    codes = kwta(d, 4)
    idx = kwta_indices(d, 4)
    assert codes.shape == d.shape and idx.shape == (2, 3, 4)
    for a in range(2):
        for b in range(3):
            assert np.array_equal(np.flatnonzero(codes[a, b]), idx[a, b])
            assert np.array_equal(kwta(d[a, b], 4), codes[a, b])
    assert np.array_equal(code_from_indices(idx[0, 0], 20), codes[0, 0])


@pytest.mark.parametrize(
    "d,k,message",
    [
        (np.zeros(5), 0, "k: expected 1 <= k <= 5"),
        (np.zeros(5), 6, "k: expected 1 <= k <= 5"),
        (np.zeros(5), 2.0, "k: expected an integer"),
        (np.zeros(5), True, "k: expected an integer"),
        (np.array([0.0, np.nan, 1.0]), 1, "d: holds NaN"),
        (np.float64(1.0), 1, "d: expected an array"),
        (np.zeros((3, 0)), 1, "d: expected an array"),
        (np.array(["a", "b"]), 1, "d: expected real distances"),
    ],
)
def test_bad_arguments(d, k, message):
    with pytest.raises(ValueError, match=message):
        kwta(d, k)
    with pytest.raises(ValueError, match=message):
        kwta_indices(d, k)


def test_code_from_indices_checks():
    assert code_from_indices([0, 3], 4).tolist() == [1, 0, 0, 1]
    with pytest.raises(ValueError, match="indices: unit indices must be in 0..3"):
        code_from_indices([4], 4)
    with pytest.raises(ValueError, match="repeated"):
        code_from_indices([1, 1], 4)
