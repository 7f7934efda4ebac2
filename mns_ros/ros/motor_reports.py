"""The fixed forms of what ``cacla_motor`` says that clients act on.

- An abandoned grasp (the simulator refused the object, its pose never came, the simulator
  was reset mid-grasp) has no END or RESULT event; a client that waits for them
  (:class:`mns_ros.client.MnsClient`) reads the ABANDONED warning on /rosout to
  stop waiting and say why. Plain log text, so ``ros2 topic echo /rosout`` shows it as it is.
- A request refused with NOT_READY (no joint states of the actor yet) is one a client may
  ask again: a motor node just started has not yet heard the simulator."""

from __future__ import annotations

import re

ABANDONED = "sequence {seq} ({grasp} by {actor}) abandoned: {why}"
_PATTERN = re.compile(r"sequence (\d+) \(\w+ by \w+\) abandoned: (.*)", re.S)

NOT_READY = "no joint states of the {who} yet on {topic} (is arm_sim running{hint}?)"
_NOT_READY_HEAD = NOT_READY.split("{who}")[0]


def parse_abandoned(text: str) -> tuple[int, str] | None:
    """(sequence id, why) of an ABANDONED warning, else None."""
    m = _PATTERN.fullmatch(text)
    return (int(m.group(1)), m.group(2)) if m else None


def is_not_ready(refusal: str) -> bool:
    """Whether a RequestGrasp refusal is NOT_READY (worth asking again shortly)."""
    return refusal.startswith(_NOT_READY_HEAD)
