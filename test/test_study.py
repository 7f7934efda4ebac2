"""``mns study`` (issue 15): the interval maths, the baselines on tiny synthetic data, the
named options it measures (retina range on the train split, the STSa rate of eq. 3.25,
the motor-only pruning), resumability, and the command's study.json."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from mns_ros.data.synthetic import synthetic_dataset
from mns_ros.models.backprop import BackpropNet
from mns_ros.models.kwta import kwta
from mns_ros.models.som import STSa
from mns_ros.pipeline import profiles, study
from mns_ros.pipeline.train import prune_pairs, refit_retina

pytestmark = pytest.mark.unit

TINY = [
    "f5.epochs=8",
    "stsp.epochs=8",
    "bal.nets=2",
    "bal.phase1_epochs=40",
    "bal.phase2_epochs=20",
    "bal.measure_every=10",
    "bal.n_h=24",
    "stsa.epochs=2",
    "f5.rows=6",
    "f5.cols=6",
    "f5.sigma_start=3",
    "f5.k=6",
    "stsp.rows=6",
    "stsp.cols=6",
    "stsp.sigma_start=3",
    "stsp.k=6",
    "stsa.rows=5",
    "stsa.cols=5",
    "stsa.k=5",
]


def tiny_params(*extra):
    return profiles.override(profiles.get("quick"), TINY + list(extra))


# ------------------------------------------------------------------ intervals
def test_interval_is_the_t_interval_over_seeds():
    iv = study.interval([1.0, 2.0, 3.0, 4.0, 5.0])
    half = 2.776 * math.sqrt(2.5) / math.sqrt(5)  # t(0.975, 4), sample sd sqrt(2.5)
    assert iv["mean"] == pytest.approx(3.0)
    assert iv["ci_low"] == pytest.approx(3.0 - half, abs=1e-9)
    assert iv["ci_high"] == pytest.approx(3.0 + half, abs=1e-9)
    assert iv["n"] == 5


def test_interval_edge_cases():
    same = study.interval([0.9, 0.9, 0.9])
    assert same["ci_low"] == same["ci_high"] == pytest.approx(0.9)
    one = study.interval([0.5])
    assert (one["mean"], one["ci_low"], one["ci_high"], one["n"]) == (0.5, 0.5, 0.5, 1)
    assert study.interval([float("nan"), None])["mean"] is None
    assert study.interval([1.0, float("nan"), 3.0])["n"] == 2


def test_t_quantile_table_and_expansion():
    assert study.t_quantile_975(1) == pytest.approx(12.706)
    assert study.t_quantile_975(30) == pytest.approx(2.042)
    assert study.t_quantile_975(40) == pytest.approx(2.021, abs=2e-3)
    assert study.t_quantile_975(120) == pytest.approx(1.980, abs=2e-3)
    with pytest.raises(ValueError):
        study.t_quantile_975(0)


# ------------------------------------------------------------------ baselines
def test_resample_keeps_the_ends_and_interpolates():
    seq = np.array([[0.0, 10.0], [1.0, 20.0], [2.0, 30.0]])
    r = study.resample(seq, 5)
    assert r.shape == (5, 2)
    np.testing.assert_allclose(r[:, 0], [0.0, 0.5, 1.0, 1.5, 2.0])
    np.testing.assert_allclose(r[[0, -1], 1], [10.0, 30.0])


def test_retina_nn_and_chance_on_a_tiny_set():
    # two perfectly separated grasp types per perspective, one off-type instance
    rng = np.random.default_rng(0)
    grasp = np.array([0, 0, 1, 1, 2, 2, 0, 1, 2])
    visual = [
        np.full((4, 5 + i, 40), float(g)) + 0.01 * rng.standard_normal((4, 5 + i, 40))
        for i, g in enumerate(grasp)
    ]
    train, test = np.arange(6), np.arange(6, 9)
    rec = study.retina_nn(visual, grasp, train, test)
    assert rec == {"0": 1.0, "90": 1.0, "180": 1.0, "270": 1.0}
    assert study.chance(grasp, train, test) == pytest.approx(1.0 / 3.0)
    skew = np.array([0, 0, 0, 1, 2, 0])
    # train frequencies 4/6, 1/6, 1/6 against a test set of type 0 only
    assert study.chance(skew, np.arange(6), np.array([0])) == pytest.approx(4.0 / 6.0)


def test_backprop_net_learns_sparse_code_pairs():
    rng = np.random.default_rng(1)
    X = np.array([kwta(rng.random(40), 4) for _ in range(6)], dtype=float)
    Y = np.array([kwta(rng.random(30), 3) for _ in range(6)], dtype=float)
    net = BackpropNet(40, 20, 30, lam=0.5, seed=0)
    before = net.evaluate(X, Y)
    net.train(X, Y, 300)
    after = net.evaluate(X, Y)
    assert after["pat_succ"] == 1.0 and before["pat_succ"] < 1.0
    assert after["mse"] < before["mse"]
    with pytest.raises(ValueError, match="X"):
        net.forward(np.zeros((2, 39)))


# ------------------------------------------------------------------ named options
def test_retina_fit_on_the_train_split_only():
    ds = synthetic_dataset(3, seed=0)
    train = np.array([0, 1, 3, 4, 6, 7])
    out = refit_retina(ds, train)
    # the train rows span [-1, 1] minus the margin exactly as the dataset's own rule
    tr = np.concatenate([out.visual[i].reshape(-1, 40) for i in train])
    assert tr.min() >= -1.0 and tr.max() <= 1.0
    assert not np.allclose(out.retina_range, ds.retina_range)
    # the raw pixels are the same under both ranges (up to float32)
    lo, hi = out.retina_range[:, 0], out.retina_range[:, 1]
    raw_new = lo + (out.visual[2].astype(float) + 1) * 0.5 * (hi - lo)
    lo0, hi0 = ds.retina_range[:, 0], ds.retina_range[:, 1]
    raw_old = lo0 + (ds.visual[2].astype(float) + 1) * 0.5 * (hi0 - lo0)
    inside = np.abs(out.visual[2]) < 0.999
    np.testing.assert_allclose(raw_new[inside], raw_old[inside], rtol=0, atol=1e-3)


def test_stsa_rate_falls_to_alpha_end():
    X = np.random.default_rng(0).random((10, 6))
    m = STSa(3, 3, 6, alpha=0.2, alpha_end=0.01, alpha_lat=0.0, seed=0)
    m.train(X, 3, progress=False)
    assert m._alpha == pytest.approx(0.01)
    const = STSa(3, 3, 6, alpha=0.2, alpha_lat=0.0, seed=0)
    const.train(X, 3, progress=False)
    assert const._alpha == 0.2
    assert not np.allclose(m.w, const.w)
    assert STSa(3, 3, 6, alpha_end=0.05).params()["alpha_end"] == 0.05


def test_prune_motor_only_keeps_identical_visual_codes():
    motor = np.array([[0, 1], [2, 3], [0, 1], [4, 5]])
    visual = np.array([[[0, 1]] * 4, [[0, 1]] * 4, [[2, 3]] * 4, [[4, 5], [6, 7], [8, 9], [1, 2]]])
    rows = np.arange(4)
    # motor-only: drops the repeated motor code (row 2) only
    assert prune_pairs(motor, visual, rows, visual=False).tolist() == [0, 1, 3]
    # the thesis's reading: also drops row 1 (its view code repeats row 0's) and row 0
    # itself (its four views share one code)
    assert prune_pairs(motor, visual, rows).tolist() == [3]


# ------------------------------------------------------------------ the study
def test_study_resumes_and_refuses_other_settings(tmp_path, monkeypatch):
    ds = synthetic_dataset(4, seed=0, spread=2.0)
    P = tiny_params()
    s1 = study.run_study(ds, "sha", "quick", P, [0, 1], tmp_path, progress=False, report=False)
    assert sorted(p.name for p in (tmp_path / "seeds").iterdir()) == ["seed_0.json", "seed_1.json"]
    calls = []
    real = study.study_seed

    def counting(*a, **k):
        calls.append(a[2])
        return real(*a, **k)

    monkeypatch.setattr(study, "study_seed", counting)
    s2 = study.run_study(ds, "sha", "quick", P, [0, 1, 2], tmp_path, progress=False, report=False)
    assert calls == [2]  # seeds 0 and 1 were skipped
    assert s2["seeds"] == [0, 1, 2]
    assert s2["mirror"]["heldout"]["0"]["n"] == 3
    assert s1["mirror"]["heldout"]["0"]["n"] == 2
    with pytest.raises(study.StudyError, match="fingerprint"):
        study.run_study(
            ds, "sha", "quick", tiny_params("bal.lam=0.3"), [0], tmp_path, progress=False,
            report=False,
        )  # fmt: skip


def test_mns_study_writes_study_json_with_the_keys(tmp_path, mns):
    data = tmp_path / "synthetic.npz"
    synthetic_dataset(4, seed=0, spread=2.0).save(str(data))
    out = tmp_path / "study"
    args = ["study", "--profile", "quick", "--seeds", "2", "--out", str(out)]
    args += ["--dataset", str(data), "--angles", "none", "--demonstrator", "none"]
    args += ["--json", "--quiet"]
    for s in TINY:
        args += ["--set", s]
    r = mns(*args, timeout=240)
    assert r.returncode == 0, r.stderr
    printed = json.loads(r.stdout.strip().splitlines()[-1])
    saved = json.loads((out / "study.json").read_text())
    assert printed == saved
    assert saved["seeds"] == [0, 1] and saved["profile"] == "quick"
    for m in study.METHODS:
        for d in ("0", "90", "180", "270"):
            assert set(saved[m]["heldout"][d]) >= {"mean", "ci_low", "ci_high"}
    for d in ("0", "90", "180", "270"):
        assert saved["unseen"][d]["mean"] is not None
        assert saved["early"]["at_half"][d]["ci_low"] <= saved["early"]["at_half"][d]["mean"]
    assert 0 < saved["early"]["stable_fraction"]["mean"] <= 1
    for k in ("one_winner_fraction", "perspective_decodability"):
        assert saved["stsa"][k]["mean"] is not None
    for name in ("study.md", "heldout.png", "unseen.png", "early.png", "stsa.png"):
        assert (out / name).stat().st_size > 0
    # the chance baseline is what a guess from the train frequencies gives
    assert saved["chance"]["heldout"]["0"]["mean"] == pytest.approx(1 / 3, abs=0.05)


def test_study_on_a_set_shaped_unlike_the_robots(tmp_path):
    # short sequences (4-7 steps), three instances per type: the study still measures
    # every key, early recognition included (a fraction per step of a short grasp)
    ds = synthetic_dataset(3, seed=2, steps=(4, 7), spread=2.0)
    s = study.run_study(ds, "sha", "quick", tiny_params(), [0], tmp_path, progress=False,
                        report=False)  # fmt: skip
    assert s["seeds"] == [0]
    assert all(len(s["early"]["curve"][d]) == len(study.FRACTIONS) for d in s["early"]["curve"])
    assert 0 < s["early"]["stable_fraction"]["mean"] <= 1
    assert s["prune_readings"]["motor"]["mean"] >= s["prune_readings"]["thesis"]["mean"]


def test_the_demonstrator_arms_views_are_measured_and_a_seed_without_them_is_redone(tmp_path):
    from mns_ros.pipeline.viewset import ViewSet, record_view_set

    rot = ViewSet.load(record_view_set(tmp_path / "rot.npz", 1, seed=5, angles=(0, 45)))
    demo = ViewSet.load(
        record_view_set(tmp_path / "demo.npz", 1, seed=5, angles=(0, 45), demonstrator=True)
    )
    assert demo.meta["views"] == "demonstrator" and rot.meta["views"] == "rotation"
    assert len(demo.grasp) == len(rot.grasp) > 0
    for a, b in zip(demo.pixels, rot.pixels):  # the same grasps, by the other arm: near
        assert a.shape == b.shape and np.abs(a - b).max() < 15  # pixels of the 320 x 240 eye
    ds = synthetic_dataset(4, seed=0, spread=2.0)
    P = tiny_params()
    study.run_study(ds, "sha", "quick", P, [0], tmp_path / "s", progress=False, report=False)
    s = study.run_study(ds, "sha", "quick", P, [0], tmp_path / "s", progress=False,
                        report=False, demonstrator=demo)  # fmt: skip
    assert set(s["demonstrator"]["mirror"]) == {"0", "45"}
    # STSa again with each setting changed, on the same codes
    assert set(s["stsa_variants"]) == set(study.STSA_VARIANTS)
    for v in s["stsa_variants"].values():
        assert v["perspective_decodability"]["mean"] is not None or v["errors"]
    assert s["unseen_demonstrator"]["45"]["mean"] is not None
