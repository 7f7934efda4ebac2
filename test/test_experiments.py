"""The thesis's BAL experiments as commands: data sets, the encoder's separability
ceiling, results and their JSON, sweeps with pictures, and clear errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mns_ros.models.bal import BAL
from mns_ros.pipeline import experiments as E

pytestmark = pytest.mark.unit


def test_data_sets_are_as_the_thesis_describes():
    rng = np.random.default_rng(0)
    X, Y = E.sparse_patterns(rng)
    assert X.shape == Y.shape == (100, 144)
    assert (X.sum(1) == 12).all() and (Y.sum(1) == 12).all()
    assert len({r.tobytes() for r in X}) == 100 and len({r.tobytes() for r in Y}) == 100
    X, Y = E.complex_patterns(rng, n_targets=3)
    assert X.shape == Y.shape == (12, 16) and (X.sum(1) == 3).all() and (Y.sum(1) == 3).all()
    assert len({r.tobytes() for r in X}) == 12
    for t in range(3):
        group = X[4 * t : 4 * t + 4]
        assert (Y[4 * t : 4 * t + 4] == Y[4 * t]).all()
        assert group.prod(axis=0).sum() >= 1  # one unit shared by all four
    assert len({Y[4 * t].tobytes() for t in range(3)}) == 3


def test_encoder_success_never_exceeds_the_separable_ceiling():
    bal = BAL(4, 2, 4, n_nets=60, lam=1.3, seed=2)
    ceiling = E.encoder_separable_share(bal)
    X = np.eye(4)
    c = bal.W_IH[:, :4] + bal.W_IH[:, 4:] + bal.W_OH[:, :4] + bal.W_OH[:, 4:]
    hist = bal.train(X, X, 3000, progress=False, stop_at_success=True)
    ok = hist["converged_epoch"] > 0
    assert 0.3 < ceiling < 0.9 and ok.mean() <= ceiling
    # net by net: a success needs four hidden codes in convex position
    for k in np.flatnonzero(ok):
        one = BAL(4, 2, 4, n_nets=1, seed=0)
        one.W_IH[:] = 0
        one.W_OH[:] = 0
        one.W_IH[0, :4] = c[k]  # same conserved sums
        assert E.encoder_separable_share(one) == 1.0
    assert E.encoder_separable_share(BAL(4, 3, 4)) is None


def test_both_initial_weight_readings_run_and_the_cli_offers_every_one():
    from mns_ros.cli.experiment import BAL_INITS
    from mns_ros.models.bal import INITS

    assert BAL_INITS == INITS
    std = E.run_experiment("encoder", nets=200, epochs=1, progress=False, init="fan_in")
    var = E.run_experiment("encoder", nets=200, epochs=1, progress=False, init="fan_in_var")
    assert (std.result["init"], var.result["init"]) == ("fan_in", "fan_in_var")
    assert var.result["mse_F"] != std.result["mse_F"]  # the nets did start elsewhere
    with pytest.raises(ValueError, match="init"):
        E.run_experiment("encoder", algo="generec", epochs=1, progress=False, init="input_var")


def test_run_results_have_the_documented_keys():
    run = E.run_experiment("complex", nets=6, epochs=400, progress=False)
    r = run.result
    for key in (
        "success_rate",
        "epochs_median",
        "mse_F",
        "mse_B",
        "pat_succ_F",
        "pat_succ_B",
        "bit_succ_F",
        "bit_succ_B",
        "thesis",
        "seconds",
        "shape",
    ):
        assert key in r
    assert r["shape"] == "16-14-16" and r["pairs"] == 12
    assert r["pat_succ_F"]["mean"] == 1.0  # the unambiguous direction is learnt
    assert r["pat_succ_B"]["mean"] < 0.5 < r["bit_succ_B"]["mean"]  # the 1:4 one cannot be
    assert r["thesis"]["pat_succ_B"] == 0.04
    assert r["lambda_critical"] == pytest.approx(1.0)  # 8 / (3 + 3 + 2)
    assert len(run.curves["epoch"]) == len(run.curves["mse_F"]) > 10
    json.dumps(r)
    g = E.run_experiment("encoder", "generec", nets=10, epochs=300, progress=False).result
    assert g["pat_succ_B"] is None and g["mse_B"] is None and 0 <= g["success_rate"] <= 1
    with pytest.raises(ValueError, match="task"):
        E.run_experiment("xor")
    with pytest.raises(ValueError, match="lr_hidden"):
        E.run_experiment("encoder", "generec", lr_hidden=0.1)


@pytest.mark.slow
def test_cli_experiment_prints_a_table_and_json_last(mns):
    res = mns(
        "experiment",
        "bal-encoder",
        "--nets",
        "30",
        "--epochs",
        "800",
        "--seed",
        "3",
        "--json",
        "--no-progress",
    )
    assert res.returncode == 0, res.stderr
    lines = res.stdout.strip().splitlines()
    result = json.loads(lines[-1])
    assert result["nets"] == 30 and result["task"] == "encoder" and result["lr"] == 0.9
    assert 0 <= result["success_rate"] <= result["separable_share"]
    assert any(line.startswith("success_rate") and "0.650" in line for line in lines)


@pytest.mark.slow
def test_cli_sweep_writes_json_and_png(tmp_path, mns):
    res = mns(
        "experiment",
        "lr-sweep",
        "--task",
        "encoder",
        "--lrs",
        "0.5,1.5",
        "--nets",
        "20",
        "--epochs",
        "400",
        "--algo",
        "bal,generec",
        "--out",
        str(tmp_path),
        "--json",
        "--no-progress",
    )
    assert res.returncode == 0, res.stderr
    sweep = json.loads(res.stdout.strip().splitlines()[-1])
    assert sweep["lrs"] == [0.5, 1.5] and set(sweep["runs"]) == {"bal", "generec"}
    assert json.loads((tmp_path / "sweep-encoder.json").read_text()) == sweep
    png = (tmp_path / "sweep-encoder.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10000


@pytest.mark.parametrize(
    "args,message",
    [
        (["bal-encoder", "--nets", "0"], "--nets: expected a positive integer"),
        (["bal-sparse", "--lr", "-1"], "--lr: expected a positive number"),
        (
            ["bal-encoder", "--algo", "generec", "--lr-hidden", "1"],
            "--lr-hidden: the two-learning-rate variant",
        ),
        (
            ["lr-sweep", "--task", "sparse", "--out", "/proc/nope", "--lrs", "0.2"],
            "--out /proc/nope",
        ),
        (
            ["lr-sweep", "--task", "sparse", "--out", "x", "--lrs", "a,b"],
            "--lrs: expected comma-separated",
        ),
        (
            ["lr-sweep", "--task", "encoder", "--out", "x", "--algo", "bp"],
            "--algo: expected bal and/or generec",
        ),
    ],
)
@pytest.mark.slow
def test_cli_bad_arguments_fail_in_one_line(mns, args, message):
    res = mns("experiment", *args)
    assert res.returncode == 2
    assert message in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert "Traceback" not in res.stderr
