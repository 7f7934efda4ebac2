"""Messages lost on the way to a subscriber, from the publishers' own numbering (pure
Python): what the recorder and every node count on /diagnostics."""

from __future__ import annotations

__all__ = ["SequenceGaps"]


class SequenceGaps:
    """Messages lost on the way to a subscriber, per topic. Each publisher numbers what it
    sends 1, 2, 3... (rmw's publication_sequence_number): a jump from one publisher is that
    many messages that never came. A middleware without the numbers reports none."""

    def __init__(self) -> None:
        self.lost: dict[str, int] = {}
        self._last: dict[tuple, int] = {}  # (topic, publisher gid) -> last number seen

    def see(self, topic: str, gid, seq) -> None:
        if not seq or gid is None:
            return
        key = (topic, bytes(gid.get("data", b"")) if isinstance(gid, dict) else bytes(gid))
        last = self._last.get(key)
        if last is not None and seq > last + 1:
            self.lost[topic] = self.lost.get(topic, 0) + seq - last - 1
        if last is None or seq > last:
            self._last[key] = seq
