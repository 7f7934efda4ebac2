"""The inference path the live nodes share with the offline pipeline: step by step equals
whole sequences, exactly; the read-out rules; the encoding; parts that do not fit."""

from __future__ import annotations

import numpy as np
import pytest
from test_pipeline_run import train_tiny

from mns_ros.body import PERSPECTIVES
from mns_ros.data.synthetic import JOINT_RANGE, synthetic_dataset
from mns_ros.models.kwta import kwta_indices
from mns_ros.pipeline.evaluate import Codes
from mns_ros.pipeline.inference import AreaCoder, Encoding, Readout
from mns_ros.pipeline.rundir import RunDir

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return train_tiny(tmp_path_factory.mktemp("inf") / "r", 3)


def test_live_steps_give_exactly_the_offline_sequence_codes(run):
    """What the STSp, bal_pf and stsa nodes do message by message - reset at START, one
    step per retina vector, mirror and STSa of every code - ends in exactly the codes the
    offline pipeline computes for the whole sequence (and wrote into metrics.json)."""
    mind = RunDir(run.path).mind()  # a fresh load, as a node does
    offline = Codes(run.mind(), run.dataset())
    ds = run.dataset()
    for i, p, seq in ds.visual_sequences():
        mind.stsp.reset()
        for r in seq:
            stsp = mind.stsp.step(r)
            x_B, mirror = mind.mirror(stsp)
            _, stsa = mind.stsa(stsp, mirror)
        k = PERSPECTIVES.index(p)
        np.testing.assert_array_equal(stsp, offline.stsp[i, k])
        np.testing.assert_array_equal(mirror, offline.mirror[i, k])
        np.testing.assert_array_equal(x_B, offline.x_B[i, k])
        np.testing.assert_array_equal(stsa, offline.stsa[i, k])
        # the batch kernel's distances give the same code under the run's response rule
        D = mind.stsp.msom.distances(seq)
        np.testing.assert_array_equal(
            stsp, kwta_indices(response_of(D, mind.stsp.response), mind.stsp.k)
        )
        obs = mind.observe(seq)
        np.testing.assert_array_equal(obs.mirror, mirror)
        assert obs.grasp_mirror == mind.readout.from_mirror(mirror)[0]
    for i, m in enumerate(ds.motor):
        mind.f5.reset()
        for s in m:
            code = mind.f5.step(s)
        np.testing.assert_array_equal(code, offline.motor[i])
        D = mind.f5.msom.distances(m)
        np.testing.assert_array_equal(
            code, kwta_indices(response_of(D, mind.f5.response), mind.f5.k)
        )


def response_of(D, rule):
    """What the k-WTA of a sequence code selects from, from the (T, N) batch distances."""
    return {"last": D[-1], "peak": D.min(axis=0)}[rule]


@pytest.mark.parametrize("rule", ["last", "peak"])
def test_sequence_response_rules(run, rule):
    """``last`` is the map's distances after the last step (the thesis); ``peak`` each
    unit's smallest distance over the sequence so far, step by step as a node sees it."""
    rd = RunDir(run.path)
    coder = AreaCoder(rd.f5(), 16, "F5", rule)
    seq = rd.dataset().motor[0]
    D = coder.msom.distances(seq)
    coder.reset()
    for t, s in enumerate(seq):
        code = coder.step(s)
        want = D[t] if rule == "last" else D[: t + 1].min(axis=0)
        np.testing.assert_array_equal(coder.distances, want)
        np.testing.assert_array_equal(code, kwta_indices(want, 16))
    np.testing.assert_array_equal(coder.encode(seq), code)
    with pytest.raises(ValueError, match="response: expected one of last, peak"):
        AreaCoder(rd.f5(), 16, "F5", "mean")


def test_mirror_is_k_wta_of_bal_backward(run):
    mind = run.mind()
    code = mind.stsp.encode(run.dataset().visual[0][1])
    x_B, mirror = mind.mirror(code)
    y = np.zeros(mind.stsp.n_units)
    y[code] = 1
    h = 1 / (1 + np.exp(-(y @ mind.pf.W_OH[0, :-1] + mind.pf.W_OH[0, -1])))
    x = 1 / (1 + np.exp(-(h @ mind.pf.W_HI[0, :-1] + mind.pf.W_HI[0, -1])))
    np.testing.assert_allclose(x_B, x, atol=1e-12)
    assert list(mirror) == sorted(np.argsort(-x, kind="stable")[:16])
    y_F, expected = mind.expected_visual(mind.f5.encode(run.dataset().motor[0]))
    assert y_F.shape == (mind.stsp.n_units,) and len(expected) == 16


def test_readout_rules():
    codes = np.zeros((3, 8), np.uint8)
    codes[0, [0, 1, 2]] = 1
    codes[1, [2, 3, 4]] = 1
    codes[2, [5, 6, 7]] = 1
    hits_g = np.zeros((4, 3))
    hits_g[0] = [3, 1, 0]
    hits_g[1] = [0, 0, 2]
    hits_p = np.zeros((4, 4))
    hits_p[0] = [1, 1, 1, 1]
    r = Readout(codes, [0, 1, 2], hits_g, hits_p)
    g, s = r.from_mirror([1, 2, 3])  # 2 units with type 0, 2 with type 1
    assert g == 0 and np.allclose(s, [0.5, 0.5, 0.0])  # a tie goes to the lower type
    g, s = r.from_mirror([3, 4, 7])
    assert g == 1 and np.allclose(s, [0.0, 2 / 3, 1 / 3])
    g, s = r.from_mirror([])
    assert np.allclose(s, 1 / 3)
    g, s = r.from_stsa([0, 1])
    assert g == 0 and np.allclose(s, [3 / 6, 1 / 6, 2 / 6]) and np.isclose(s.sum(), 1)
    assert np.allclose(r.from_stsa([2, 3])[1], 1 / 3)
    assert r.perspective_from_stsa([0])[1].tolist() == [0.25] * 4
    with pytest.raises(ValueError, match="grasp types must be 0..2"):
        Readout(codes, [0, 1, 5], hits_g, hits_p)


def test_encoding_matches_the_dataset_rescaling():
    ds = synthetic_dataset(1, seed=4)
    enc = Encoding.from_dataset(ds)
    lo, hi = JOINT_RANGE[:, 0], JOINT_RANGE[:, 1]
    radians = (ds.motor[0].astype(np.float64) + 1) / 2 * (hi - lo) + lo
    np.testing.assert_allclose(enc.motor(radians), ds.motor[0], atol=1e-6)
    rr = ds.retina_range
    px = (ds.visual[0][2].astype(np.float64) + 1) / 2 * (rr[:, 1] - rr[:, 0]) + rr[:, 0]
    np.testing.assert_allclose(enc.retina(px), ds.visual[0][2], atol=1e-6)
    assert enc.motor(np.full(16, 100.0)).max() == 1.0  # clipped like the nodes do
    with pytest.raises(ValueError, match="low < high"):
        Encoding(ds.joint_names, np.tile([1.0, 0.0], (16, 1)), rr)
