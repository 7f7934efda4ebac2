"""How ``cacla_motor`` says it gave a grasp up: a warning on /rosout in one fixed form.

An abandoned grasp (the simulator refused the object, its pose never came, the simulator
was reset mid-grasp) has no END or RESULT event; a client that waits for them
(:class:`mns_ros.ros.graph_client.GraphClient`) reads this warning to stop waiting and
say why. Plain log text, so ``ros2 topic echo /rosout`` shows it as it is."""
from __future__ import annotations

import re

ABANDONED = "sequence {seq} ({grasp} by {actor}) abandoned: {why}"
_PATTERN = re.compile(r"sequence (\d+) \(\w+ by \w+\) abandoned: (.*)", re.S)


def parse_abandoned(text: str) -> tuple[int, str] | None:
    """(sequence id, why) of an ABANDONED warning, else None."""
    m = _PATTERN.fullmatch(text)
    return (int(m.group(1)), m.group(2)) if m else None
