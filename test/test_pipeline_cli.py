"""`mns train`, `mns evaluate`, `mns report` as a user runs them: one-line errors with exit
2 for bad input, and a trained run from a dataset file."""
from __future__ import annotations

import json

import numpy as np
import pytest

from mns_ros.data.synthetic import synthetic_dataset
from test_pipeline_run import TINY

SET = [a for item in TINY for a in ("--set", item)]


def one_line_error(proc, *fragments):
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    for f in fragments:
        assert f in lines[0], lines[0]


@pytest.fixture(scope="module")
def dataset_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "grasps.npz"
    synthetic_dataset(6, seed=0, spread=2.0).save(str(path))
    return path


def test_train_evaluate_report_from_a_dataset_file(mns, dataset_file, tmp_path):
    out = tmp_path / "run"
    proc = mns("train", "--dataset", str(dataset_file), "--out", str(out), "--seed", "5", "--quiet",
               "--no-report", *SET, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "phase 1 patSucc" in proc.stdout and "held-out recognition" in proc.stdout
    man = json.loads((out / "run.json").read_text())
    assert man["seed"] == 5 and "--dataset" in man["command"] and man["dataset"]["kind"] == "file"
    assert len(man["dataset"]["sha256"]) == 64 and man["parameters"]["bal.phase1_epochs"] == 800
    proc = mns("evaluate", str(out))
    assert proc.returncode == 0 and "mirror (heldout, live net)" in proc.stdout, proc.stderr
    proc = mns("evaluate", str(out), "--json")
    m = json.loads(proc.stdout)
    assert set(m["mirror"]["heldout"]) >= {"0", "90", "180", "270"}
    proc = mns("report", str(out), timeout=120)
    assert proc.returncode == 0 and "fig5_19_bal_curves.png" in proc.stdout, proc.stderr
    # an existing run is not overwritten without --force
    proc = mns("train", "--dataset", str(dataset_file), "--out", str(out), "--quiet", *SET)
    one_line_error(proc, "exists and is not empty", "--force")


def test_bad_invocations_are_one_line_errors(mns, dataset_file, tmp_path):
    out = str(tmp_path / "r")
    one_line_error(mns("train", "--dataset", str(dataset_file), "--out", out, "--set", "bal.nope=1"),
                   "--set bal.nope: unknown parameter")
    one_line_error(mns("train", "--dataset", str(dataset_file), "--out", out, "--set", "bal.nets=many"),
                   "bal.nets: expected an integer")
    one_line_error(mns("train", "--dataset", str(dataset_file), "--out", out, "--set", "stsa.motor=eyes"),
                   "stsa.motor: expected one of mirror, motor, none")
    one_line_error(mns("train", "--dataset", str(dataset_file), "--out", out, "--set", "f5.k=500"),
                   "f5.k: expected at most rows x cols")
    one_line_error(mns("train", "--dataset", str(tmp_path / "none.npz"), "--out", out), "no such file")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"junk")
    one_line_error(mns("train", "--dataset", str(junk), "--out", out), str(junk), "not a readable grasp_dataset")
    few = synthetic_dataset(1, seed=0)
    few.save(str(tmp_path / "few.npz"))
    one_line_error(mns("train", "--dataset", str(tmp_path / "few.npz"), "--out", out),
                   "1 successful instance(s) of the power grasp")
    one_line_error(mns("evaluate", str(tmp_path / "nowhere")), "not a run directory")
    one_line_error(mns("report", str(tmp_path)), "missing run.json")


def test_without_a_dataset_level_1_is_asked_of_the_body(mns, tmp_path):
    proc = mns("train", "--out", str(tmp_path / "r"))
    one_line_error(proc, "level 1")


def test_levels_2_to_4_train_from_an_imported_csv_dataset_alone(mns, tmp_path):
    """A dataset that exists only as CSV files (mns dataset export/import, the body's one
    CSV format) trains a run whose dataset equals the CSV's content."""
    csv_io = pytest.importorskip("mns_ros.data.csv_io", reason="the body's CSV format (mns_ros.data.csv_io) "
                                 "is not in this build yet")
    ds = synthetic_dataset(6, seed=0, spread=2.0)
    csv_io.export_csv(ds, str(tmp_path / "csv"))
    out = tmp_path / "run"
    proc = mns("train", "--csv", str(tmp_path / "csv"), "--out", str(out), "--quiet", "--no-report", *SET,
               timeout=300)
    assert proc.returncode == 0, proc.stderr
    man = json.loads((out / "run.json").read_text())
    assert man["dataset"]["kind"] == "csv" and len(man["dataset"]["sha256"]) == 64
    from mns_ros.pipeline.rundir import RunDir
    got = RunDir(out).validate().dataset()
    assert len(got) == len(ds)
    for a, b in zip(got.motor, ds.motor):
        np.testing.assert_array_equal(a, b)
    (tmp_path / "csv" / "motor.csv").write_text("sequence,grasp\n")
    one_line_error(mns("train", "--csv", str(tmp_path / "csv"), "--out", str(tmp_path / "r2")), "motor.csv")
