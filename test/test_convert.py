"""Message checks of the nodes: every malformed input is named by its cause."""

from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import Point
from mns_msgs.msg import Keypoints, SparseCode
from sensor_msgs.msg import JointState

from mns_ros.nodes.messages import (
    BadMessage,
    activity_image,
    code_bits,
    joint_positions,
    keypoint_array,
    keypoints_actor,
    make_code,
    retina_array,
)

pytestmark = pytest.mark.unit

NAMES = [f"j{i}" for i in range(16)]


def cause(fn, *args):
    with pytest.raises(BadMessage) as e:
        fn(*args)
    return e.value.cause


def test_joint_positions_reorders_and_checks():
    msg = JointState(
        name=list(reversed(NAMES)) + ["extra"], position=[float(i) for i in range(16)] + [9.0]
    )
    assert joint_positions(msg, NAMES).tolist() == [
        float(15 - i) for i in range(16)
    ]  # ours, in our order
    assert (
        cause(joint_positions, JointState(name=NAMES, position=[0.0] * 15), NAMES) == "wrong_length"
    )
    assert (
        cause(
            joint_positions,
            JointState(name=[f"x{i}" for i in range(16)], position=[0.0] * 16),
            NAMES,
        )
        == "unknown_joint_names"
    )
    twice = [*NAMES[:15], NAMES[0]]  # one of ours named twice: which value is it?
    assert (
        cause(joint_positions, JointState(name=[*NAMES, NAMES[0]], position=[0.0] * 17), NAMES)
        == cause(joint_positions, JointState(name=twice, position=[0.0] * 16), NAMES)
        == "repeated_joint_names"
    )
    assert (
        cause(joint_positions, JointState(name=NAMES, position=[float("nan")] + [0.0] * 15), NAMES)
        == "nan"
    )


def test_keypoints_and_retina_checks():
    msg = Keypoints(points=[Point(x=1.0, y=2.0, z=3.0)] * 20)
    assert keypoint_array(msg).shape == (20, 3)
    assert cause(keypoint_array, Keypoints(points=[Point()] * 19)) == "wrong_length"
    assert cause(keypoint_array, Keypoints(points=[Point(x=float("inf"))] * 20)) == "nan"
    assert retina_array(Keypoints(retina=[0.5] * 40)).shape == (40,)
    assert cause(retina_array, Keypoints(retina=[0.5] * 39)) == "wrong_length"
    assert cause(retina_array, Keypoints(retina=[float("nan")] * 40)) == "nan"
    assert cause(retina_array, Keypoints(retina=[2.0] * 40)) == "out_of_range"
    assert keypoints_actor(Keypoints(actor=Keypoints.ACTOR_OTHER)) == 1
    assert cause(keypoints_actor, Keypoints(actor=2)) == "bad_actor"


def test_code_round_trip_and_checks():
    from builtin_interfaces.msg import Time

    msg = make_code("STSp", 16, 16, np.array([200, 3, 17]), 4, 2, True, Time(sec=1))
    assert list(msg.active) == [3, 17, 200] and msg.k == 3 and msg.final
    bits = code_bits(msg, "STSp", 16, 16)
    assert bits.sum() == 3 and bits[[3, 17, 200]].all()
    assert cause(code_bits, msg, "F5", 16, 16) == "wrong_area"
    assert cause(code_bits, msg, "STSp", 12, 12) == "wrong_shape"
    big = SparseCode(area="STSp", rows=16, cols=16, k=1, active=[256])
    assert cause(code_bits, big, "STSp", 16, 16) == "code_too_large"
    assert (
        cause(code_bits, SparseCode(area="STSp", rows=16, cols=16, k=2, active=[1]), "STSp", 16, 16)
        == "wrong_length"
    )
    assert (
        cause(
            code_bits, SparseCode(area="STSp", rows=16, cols=16, k=2, active=[1, 1]), "STSp", 16, 16
        )
        == "repeated_units"
    )


def test_activity_image():
    from builtin_interfaces.msg import Time

    img = activity_image(np.arange(144.0), 12, 12, Time(), "F5", scale=4)
    assert (img.width, img.height, img.encoding, img.step) == (48, 48, "mono8", 48)
    px = np.frombuffer(bytes(img.data), np.uint8).reshape(48, 48)
    assert px[0, 0] == 0 and px[-1, -1] == 255


def test_commands_by_joint_name():
    from mns_ros.nodes.errors import BadMessage
    from mns_ros.nodes.messages import command_targets

    names = ["a", "b", "c"]
    q = command_targets(JointState(name=["c", "a"], position=[3.0, 1.0]), names, np.zeros(3))
    assert q.tolist() == [1.0, 0.0, 3.0]
    for msg, cause in [
        (JointState(name=["a", "z"], position=[0.0, 0.0]), "unknown_joint_names"),
        (JointState(name=["a", "a"], position=[0.0, 1.0]), "repeated_joint_names"),
        (JointState(name=["a"], position=[]), "wrong_length"),
        (JointState(name=["a"], position=[float("nan")]), "nan"),
    ]:
        with pytest.raises(BadMessage) as e:
            command_targets(msg, names, np.zeros(3))
        assert e.value.cause == cause
