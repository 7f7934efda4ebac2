"""rclpy helpers shared by the nodes, the client and the ``mns`` command (no learning maths)."""

from .._lazy import exports

_NAMES = {
    "GraphProcesses": ".launcher",
    "GraphStartError": ".launcher",
    "start_and_wait": ".launcher",
    "claim_domain_id": ".domain",
    "import_type": ".introspect",
    "message_to_yaml": ".introspect",
    "NetnsError": ".netns",
    "TwoHosts": ".netns",
    "poll_until": ".waits",
    "stamp_ns": ".stamps",
    "time_msg": ".stamps",
    "unmatched": ".matching",
    "values_by_node": ".diagnostics",
}
__all__ = sorted(_NAMES)
__getattr__, __dir__ = exports(__name__, _NAMES)
