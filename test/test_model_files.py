"""Model and dataset files: round trip, atomic write, and clear errors on bad files."""

from __future__ import annotations

import numpy as np
import pytest

from mns_ros.body import GRASPS, grasp_index
from mns_ros.data.dataset import GraspDataset
from mns_ros.models.io import ModelFileError, load_npz, save_npz

pytestmark = pytest.mark.unit


def small_dataset(n_per_grasp=3, seed=0):
    rng = np.random.default_rng(seed)
    grasp, inst, motor, visual = [], [], [], []
    for g in range(len(GRASPS)):
        for i in range(n_per_grasp):
            t = int(rng.integers(14, 27))
            grasp.append(g)
            inst.append(i)
            motor.append(rng.uniform(-1, 1, (t, 16)))
            visual.append(rng.uniform(-1, 1, (4, t, 40)))
    return GraspDataset(
        grasp,
        inst,
        np.ones(len(grasp), bool),
        motor,
        visual,
        [f"j{i}" for i in range(16)],
        np.tile([-1.0, 1.0], (16, 1)),
        np.tile([0.0, 320.0], (40, 1)),
        {"seed": seed},
    )


def test_npz_round_trip_and_kind_checks(tmp_path):
    path = tmp_path / "m.npz"
    save_npz(path, "msom", 1, {"w": np.arange(6.0).reshape(2, 3)}, {"alpha": 0.3})
    arrays, meta, version = load_npz(path, "msom", 1, required=("w",))
    assert np.array_equal(arrays["w"], np.arange(6.0).reshape(2, 3))
    assert meta == {"alpha": 0.3} and version == 1
    assert [p.name for p in tmp_path.iterdir()] == ["m.npz"]  # no temporary left behind
    with pytest.raises(ModelFileError, match="holds a msom, expected a bal"):
        load_npz(path, "bal", 1)
    with pytest.raises(ModelFileError, match="format version 1, this mns_ros reads version 2"):
        load_npz(path, "msom", 2)
    with pytest.raises(ModelFileError, match="lacks c"):
        load_npz(path, "msom", 1, required=("w", "c"))
    with pytest.raises(ValueError, match="dtype object"):
        save_npz(path, "msom", 1, {"bad": np.array([{}, 1], dtype=object)})


@pytest.mark.parametrize("damage", ["truncate", "garbage", "missing"])
def test_damaged_files_fail_clearly(tmp_path, damage):
    path = tmp_path / "m.npz"
    save_npz(path, "msom", 1, {"w": np.ones((50, 50))})
    if damage == "truncate":
        data = path.read_bytes()
        path.write_bytes(data[: len(data) // 2])
    elif damage == "garbage":
        path.write_bytes(b"not a model at all")
    else:
        path.unlink()
    with pytest.raises(ModelFileError, match=str(path)):
        load_npz(path, "msom", 1)


def test_dataset_round_trip_and_split(tmp_path):
    ds = small_dataset()
    ds.save(tmp_path / "d.npz")
    back = GraspDataset.load(str(tmp_path / "d.npz"))
    assert len(back) == len(ds) and back.meta == {"seed": 0}
    for a, b in zip(ds.motor + ds.visual, back.motor + back.visual):
        assert np.array_equal(a.astype(np.float32), b)
    train, test = ds.split(0.34, seed=1)
    assert set(train).isdisjoint(test) and len(train) + len(test) == len(ds)
    assert all((ds.grasp[test] == g).sum() == 1 for g in range(3))
    assert grasp_index("side") == 1
    with pytest.raises(ValueError, match="unknown grasp 'pinch'"):
        grasp_index("pinch")


def test_dataset_validation_names_the_field():
    ds = small_dataset(1)
    with pytest.raises(ValueError, match="visual sequence 0 has shape"):
        GraspDataset(
            ds.grasp,
            ds.instance,
            ds.success,
            ds.motor,
            [v[:, :-1] for v in ds.visual],
            ds.joint_names,
            ds.joint_range,
            ds.retina_range,
        )
    bad = [m.copy() for m in ds.motor]
    bad[1][0, 0] = np.nan
    with pytest.raises(ValueError, match="sequence 1 holds NaN"):
        GraspDataset(
            ds.grasp,
            ds.instance,
            ds.success,
            bad,
            ds.visual,
            ds.joint_names,
            ds.joint_range,
            ds.retina_range,
        )
