"""BAL's initial weights under both readings of the thesis's N(0; 1/sqrt(n_I + 1)): as the
standard deviation (``fan_in``, ``input``) or as the variance (``fan_in_var``, ``input_var``)."""

from __future__ import annotations

import numpy as np
import pytest

from mns_ros.models.bal import BAL

pytestmark = pytest.mark.unit


@pytest.mark.parametrize(
    "init, power, fan_x",
    [
        ("fan_in", 0.5, False),
        ("input", 0.5, True),
        ("fan_in_var", 0.25, False),
        ("input_var", 0.25, True),
    ],
)
def test_initial_weight_spread(init, power, fan_x):
    b = BAL(144, 240, 256, n_nets=4, seed=1, init=init)
    for name, n_in in (("W_IH", 144), ("W_HO", 240), ("W_OH", 256), ("W_HI", 240)):
        fan = 144 if fan_x else n_in
        std = getattr(b, name).std()
        assert std == pytest.approx((fan + 1) ** -power, rel=0.02), name
    assert BAL(3, 3, 3, init=init).params()["init"] == init


def test_init_survives_a_file(tmp_path):
    b = BAL(5, 4, 6, init="fan_in_var", seed=2)
    b.save(tmp_path / "b.npz")
    c = BAL.load(tmp_path / "b.npz")
    assert c.init == "fan_in_var" and np.array_equal(c.W_OH, b.W_OH)
