"""Dataset CSV layout: exact round trip, and one clear error naming file and line for bad
input (through the `mns dataset` command as a user meets it)."""

import csv
import os

import numpy as np
import pytest

from mns_ros.body import JOINT_NAMES
from mns_ros.data.csv_io import CsvFormatError, export_csv, import_csv
from mns_ros.data.dataset import GraspDataset
from mns_ros.data.stats import dataset_stats
from mns_ros.sim.kinematics import JOINT_RANGE

pytestmark = pytest.mark.unit


def synthetic(n=5, seed=0):
    rng = np.random.default_rng(seed)
    lengths = rng.integers(3, 9, n)
    return GraspDataset(
        grasp=np.arange(n) % 3,
        instance=np.arange(n) // 3,
        success=rng.random(n) > 0.3,
        motor=[rng.uniform(-1, 1, (T, 16)).astype(np.float32) for T in lengths],
        visual=[rng.uniform(-1, 1, (4, T, 40)).astype(np.float32) for T in lengths],
        joint_names=JOINT_NAMES,
        joint_range=JOINT_RANGE,
        retina_range=np.stack([rng.uniform(0, 100, 40), rng.uniform(200, 300, 40)], axis=1),
        meta={"seed": seed, "note": "synthetic"},
    )


def test_csv_round_trip_is_exact(tmp_path):
    ds = synthetic()
    export_csv(ds, tmp_path / "csv")
    back = import_csv(str(tmp_path / "csv"))
    np.testing.assert_array_equal(back.grasp, ds.grasp)
    np.testing.assert_array_equal(back.instance, ds.instance)
    np.testing.assert_array_equal(back.success, ds.success)
    for a, b in zip(back.motor, ds.motor):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(back.visual, ds.visual):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(back.joint_range, ds.joint_range)
    np.testing.assert_array_equal(back.retina_range, ds.retina_range)
    assert back.joint_names == ds.joint_names and back.meta == ds.meta
    # and through the .npz file as well
    back.save(tmp_path / "again.npz")
    again = GraspDataset.load(str(tmp_path / "again.npz"))
    np.testing.assert_array_equal(np.concatenate(again.motor), np.concatenate(ds.motor))


def _rewrite(path, line_no, fn):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    rows[line_no - 1] = fn(rows[line_no - 1])
    with open(path, "w", newline="") as f:
        csv.writer(f).writerows(rows)


@pytest.mark.parametrize(
    "file,line,edit,message",
    [
        ("motor.csv", 3, lambda r: r[:1] + ["pinch"] + r[2:], "unknown grasp 'pinch'"),
        ("motor.csv", 4, lambda r: r[:7] + ["abc"] + r[8:], "is not a number"),
        ("motor.csv", 2, lambda r: r[:-1], "expected 21 fields, got 20"),
        ("motor.csv", 5, lambda r: r[:5] + ["1.5"] + r[6:], "outside [-1, 1]"),
        ("visual.csv", 6, lambda r: r[:2] + ["45"] + r[3:], "perspective 45 must be one of"),
        ("ranges.csv", 3, lambda r: r[:2] + ["2", "1"], "must be greater than lo"),
    ],
)
def test_malformed_row_names_file_and_line(tmp_path, file, line, edit, message):
    export_csv(synthetic(), tmp_path)
    _rewrite(tmp_path / file, line, edit)
    with pytest.raises(CsvFormatError) as err:
        import_csv(str(tmp_path))
    text = str(err.value)
    assert text.startswith(f"{tmp_path / file}:{line}: ")
    assert message in text


def test_cli_import_error_is_one_line(tmp_path, mns):
    export_csv(synthetic(), tmp_path / "csv")
    _rewrite(tmp_path / "csv" / "motor.csv", 3, lambda r: r[:1] + ["pinch"] + r[2:])
    res = mns("dataset", "import", "--csv", str(tmp_path / "csv"), "--out", str(tmp_path / "x.npz"))
    assert res.returncode == 2
    err = res.stderr.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in res.stderr
    assert "motor.csv:3: unknown grasp 'pinch'" in err
    assert not os.path.exists(tmp_path / "x.npz")


@pytest.mark.slow
def test_cli_rejects_bad_counts_and_names(tmp_path, mns):
    res = mns("dataset", "generate", "--instances", "0", "--out", str(tmp_path / "d.npz"))
    assert res.returncode == 2 and "--instances: expected a positive integer, got '0'" in res.stderr
    res = mns("sim", "snapshot", "--grasp", "pinch", "--out", str(tmp_path / "x.png"))
    assert res.returncode == 2 and "invalid choice: 'pinch'" in res.stderr
    res = mns("motor", "eval", str(tmp_path / "nowhere"))
    assert (
        res.returncode == 2
        and "no such file" in res.stderr
        and len(res.stderr.strip().splitlines()) == 1
    )


@pytest.mark.slow
def test_cli_export_import_stats_round_trip(tmp_path, mns):
    ds = synthetic(6)
    ds.save(tmp_path / "d.npz")
    assert (
        mns("dataset", "export", str(tmp_path / "d.npz"), "--csv", str(tmp_path / "csv")).returncode
        == 0
    )
    assert (
        mns(
            "dataset", "import", "--csv", str(tmp_path / "csv"), "--out", str(tmp_path / "e.npz")
        ).returncode
        == 0
    )
    res = mns("dataset", "stats", str(tmp_path / "e.npz"), "--json")
    assert res.returncode == 0
    import json

    s = json.loads(res.stdout)
    assert s == json.loads(json.dumps(dataset_stats(ds)))
    assert s["per_grasp"]["power"]["instances"] == 2


def test_stats_diversity_separates_distinct_types():
    rng = np.random.default_rng(1)
    centres = rng.uniform(-0.8, 0.8, (3, 16))
    ds = synthetic(9)
    for i in range(9):
        ds.motor[i][-1] = centres[ds.grasp[i]] + rng.normal(0, 0.02, 16)
    d = dataset_stats(ds)["motor_diversity"]
    assert d["separation"] > 5
    same = synthetic(9)
    for i in range(9):
        same.motor[i][-1] = centres[0] + rng.normal(0, 0.02, 16)
    assert dataset_stats(same)["motor_diversity"]["separation"] < 2
