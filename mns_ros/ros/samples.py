"""Fully populated example messages of every mns_msgs type, for ``mns check`` and the
tests: every field differs from its default, so a round trip that loses a field shows."""

from __future__ import annotations

from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point
from std_msgs.msg import Header

from .introspect import import_type, message_to_data

MNS_MSG_TYPES = (
    "mns_msgs/msg/SparseCode",
    "mns_msgs/msg/Keypoints",
    "mns_msgs/msg/GraspEvent",
    "mns_msgs/msg/Recognition",
)


def sample_message(type_name: str, seq: int = 7) -> Any:

    cls = import_type(type_name)
    header = Header(stamp=Time(sec=12, nanosec=345_000_000), frame_id="world")
    name = cls.__name__
    if name == "SparseCode":
        return cls(
            header=header,
            area=cls.AREA_STSP,
            rows=16,
            cols=16,
            k=3,
            active=[5, 17, 200],
            activations=[0.25] * 256,
            sequence_id=seq,
            step=4,
            final=True,
            missing_steps=3,
        )
    if name == "Keypoints":
        return cls(
            header=header,
            actor=cls.ACTOR_OTHER,
            perspective=90,
            sequence_id=seq,
            step=3,
            points=[Point(x=0.01 * i, y=-0.02 * i, z=0.5) for i in range(cls.N_POINTS)],
            retina=[(i % 9) / 10.0 - 0.4 for i in range(cls.N_RETINA)],
        )
    if name == "GraspEvent":
        return cls(
            header=header,
            phase=cls.PHASE_END,
            grasp=cls.GRASP_PRECISION,
            actor=cls.ACTOR_OTHER,
            perspective=270,
            sequence_id=seq,
            steps=21,
            success=True,
            reason="sample reason",
        )
    if name == "Recognition":
        return cls(
            header=header,
            sequence_id=seq,
            step=20,
            final=True,
            perspective=180,
            source=cls.SOURCE_MIRROR,
            grasp=cls.GRASP_SIDE,
            scores=[0.125, 0.75, 0.125],
            missing_steps=1,
        )
    raise ValueError(f"no sample for type '{type_name}'")


def same_message(a: Any, b: Any) -> bool:
    """Field-by-field equality that treats array.array, lists and numpy arrays alike."""

    return message_to_data(a, truncate_length=None) == message_to_data(b, truncate_length=None)


# `ros2 topic echo` options the echo samples are printed with (name -> echo_text kwargs).
ECHO_OPTIONS: dict[str, dict[str, Any]] = {
    "default": {"truncate_length": 128},
    "full_length": {"truncate_length": None},
    "truncate_5": {"truncate_length": 5},
    "no_arr": {"truncate_length": 128, "no_arr": True},
    "no_str": {"truncate_length": 128, "no_str": True},
    "flow_style": {"truncate_length": 128, "flow_style": True},
}
# (type, field) pairs printed with --field, besides the whole messages.
ECHO_FIELDS = (
    ("sensor_msgs/msg/JointState", "header"),
    ("sensor_msgs/msg/JointState", "header.stamp.sec"),
    ("sensor_msgs/msg/JointState", "position"),
    ("diagnostic_msgs/msg/DiagnosticArray", "status"),
    ("geometry_msgs/msg/PoseStamped", "pose.position"),
    ("mns_msgs/msg/SparseCode", "area"),
)

# Floats YAML prints in different forms: small, large, signed zero, not finite.
_FLOATS = [1e-05, 1.5e-07, 1e20, 123456789.125, -0.0, 0.1, float("nan"), float("inf"), -2.5]


def echo_sample(type_name: str) -> Any:
    """A message of one of the graph's types whose ``ros2 topic echo`` output exercises
    every rule of it: byte fields, small and large floats, long sequences and strings,
    strings YAML must quote, an empty sequence."""
    cls = import_type(type_name)
    name = type_name.rsplit("/", 1)[-1]
    header = Header(stamp=Time(sec=12, nanosec=5), frame_id="world")
    if name in ("SparseCode", "Keypoints", "GraspEvent", "Recognition"):
        msg = sample_message(type_name)
        if name == "SparseCode":
            msg.activations = [1e-7 * i for i in range(256)]
        if name == "GraspEvent":
            msg.reason = "yes: 'quoted' \"twice\" # not a comment " + "x" * 130
        return msg
    if name == "JointState":
        return cls(
            header=header,
            name=["shoulder_pitch", "null", "", "µ-joint", "a: b"],
            position=_FLOATS,
            velocity=[0.25 * i for i in range(200)],
            effort=[],
        )
    if name == "Image":
        return cls(
            header=header, height=2, width=100, encoding="mono8", step=100, data=bytes(range(200))
        )
    if name == "PoseStamped":
        msg = cls(header=header)
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = 1e-05, -1e20, 0.3
        msg.pose.orientation.w = 1.0
        return msg
    if name == "Clock":
        msg = cls()
        msg.clock.sec, msg.clock.nanosec = 3, 80_000_000
        return msg
    if name == "DiagnosticArray":
        values = [KeyValue(key="dropped/nan", value="3"), KeyValue(key="rss_mb", value="81.5")]
        return cls(
            header=header,
            status=[
                DiagnosticStatus(
                    level=DiagnosticStatus.OK,
                    name="f5: mns",
                    message="ok",
                    hardware_id="",
                    values=values,
                ),
                DiagnosticStatus(level=DiagnosticStatus.ERROR, name="stsa", message="x" * 140),
            ],
        )
    raise ValueError(f"no echo sample for type '{type_name}'")
