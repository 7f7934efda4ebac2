"""Drop accounting (pure Python): per cause a count, and a warning at most every
``period`` seconds per cause, saying how many more went since the last one."""

from __future__ import annotations

import time
from collections.abc import Callable

__all__ = ["WARN_PERIOD_S", "Drops"]

WARN_PERIOD_S = 10.0


class Drops:
    """``drops(cause, detail)`` counts one dropped message and maybe warns through ``warn``."""

    def __init__(
        self,
        warn: Callable[[str], None],
        period: float = WARN_PERIOD_S,
        clock: Callable[[], float] = time.monotonic,
    ):
        self._warn = warn
        self._period = period
        self._clock = clock
        self.counts: dict[str, int] = {}
        self._last_warn: dict[str, float] = {}
        self._since_warn: dict[str, int] = {}

    def __call__(self, cause: str, detail: str) -> None:
        self.counts[cause] = self.counts.get(cause, 0) + 1
        now = self._clock()
        last = self._last_warn.get(cause)
        if last is None or now - last >= self._period:
            extra = self._since_warn.get(cause, 0)
            more = f" ({extra} more dropped for this cause since the last warning)" if extra else ""
            self._warn(f"dropped a message [{cause}]: {detail}{more}")
            self._last_warn[cause] = now
            self._since_warn[cause] = 0
        else:
            self._since_warn[cause] = self._since_warn.get(cause, 0) + 1

    @property
    def total(self) -> int:
        return sum(self.counts.values())
