"""argparse types shared by the `mns` verbs and the benchmarks, so that every bad number reads
the same way."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

_NAMES = {int: "integer", float: "number"}


def positive(kind: type = float) -> Callable[[str], int | float]:
    """An argparse ``type``: a finite number of ``kind`` (int or float) above zero."""

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            value = None
        if value is None or not value > 0 or not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"expected a positive {_NAMES[kind]}, got {text!r}")
        return value

    parse.__name__ = f"positive_{kind.__name__}"
    return parse


positive_int = positive(int)
positive_float = positive(float)
