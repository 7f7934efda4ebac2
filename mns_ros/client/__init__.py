"""The public Python API over a running graph: :class:`MnsClient` (wait until the graph is
ready, perform grasps, watch the codes live), :class:`GraspResult` with its
:class:`GraspStatus`, and :class:`Sequence`, every message of one grasp."""

from .client import ClientError, GraspResult, GraspStatus, MnsClient, actor_of
from .records import CODE_TOPICS, Sequence

__all__ = [
    "CODE_TOPICS",
    "ClientError",
    "GraspResult",
    "GraspStatus",
    "MnsClient",
    "Sequence",
    "actor_of",
]
