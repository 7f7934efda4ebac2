"""Header stamps and simulation time, in integer nanoseconds: the one conversion every
node, client, bag reader and benchmark uses (a float second would round a 80 ms step)."""

from __future__ import annotations

from builtin_interfaces.msg import Time

__all__ = ["seconds_to_ns", "stamp_ns", "time_msg"]

NS = 1_000_000_000


def stamp_ns(stamp) -> int:
    """Nanoseconds of a ``builtin_interfaces/Time`` (a header stamp, or a rosbags one)."""
    return int(stamp.sec) * NS + int(stamp.nanosec)


def time_msg(ns: int) -> Time:
    """The ``builtin_interfaces/Time`` of ``ns`` nanoseconds."""
    return Time(sec=int(ns // NS), nanosec=int(ns % NS))


def seconds_to_ns(t: float) -> int:
    return int(round(t * 1e9))
