"""`mns topic pub` range-checks every integer field by its ROS type (issue 14, item 10):
-1 or 99999999999 for a uint32, 70000 in a uint16[] - one line, exit status 2, before
anything is published (rclpy's own checks are off: -1 was an internal SystemError, too
large a value wrapped silently)."""

from __future__ import annotations

import pytest
from mns_msgs.msg import Keypoints, SparseCode
from sensor_msgs.msg import Image

from mns_ros.ros.introspect import INT_RANGES, set_fields

pytestmark = pytest.mark.unit


@pytest.mark.parametrize(
    "cls, values, says",
    [
        (Keypoints, {"sequence_id": -1}, "Keypoints.sequence_id: -1 is out of range for uint32"),
        (Keypoints, {"sequence_id": 99999999999}, "99999999999 is out of range for uint32"),
        (Keypoints, {"perspective": 65536}, "out of range for uint16 (0 .. 65535)"),
        (Keypoints, {"actor": True}, "Keypoints.actor: True is not an integer (uint8)"),
        (Keypoints, {"header": {"stamp": {"sec": 2**31}}}, "stamp.sec: 2147483648 is out of"),
        (SparseCode, {"active": [1, 70000]}, "SparseCode.active[1]: 70000 is out of range"),
        (Image, {"data": [0, -1]}, "Image.data[1]: -1 is out of range for uint8"),
    ],
)
def test_an_integer_out_of_its_types_range_names_the_field(cls, values, says):
    with pytest.raises(ValueError) as e:
        set_fields(cls(), values)
    assert says in str(e.value)


def test_every_integer_type_takes_its_whole_range():
    assert INT_RANGES["uint32"] == (0, 2**32 - 1) and INT_RANGES["int8"] == (-128, 127)
    msg = Keypoints()
    set_fields(msg, {"sequence_id": 2**32 - 1, "perspective": 0, "actor": 255})
    assert (msg.sequence_id, msg.actor) == (2**32 - 1, 255)


@pytest.mark.parametrize("value", ["-1", "99999999999"])
def test_pub_refuses_it_in_one_line_with_status_2(mns, value):
    res = mns("topic", "pub", "/x", "mns_msgs/msg/Keypoints", f"{{sequence_id: {value}}}", "--once")
    err = res.stderr.strip()
    assert res.returncode == 2, (res.stdout, err)
    assert len(err.splitlines()) == 1 and f"sequence_id: {value} is out of range for uint32" in err
    assert "publishing" not in res.stdout
