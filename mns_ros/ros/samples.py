"""Fully populated example messages of every mns_msgs type, for ``mns check`` and the
tests: every field differs from its default, so a round trip that loses a field shows."""

from __future__ import annotations

from typing import Any

from builtin_interfaces.msg import Time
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
