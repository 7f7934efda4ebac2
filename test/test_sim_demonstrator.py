"""The demonstrator replays the policy in its own frame; what the robot's eye sees of it
is the thesis's turned-and-projected self trajectory."""

import numpy as np
import pytest

from mns_ros.motor import executive as ex
from mns_ros.motor.demonstrator import compare_with_rotation
from mns_ros.sim import tasks
from mns_ros.sim.arm import ArmSim

pytestmark = pytest.mark.unit


def test_demonstrator_view_agrees_with_the_rotation_method():
    # any deterministic policy will do: the property is about frames and physics
    reach, grasp = ex.new_networks(11)
    policy = ex.ExecutivePolicy(reach, grasp)
    placement = tasks.sample_placement("side", np.random.default_rng(4))
    out = compare_with_rotation(policy, placement, perspectives=(0, 90, 180))
    for p, r in out.items():
        assert r["steps_self"] == r["steps_other"]
        assert r["keypoint_m"] < 1e-4, (p, r)
        assert r["retina_px"] < 0.05, (p, r)


def test_demonstrator_frame_and_objects():
    sim = ArmSim(demonstrator=True)
    sim.set_perspective(180)
    H = sim.actor_frame("other")
    c = np.array([*tasks.WORKSPACE_CENTRE, 0.0])
    np.testing.assert_allclose(H[:3, 3], 2 * c, atol=1e-12)  # opposite the robot
    st = sim.place_object("precision", (-0.25, 0.1), (0.015,), actor="other")
    p_local, _ = sim.object_in_actor_frame("other")
    np.testing.assert_allclose(p_local[:2], (-0.25, 0.1), atol=1e-9)
    assert sim.object_state("self") is None and st.grasp == "precision"
    with pytest.raises(ValueError, match="unknown actor 'ghost'"):
        sim.joint_positions("ghost")
    with pytest.raises(ValueError, match="no demonstrator"):
        ArmSim().set_perspective(90)
