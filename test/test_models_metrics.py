"""Map and associator measures on small cases worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mns_ros.models import metrics as M

pytestmark = pytest.mark.unit


def test_map_measures():
    winners = np.array([0, 0, 1, 3])
    assert M.winner_discrimination(winners, 4) == 0.75
    assert M.winner_entropy(winners, 4) == pytest.approx(
        -(0.5 * math.log2(0.5) + 2 * 0.25 * math.log2(0.25))
    )
    assert M.winner_entropy(np.arange(4), 4) == pytest.approx(2.0)
    # 3 columns: 0-1 neighbours, 0-4 diagonal neighbours, 0-2 not, 4-4 identical is not
    assert M.topographic_error(np.array([0, 0, 0, 4]), np.array([1, 4, 2, 4]), 3) == 0.5
    m = M.map_measures(winners, np.array([1, 1, 0, 0]), np.array([0.1, 0.3, 0.2, 0.2]), 4, 4)
    assert m["qe"] == pytest.approx(0.2)
    assert m["te"] == 0.25  # one row of 4: units 3 and 0 are not neighbours
    with pytest.raises(ValueError, match="winners: unit indices must be in 0..3"):
        M.winner_discrimination(np.array([4]), 4)


def test_association_measures_per_net():
    target = np.array([[1, 0, 0], [0, 1, 1]], dtype=float)
    out = np.array(
        [
            [[0.9, 0.1, 0.2], [0.2, 0.8, 0.4]],  # net 0: one bit wrong
            [[0.9, 0.1, 0.2], [0.1, 0.9, 0.6]],
        ]
    )  # net 1: all right
    m = M.association_measures(out, target)
    assert m["pat_succ"].tolist() == [0.5, 1.0]
    assert m["bit_succ"].tolist() == pytest.approx([5 / 6, 1.0])
    assert m["mse"][1] == pytest.approx(np.mean((out[1] - target) ** 2))
    with pytest.raises(ValueError, match="does not end with the target shape"):
        M.association_measures(out[:, :1], target)


def test_invariance_and_purity():
    winners = np.array([[3, 3, 3, 3], [1, 1, 2, 2]])
    inv = M.perspective_invariance(winners)
    assert inv["all_same"] == 0.5 and inv["pairwise"] == pytest.approx((6 + 2) / 12)
    assert M.label_purity(np.array([5, 5, 7, 7]), np.array([0, 0, 1, 1])) == 1.0
    assert M.label_purity(np.array([5, 5, 5, 7]), np.array([0, 1, 1, 1])) == 0.75


def test_stable_step_is_where_the_last_run_of_right_answers_begins():
    assert M.stable_step([True, True, True]) == 1
    assert M.stable_step([False, True, False, True, True]) == 4
    assert M.stable_step([True, True, False]) is None  # wrong at the end: never stable
    assert M.stable_step([]) is None
    with pytest.raises(ValueError, match="one bool per step"):
        M.stable_step([[True]])
