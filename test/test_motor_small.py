"""A small-profile executive module, trained here: its reach network reaches and its arm
grasps at least sometimes in physics (full success rates come from `mns motor eval`)."""

import numpy as np
import pytest

from mns_ros.body import GRASPS, HOME
from mns_ros.motor import executive as ex
from mns_ros.motor import reach_training
from mns_ros.motor.episode import run_grasp
from mns_ros.motor.train import Profile, evaluate, load_policy, train
from mns_ros.sim import tasks
from mns_ros.sim.arm import ArmSim

pytestmark = [pytest.mark.unit, pytest.mark.slow]


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp("motor")
    summary = train(
        Profile(reach_episodes=12_000, grasp_episodes=90, seed=3), str(out), progress=False
    )
    return out, summary


def test_untrained_reach_does_not_reach():
    reach, _ = ex.new_networks(3)
    r = reach_training.evaluate_reach(reach, np.random.default_rng(5), n=128)
    assert r["pos_err_mm_median"] > 30


def test_small_profile_reaches_and_sometimes_grasps(small):
    out, summary = small
    assert summary["reach_eval_kinematic"]["pos_err_mm_median"] < 15
    policy = load_policy(str(out))
    result = evaluate(policy, trials=4, seed=1, progress=False)
    assert sum(result["success"].values()) > 0, result
    assert (out / "training.json").exists() and (out / "training.png").exists()


def test_policy_is_deterministic_and_round_trips(small, tmp_path):
    out, _ = small
    a = load_policy(str(out))
    a.save(str(tmp_path / "copy.npz"))
    b = load_policy(str(tmp_path / "copy.npz"))
    sim = ArmSim()
    pl = tasks.sample_placement("power", np.random.default_rng(0))
    r1 = run_grasp(sim, a, pl)
    r2 = run_grasp(sim, b, pl)
    np.testing.assert_array_equal(r1.motor, r2.motor)
    assert 14 <= len(r1.motor) <= 40
    assert r1.phases[0] == "reach" and "grasp" in r1.phases and r1.phases[-1] == "lift"


def test_policy_rejects_bad_input(small):
    out, _ = small
    policy = load_policy(str(out))
    with pytest.raises(ValueError, match="call begin"):
        policy.step(np.zeros(16))
    policy.begin(
        ex.ObjectInfo("power", np.array([-0.27, 0.11, 0.0]), np.array([0.026, 0.05])), HOME
    )
    with pytest.raises(ValueError, match="16 joint angles"):
        policy.step(np.zeros(7))
    with pytest.raises(ValueError, match="unknown grasp 'pinch'"):
        policy.begin(ex.ObjectInfo("pinch", np.zeros(3), np.zeros(1)), HOME)
    assert set(GRASPS) == {"power", "side", "precision"}
