"""Dataset generation: structure, the thesis's perspective method, reproducibility."""

import numpy as np
import pytest

from mns_ros.body import GRASPS
from mns_ros.data.dataset import GraspDataset, to_unit
from mns_ros.motor import executive as ex
from mns_ros.motor.episode import run_grasp
from mns_ros.pipeline.generate import build_dataset, generate, record_instances, recorded_starts
from mns_ros.sim.arm import ArmSim
from mns_ros.sim.camera import PinholeCamera, rotate_about_workspace
from mns_ros.sim.tasks import Placement

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def policy():
    # structure and frames do not depend on grasp quality: an untrained, deterministic policy
    return ex.ExecutivePolicy(*ex.new_networks(5))


@pytest.fixture(scope="module")
def records(policy):
    return record_instances(policy, 2, seed=7)


def test_generated_dataset_structure(records, tmp_path):
    ds = build_dataset(records, {"seed": 7})
    assert len(ds) == 6 and list(ds.grasp) == [0, 0, 1, 1, 2, 2]
    assert list(ds.instance) == [0, 1, 0, 1, 0, 1]
    for m, v in zip(ds.motor, ds.visual):
        assert 14 <= len(m) <= 40
        assert v.shape == (4, len(m), 40)
        assert np.abs(m).max() <= 1 and np.abs(v).max() <= 1
    assert ds.joint_names[0] == "shoulder_pitch" and ds.retina_range.shape == (40, 2)
    assert len(ds.meta["placements"]) == 6 and set(ds.meta["success_rate"]) == set(GRASPS)
    ds.save(tmp_path / "d.npz")
    assert len(GraspDataset.load(str(tmp_path / "d.npz"))) == 6


def test_perspectives_are_the_turned_self_trajectory(records):
    ds = build_dataset(records, {})
    eye = PinholeCamera.eye()
    rr = ds.retina_range
    _, _, rec = records[0]
    for p_idx, p in enumerate((0, 90, 180, 270)):
        px = eye.retina(rotate_about_workspace(rec.keypoints, p))
        back = rr[:, 0] + (ds.visual[0][p_idx].astype(float) + 1) / 2 * (rr[:, 1] - rr[:, 0])
        np.testing.assert_allclose(back, px, atol=1e-3 * (rr[:, 1] - rr[:, 0]).max())
    # the shoulder does not move: one retina point per perspective, distinct perspectives
    shoulder = np.array([[v[p, :, 2:4] for p in range(4)] for v in ds.visual])  # (n, 4, T, 2)
    assert np.ptp(shoulder[:, :, :, :], axis=(0, 2)).max() < 1e-5
    firsts = shoulder[0, :, 0]
    assert (
        min(np.linalg.norm(firsts[a] - firsts[b]) for a in range(4) for b in range(a + 1, 4)) > 0.05
    )


def test_generation_is_reproducible_from_the_seed(policy):
    a = generate(policy, 1, seed=3)
    b = generate(policy, 1, seed=3)
    c = generate(policy, 1, seed=4)
    for x, y in zip(a.motor, b.motor):
        np.testing.assert_array_equal(x, y)
    assert not all(x.shape == y.shape and np.array_equal(x, y) for x, y in zip(a.motor, c.motor))


def test_bad_instance_count(policy):
    with pytest.raises(ValueError, match="instances must be >= 1, got 0"):
        record_instances(policy, 0, seed=0)


def test_the_start_postures_replay_and_reproduce_each_row(policy, records):
    ds = build_dataset(
        records, {"seed": 7, "instances_per_grasp": 2, "source": "mns dataset generate"}
    )
    starts = recorded_starts(ds.meta)
    assert all(q is not None for q in starts)
    sim = ArmSim()
    for r in (0, 3, 5):  # the row grasped again from its start: the very same motor sequence
        pl = ds.meta["placements"][r]
        placement = Placement(pl["grasp"], tuple(pl["xy"]), tuple(pl["size"]), pl["yaw"])
        motor = to_unit(run_grasp(sim, policy, placement, start=starts[r]).motor, ds.joint_range)
        np.testing.assert_array_equal(motor, ds.motor[r])
    moved = dict(ds.meta, placements=[dict(p, xy=[0.0, 0.0]) for p in ds.meta["placements"]])
    assert recorded_starts(moved) == [None] * 6  # a row it cannot find: None, not a guess
    assert recorded_starts(dict(ds.meta, source="csv")) == [None] * 6
