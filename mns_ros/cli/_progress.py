"""When ``mns`` draws progress bars: for a person at a terminal only, never into a log
file or a pipe (the stage lines still go there)."""

from __future__ import annotations

import sys


def bars(quiet: bool = False) -> bool:
    return not quiet and sys.stderr.isatty()
