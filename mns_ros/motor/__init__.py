"""The executive module (thesis 5.1.1): the CACLA reach and grasp policy, grasp episodes in the
simulator, motor training, the demonstrator, and one requested grasp as a state machine."""

from .._lazy import exports

_NAMES = {
    "ExecutivePolicy": ".executive",
    "ObjectInfo": ".executive",
    "GraspRecord": ".episode",
    "run_grasp": ".episode",
    "GraspJob": ".job",
    "JobConfig": ".job",
    "Profile": ".train",
    "load_policy": ".train",
    "demonstrate": ".demonstrator",
}
__all__ = sorted(_NAMES)
__getattr__, __dir__ = exports(__name__, _NAMES)
