"""The committed motor model and grasp dataset load with the current code and agree with
each other (a model saved by an older ExecutivePolicy layout fails here, not in a user's
`mns dataset generate`)."""

import os

import numpy as np
import pytest

from mns_ros.body import GRASPS, HOME
from mns_ros.data.dataset import GraspDataset
from mns_ros.motor import executive as ex
from mns_ros.motor.train import load_policy

pytestmark = pytest.mark.unit

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_committed_policy_loads_and_acts():
    policy = load_policy(os.path.join(ROOT, "data", "motor"))
    assert policy.reach.n_state == ex.N_REACH_STATE and policy.grasp.n_action == ex.N_GRASP_ACTION
    policy.begin(
        ex.ObjectInfo("side", np.array([-0.27, 0.11, -0.025]), np.array([0.02, 0.006, 0.025])),
        HOME,
    )
    cmd = policy.step(HOME)
    assert cmd.shape == (16,) and np.all(np.isfinite(cmd))


def test_committed_dataset_is_the_documented_one():
    ds = GraspDataset.load(os.path.join(ROOT, "data", "grasps.npz"))
    counts = np.bincount(ds.grasp, minlength=len(GRASPS))
    assert counts.tolist() == [ds.meta["instances_per_grasp"]] * len(GRASPS)
    assert all(v.shape[0] == 4 for v in ds.visual)
    assert all(-1.0 <= m.min() and m.max() <= 1.0 for m in ds.motor)
