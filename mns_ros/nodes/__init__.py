"""The graph's nodes, thin rclpy adapters (messages to arrays and back, no learning maths: that
lives in mns_ros.models and is shared with the offline pipeline), and the pure classes they
use: the sequence gate, STSa's pairing, drop accounting."""

from .._lazy import exports

_NAMES = {
    "MnsNode": ".node",
    "BadMessage": ".errors",
    "ParameterError": ".errors",
    "StartupError": ".errors",
    "SequenceGate": ".gate",
    "GatedStream": ".gated_stream",
    "CodePairing": ".pairing",
    "Drops": ".drops",
}
__all__ = sorted(_NAMES)
__getattr__, __dir__ = exports(__name__, _NAMES)
