"""The MuJoCo scene: the iCub arm from its DH tables, the simulator API (ArmSim), the
right eye (PinholeCamera), the grasp tasks and the lockstep with a controller."""

from .._lazy import exports

_NAMES = {
    "ArmSim": ".arm",
    "Lockstep": ".lockstep",
    "PinholeCamera": ".camera",
    "rotate_about_workspace": ".camera",
    "Placement": ".tasks",
    "sample_placement": ".tasks",
}
__all__ = sorted(_NAMES)
__getattr__, __dir__ = exports(__name__, _NAMES)
