"""QoS of the graph, chosen on purpose.

Sequence streams (joint states, keypoints, retina input, codes) are *reliable* with a deep
keep-last queue, not the usual best-effort sensor profile: every step of a grasp moves an
MSOM's context (eq. 3.30), so one lost step changes every later code of the sequence, and a
replayed bag would no longer reproduce the recorded mirror activity. A reliable publisher
still serves best-effort subscribers (``ros2 topic echo`` adapts to either).
Events and recognitions are reliable too. Map pictures are best effort: a dropped frame
is harmless. Node status is latched (transient local, depth 1) for late joiners."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# Deep enough that a reader starved of CPU for seconds (a START releases a whole sequence
# at once; four views per step) loses nothing: a reliable keep-last writer overwrites
# samples a slow reader has not acknowledged once its history is full (measured: 1 grasp
# in 12 lost 1-2 visual steps at a client with depth 200 and two CPU hogs on 2 cores).
STREAM = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
EVENTS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
IMAGES = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=5,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
STATUS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


def watcher(profile: QoSProfile, depth: int = 1000) -> QoSProfile:
    """``profile`` with a deeper queue, for subscribers that watch the whole graph (the
    graph client of ``mns demo`` and the tests): a reliable keep-last reader drops its
    oldest message when its queue is full, and such a process can be starved of CPU for a
    moment while the graph bursts (a late START releases a whole sequence at once)."""
    return QoSProfile(
        history=profile.history,
        depth=depth,
        reliability=profile.reliability,
        durability=profile.durability,
    )


PROFILES = {"stream": STREAM, "events": EVENTS, "images": IMAGES, "status": STATUS}


def profile(name: str) -> QoSProfile:
    """The profile a topic of the graph declaration names (mns_ros.graph.Topic.qos)."""
    return PROFILES[name]
