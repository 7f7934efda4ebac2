"""The offline pipeline end to end on a tiny SYNTHETIC dataset: the run directory, the JSON
shape of the issue, the held-out split, determinism, files that load in a fresh process,
the report, and damaged or incomplete run directories reported clearly."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from mns_ros.data.synthetic import synthetic_dataset
from mns_ros.pipeline import profiles
from mns_ros.pipeline.evaluate import Codes
from mns_ros.pipeline.rundir import FILES, RunDir, RunDirError
from mns_ros.pipeline.train import train_run

pytestmark = [pytest.mark.unit, pytest.mark.slow]

TINY = [
    "f5.epochs=30",
    "stsp.epochs=30",
    "bal.nets=2",
    "bal.phase1_epochs=800",
    "bal.phase2_epochs=200",
    "bal.measure_every=100",
    "stsa.epochs=8",
    # the thesis's map sizes (Table 5.2), smaller than quick's: the tests stay fast
    "f5.rows=12",
    "f5.cols=12",
    "f5.sigma_start=6",
    "stsp.rows=16",
    "stsp.cols=16",
    "stsp.sigma_start=8",
]


def tiny_params(*extra):
    return profiles.override(profiles.get("quick"), TINY + list(extra))


def train_tiny(out, seed=1, report=False, ds=None, *extra):
    ds = ds if ds is not None else synthetic_dataset(6, seed=0, spread=2.0)
    return train_run(
        ds,
        out,
        tiny_params(*extra),
        seed,
        command="pytest",
        source={"kind": "synthetic"},
        profile="quick",
        progress=False,
        report=report,
    )


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return train_tiny(tmp_path_factory.mktemp("run") / "r", report=True)


def test_run_directory_holds_every_file_and_validates(run):
    for name in FILES:
        assert run.file(name).is_file(), name
    assert run.validate() is run
    man = run.manifest()
    assert man["status"] == "complete" and man["format_version"] == 1 and man["seed"] == 1
    assert man["profile"] == "quick" and man["command"] == "pytest"
    assert man["parameters"]["bal.nets"] == 2 and man["parameters"]["f5.k"] == 16
    assert set(man["files"]) >= {"f5_msom.npz", "pf_bal.npz", "dataset.npz"}
    enc = run.encoding()
    ds = run.dataset()
    assert enc.joint_names == ds.joint_names and np.array_equal(enc.retina_range, ds.retina_range)
    assert run.k("F5") == 16 and run.k("STSp") == 16 and run.k("STSa") == 16
    assert run.pf().n_nets == 1  # one live net ships, not all of them
    assert sum(os.path.getsize(run.file(n)) for n in FILES) < 8e6


def test_heldout_split_is_disjoint_per_grasp_and_never_trained_on(run):
    train, test = run.split()
    ds = run.dataset()
    assert not set(train) & set(test) and len(train) + len(test) == len(ds)
    for g in range(3):
        assert (ds.grasp[test] == g).sum() >= 1 and (ds.grasp[train] == g).sum() >= 1
    # the read-out knows the training motor codes only, and the maps' training sizes say
    # they saw the train instances only
    assert len(run.readout().motor_codes) == len(train)
    assert len(run.heldout()) == len(test)
    m = run.metrics()
    assert m["run"]["train"] == len(train) and m["run"]["heldout"] == len(test)


def test_metrics_have_the_issue_json_shape_with_values_in_range(run):
    m = run.metrics()
    for area in ("F5", "STSp"):
        for key in ("wd", "entropy", "qe"):
            assert np.isfinite(m["msom"][area][key])
            assert key in m["msom"][area]["heldout"]
        assert 0 < m["msom"][area]["wd"] <= 1
    for key in ("unique_motor_fraction", "unique_visual_fraction"):
        assert 0 < m["codes"][key] <= 1
    for ph in ("phase1", "phase2"):
        for d in ("F", "B"):
            for meas in ("mse", "pat_succ", "bit_succ"):
                assert set(m["bal"][ph][d][meas]) == {"mean", "std"}
                assert 0 <= m["bal"][ph][d][meas]["mean"] <= 1
            assert set(m["bal"][ph]["heldout"][d]) == {"mse", "pat_succ", "bit_succ"}
    for split in ("heldout", "train"):
        for p in ("0", "90", "180", "270"):
            e = m["mirror"][split][p]
            assert {"pat_succ", "bit_succ", "recognition"} <= set(e)
            assert 0 <= e["recognition"] <= 1 and np.asarray(e["confusion"]).sum() == e["n"]
    assert {"train", "heldout", "motor_input"} <= set(m["stsa"])
    assert 0 <= m["stsa"]["heldout"]["grasp_accuracy"] <= 1


def test_what_was_learned_matters(run):
    m = run.metrics()
    # BAL on the pruned pairs (thesis 5.3.1: distinct motor and view codes) learns phase 1
    # without error in both directions, and phase 2 in the visual -> motor direction
    rows = run.curves()["__meta__"]["bal_rows"]
    c = Codes(run.mind(), run.dataset())
    assert (
        len({tuple(x) for x in c.motor[rows]}) == len(rows) == m["bal"]["train_instances"]["phase1"]
    )
    assert (
        m["bal"]["phase1"]["F"]["pat_succ"]["mean"] == 1.0
        and m["bal"]["phase1"]["B"]["pat_succ"]["mean"] == 1.0
    )
    assert m["bal"]["phase2"]["B"]["pat_succ"]["mean"] >= 0.9
    # STSp is view-dependent (thesis 5.3.1): views of one grasp from the same perspective
    # share far more code units than views from other perspectives
    o = m["stsa"]["train"]["overlap_stsp"]
    assert o["same_grasp_same_perspective"] > 3 * o["same_grasp_other_perspective"]
    # the mirror code does not depend on the perspective nearly as much (phase 2 taught
    # the four views to evoke one motor code)
    om = m["stsa"]["train"]["overlap_mirror"]
    assert om["same_instance_other_perspective"] > 0.5
    # the F5 map separates grasp types: each held-out motor code is nearest to training
    # motor codes of its own type
    mind, ds = run.mind(), run.dataset()
    _, test = run.split()
    right = [mind.readout.from_mirror(mind.f5.encode(ds.motor[i]))[0] == ds.grasp[i] for i in test]
    assert np.mean(right) >= 0.8


def test_same_seed_same_metrics_other_seed_other_split(run, tmp_path):
    again = train_tiny(tmp_path / "again")
    assert json.loads(again.file("metrics.json").read_text()) == json.loads(
        run.file("metrics.json").read_text()
    )
    other = train_tiny(tmp_path / "other", 2)
    assert other.split()[1].tolist() != run.split()[1].tolist() or other.metrics() != run.metrics()


def test_models_load_and_evaluate_the_same_in_a_fresh_process(run):
    exe = os.path.join(os.path.dirname(sys.executable), "mns")
    proc = subprocess.run(
        [exe, "evaluate", str(run.path), "--json"], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    fresh = json.loads(proc.stdout)
    saved = run.metrics()
    for key in ("msom", "codes", "mirror", "stsa", "bal"):
        assert fresh[key] == saved[key], key


def test_report_figures_and_summary(run):
    rep = run.report_dir
    for name in (
        "fig5_12_winner_hits.png",
        "fig5_14_codes.png",
        "fig5_18_bal_phase1.png",
        "fig5_19_bal_curves.png",
        "fig5_20_bal_phase2.png",
        "fig5_21_stsa.png",
        "mirror_heldout.png",
    ):
        data = (rep / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
    text = (rep / "summary.md").read_text()
    assert "0.502 ± 0.023" in text and "Synthetic data" in text  # beside Table 5.3
    assert f"{run.metrics()['bal']['phase2']['B']['pat_succ']['mean']:.3f}" in text


@pytest.fixture
def copy(run, tmp_path):
    dst = tmp_path / "copy"
    shutil.copytree(run.path, dst)
    return RunDir(dst)


@pytest.mark.parametrize(
    "name", ["pf_bal.npz", "f5_msom.npz", "encoding.json", "readout.npz", "dataset.npz"]
)
def test_missing_file_is_named(copy, name):
    copy.file(name).unlink()
    with pytest.raises(RunDirError, match=f"missing {name}"):
        copy.validate()


def test_damaged_files_are_named(copy):
    good = copy.file("stsp_msom.npz").read_bytes()
    copy.file("stsp_msom.npz").write_bytes(b"garbage")
    with pytest.raises(RunDirError, match="stsp_msom.npz .* changed or damaged since training"):
        copy.validate()
    with pytest.raises(RunDirError, match="damaged stsp_msom.npz"):  # what a loader says
        copy.stsp()
    copy.file("stsp_msom.npz").write_bytes(good)
    m = copy.metrics()
    m["codes"]["unique_motor_fraction"] = 1.0
    copy.file("metrics.json").write_text(json.dumps(m))
    with pytest.raises(RunDirError, match="metrics.json .* changed"):
        copy.validate()


def test_incomplete_and_inconsistent_runs(copy, tmp_path):
    man = copy.manifest()
    man["status"] = "training"
    copy.file("run.json").write_text(json.dumps(man))
    with pytest.raises(RunDirError, match="did not complete"):
        copy.validate()
    copy.file("run.json").write_text("{not json")
    with pytest.raises(RunDirError, match="run.json: damaged"):
        copy.validate()
    with pytest.raises(RunDirError, match="not a run directory"):
        RunDir(tmp_path / "nowhere").validate()


def test_parts_that_do_not_fit_are_reported(copy, tmp_path):
    other = train_tiny(tmp_path / "small", 1, False, None, "f5.rows=6", "f5.cols=6")
    shutil.copy(other.file("pf_bal.npz"), copy.file("pf_bal.npz"))
    with pytest.raises(RunDirError, match="pf_bal.npz .* changed"):
        copy.validate()
    with pytest.raises(RunDirError, match="do not fit together.*BAL is 36-240-256"):
        copy.mind()


def test_per_instance_metadata_follows_the_rows(tmp_path):
    """A run keeps only some rows of its source (successful grasps); each kept row's
    recorded placement (what the demo replays) must still be its own."""
    ds = synthetic_dataset(4, seed=0, spread=2.0)
    ds.meta["placements"] = [{"row": i, "grasp": int(g)} for i, g in enumerate(ds.grasp)]
    ds.success[[1, 6]] = False
    sub = ds.subset([5, 2, 9])
    assert [p["row"] for p in sub.meta["placements"]] == [5, 2, 9]
    run = train_tiny(tmp_path / "r", 1, False, ds)
    kept = run.dataset()
    assert len(kept) == len(ds) - 2
    assert [p["grasp"] for p in kept.meta["placements"]] == kept.grasp.tolist()
    assert 1 not in [p["row"] for p in kept.meta["placements"]]
