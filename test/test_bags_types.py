"""Message definitions for bags: rosbags' type hashes equal rosidl's for every mns_msgs
type and the standard types the graph uses, whether the definitions come from the
installed share/ or from the source checkout's msg_defs/."""

from __future__ import annotations

import pytest

from mns_ros.bags import types as bag_types

pytestmark = pytest.mark.unit

STANDARD = (
    "sensor_msgs/msg/JointState",
    "sensor_msgs/msg/Image",
    "rosgraph_msgs/msg/Clock",
    "diagnostic_msgs/msg/DiagnosticArray",
    "std_msgs/msg/String",
    "geometry_msgs/msg/Point",
)


def test_mns_msgs_are_all_found():
    names = bag_types.mns_msg_types()
    assert names == [
        "mns_msgs/msg/Development",
        "mns_msgs/msg/GraspEvent",
        "mns_msgs/msg/Keypoints",
        "mns_msgs/msg/Recognition",
        "mns_msgs/msg/SparseCode",
    ]


@pytest.mark.parametrize("type_name", bag_types.mns_msg_types() + list(STANDARD))
def test_rosbags_hash_equals_rosidl(type_name):
    registry = bag_types.TypeRegistry()
    expected = bag_types.rosidl_hash(type_name)
    assert expected and expected.startswith("RIHS01_")
    assert registry.hash(type_name) == expected


def test_source_checkout_definitions_when_not_installed(monkeypatch):
    """With no install prefix to search, mns_msgs comes from msg_defs/ and still hashes as
    the installed (rosidl-built) types do."""
    installed = {t: bag_types.rosidl_hash(t) for t in bag_types.mns_msg_types()}
    monkeypatch.setattr(bag_types, "prefixes", lambda: [])
    assert bag_types.mns_msgs_dir() == bag_types._SOURCE_MSG_DIR
    registry = bag_types.TypeRegistry()
    for type_name, expected in installed.items():
        assert registry.hash(type_name) == expected
    assert all("msg_defs/msg" in registry.sources[t] for t in installed)
    # standard types then come from rosbags' own ROS 2 kilted store, with the same hashes
    assert registry.hash("sensor_msgs/msg/JointState").startswith("RIHS01_")
    assert "rosbags" in registry.sources["sensor_msgs/msg/JointState"]


def test_definition_text_round_trips_to_the_same_hash():
    registry = bag_types.TypeRegistry()
    msgdef, digest = registry.definition("mns_msgs/msg/Keypoints")
    assert "geometry_msgs/Point[] points" in msgdef and "MSG: std_msgs/Header" in msgdef
    assert bag_types.digest_of("mns_msgs/msg/Keypoints", msgdef) == digest


def test_unknown_type_names_what_was_searched():
    registry = bag_types.TypeRegistry()
    with pytest.raises(bag_types.UnknownTypeError, match="foo_msgs/msg/Bar.*share/<pkg>/msg"):
        registry.ensure("foo_msgs/msg/Bar")
    with pytest.raises(bag_types.UnknownTypeError, match="not a message type name"):
        registry.ensure("not a type")
