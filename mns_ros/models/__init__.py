"""The learning rules of the model, in pure numpy and numba (no rclpy, no MuJoCo): shared by
the offline pipeline and the nodes."""

from .._lazy import exports

_NAMES = {
    "MSOM": ".msom",
    "BAL": ".bal",
    "GeneRec": ".generec",
    "STSa": ".som",
    "CACLA": ".cacla",
    "MLP": ".mlp",
    "BackpropNet": ".backprop",
    "kwta_indices": ".kwta",
    "code_from_indices": ".kwta",
    "ModelFileError": ".io",
    "load_npz": ".io",
    "save_npz": ".io",
    "association_measures": ".metrics",
    "map_measures": ".metrics",
    "perspective_invariance": ".metrics",
}
__all__ = sorted(_NAMES)
__getattr__, __dir__ = exports(__name__, _NAMES)
