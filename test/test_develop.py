"""`mns develop` over a few own grasps, from untrained maps: every learning node learns
every grasp, the weights move, the checkpoint is a run like any other, the probes are
recognised above chance; and the development's bag replayed into fresh learning nodes
gives the same weights, bit for bit."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
from helpers import MNS

from mns_ros.pipeline.development import fresh
from mns_ros.pipeline.rundir import RunDir

pytestmark = [pytest.mark.graph, pytest.mark.slow]

GRASPS = 12  # maps on the first 6, BAL phase 1 on 2, phase 2 on 4, STSa on the last 2


@pytest.fixture(scope="module")
def development(tmp_path_factory):
    out = tmp_path_factory.mktemp("develop") / "run"
    argv = [MNS, "develop", "--grasps", str(GRASPS), "--probe-every", str(GRASPS)]
    proc = subprocess.run(
        [*argv, "--no-offline", "--out", str(out), "--json"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1]), out


def test_every_node_learns_every_grasp_into_a_run_like_any_other(development, mns):
    result, out = development
    assert result["own_grasps_complete"] == GRASPS and result["lost"] == {}
    assert result["learned"] == dict.fromkeys(("f5", "stsp", "bal_pf", "stsa"), GRASPS)
    developed, base = RunDir(out).validate().mind(), RunDir(result["base_run"]).mind()
    seeds = {n: p["seed"] for n, p in result["learning"].items()}
    for start, now in (
        (fresh(base.f5.msom, seeds["f5"]).w, developed.f5.msom.w),
        (fresh(base.stsp.msom, seeds["stsp"]).w, developed.stsp.msom.w),
        (fresh(base.pf, seeds["bal_pf"]).W_OH, developed.pf.W_OH),
        (fresh(base.stsa_map, seeds["stsa"]).w, developed.stsa_map.w),
    ):
        assert start.shape == now.shape and not np.allclose(start, now)
    evaluated = mns("evaluate", str(out), "--json", timeout=300)
    assert evaluated.returncode == 0, evaluated.stderr
    assert (out / "learning_curve.png").read_bytes()[:4] == b"\x89PNG"
    # probes at the four trained perspectives: above chance (1/3) taken together
    final = [result["final"][str(p)] for p in (0, 90, 180, 270)]
    assert np.mean(final) > 1 / 3 + 0.1, result["curve"]
    # and every held-out instance of the base run, through the developed models
    heldout = result["heldout"]["live"]
    assert sorted(heldout, key=int) == ["0", "90", "180", "270"]
    assert np.mean(list(heldout.values())) > 1 / 3 + 0.1, heldout


def test_a_replayed_development_learns_the_same_weights_bit_for_bit(development, mns, tmp_path):
    _, out = development
    replay = mns(
        "develop",
        "--replay",
        str(out),
        "--out",
        str(tmp_path / "r"),
        "--rate",
        "4",
        "--json",
        timeout=600,
    )
    assert replay.returncode == 0, replay.stdout[-3000:] + replay.stderr
    r = json.loads(replay.stdout.strip().splitlines()[-1])
    assert r["own_grasps"] == GRASPS and all(r["identical"].values()), r
