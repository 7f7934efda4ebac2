"""/diagnostics as the graph's nodes and ``mns play`` write it and clients read it: one
DiagnosticStatus per process, named by its node, with string values; among them the
endpoints matched to each of its subscriptions (``publishers/<topic>``) and publishers
(``subscribers/<topic>``), which ros/matching.py reads."""

from __future__ import annotations

import os

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

# topics every node has, which say nothing about the graph
PLUMBING = ("/parameter_events", "/rosout", "/diagnostics")


def match_values(node, skip=()) -> dict[str, str]:
    """The node's current matched counts, keyed as ros/matching.py reads them; the
    subscriptions named in ``skip`` (optional inputs) are left out."""
    values = {
        f"publishers{s.topic_name}": str(s.get_publisher_count())
        for s in node.subscriptions
        if s.topic_name not in PLUMBING and s.topic_name not in skip
    }
    values.update(
        {
            f"subscribers{p.topic_name}": str(p.get_subscription_count())
            for p in node.publishers
            if p.topic_name not in PLUMBING
        }
    )
    return values


def status_array(node, values: dict[str, str], message: str, warn: bool = False):
    """A DiagnosticArray of one status for ``node`` (OK, or WARN), its pid first."""

    values = {"pid": str(os.getpid()), **values}
    level = DiagnosticStatus.WARN if warn else DiagnosticStatus.OK
    status = DiagnosticStatus(
        name=node.get_fully_qualified_name(),
        hardware_id="mns_ros",
        level=level,
        message=message,
        values=[KeyValue(key=k, value=v) for k, v in values.items()],
    )
    msg = DiagnosticArray(status=[status])
    msg.header.stamp = node.get_clock().now().to_msg()
    return msg


def values_by_node(msg) -> dict[str, dict[str, str]]:
    """Node name (without the leading '/') -> its values, of one DiagnosticArray."""
    return {st.name.lstrip("/"): {kv.key: kv.value for kv in st.values} for st in msg.status}
