"""What every mns node shares: declared and validated parameters, bad-input accounting
(drop, warn once per cause with a rate limit, count on /diagnostics), and a ``main`` that
exits cleanly on Ctrl-C or SIGTERM and with one clear line on a bad parameter."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node

from ..ros.diagnostics import PLUMBING, match_values, status_array
from ..ros.spin import spin_until_stopped
from .convert import BadMessage

WARN_PERIOD_S = 10.0  # at most one warning per cause in this period
DIAGNOSTICS_PERIOD_S = 1.0


@dataclass(frozen=True)
class Param:
    """A node parameter: default, description, and what values are allowed."""

    name: str
    default: Any
    description: str
    range: tuple[float, float] | None = None  # inclusive, for numbers
    choices: tuple[str, ...] | None = None  # for strings
    check: Callable[[Any], str | None] | None = None  # returns what is wrong, or None

    def descriptor(self) -> ParameterDescriptor:
        d = ParameterDescriptor(description=self.description, read_only=True)
        if self.range is not None and isinstance(self.default, bool):
            raise TypeError(f"parameter {self.name}: a bool has no range")
        if self.range is not None and isinstance(self.default, int):
            d.integer_range = [
                IntegerRange(from_value=int(self.range[0]), to_value=int(self.range[1]), step=1)
            ]
        elif self.range is not None:
            d.floating_point_range = [
                FloatingPointRange(
                    from_value=float(self.range[0]), to_value=float(self.range[1]), step=0.0
                )
            ]
        if self.choices:
            d.additional_constraints = "one of: " + ", ".join(self.choices)
        return d

    def allowed(self) -> str:
        if self.range is not None:
            return f"{self.range[0]} .. {self.range[1]}"
        if self.choices:
            return "one of " + ", ".join(self.choices)
        return f"a {type(self.default).__name__}"


class ParameterError(ValueError):
    """A parameter value the node cannot start with."""


class StartupError(RuntimeError):
    """Anything else that stops a node at start-up (e.g. a missing or damaged model file)."""


class BadInput:
    """Drop accounting: per cause a count, and a warning at most every WARN_PERIOD_S."""

    def __init__(self, logger):
        self._logger = logger
        self.counts: dict[str, int] = {}
        self._last_warn: dict[str, float] = {}
        self._since_warn: dict[str, int] = {}

    def __call__(self, cause: str, detail: str) -> None:
        self.counts[cause] = self.counts.get(cause, 0) + 1
        now = time.monotonic()
        last = self._last_warn.get(cause)
        if last is None or now - last >= WARN_PERIOD_S:
            extra = self._since_warn.get(cause, 0)
            more = f" ({extra} more dropped for this cause since the last warning)" if extra else ""
            self._logger.warning(f"dropped a message [{cause}]: {detail}{more}")
            self._last_warn[cause] = now
            self._since_warn[cause] = 0
        else:
            self._since_warn[cause] = self._since_warn.get(cause, 0) + 1

    @property
    def total(self) -> int:
        return sum(self.counts.values())


class MnsNode(Node):
    """Base class of the graph's nodes. Subclasses list their parameters in ``PARAMS``;
    values are in ``self.p`` after validation. ``self.drop(cause, detail)`` rejects a bad
    message; ``self.stats`` counts what was processed; both appear on /diagnostics."""

    PARAMS: Sequence[Param] = ()

    def __init__(self, name: str, **kwargs: Any):
        self._matched_total: dict[str, int] = {}  # set before Node makes its publishers
        super().__init__(name, **kwargs)
        self.p = self._declare(self.PARAMS)
        self.drop = BadInput(self.get_logger())
        self.stats: dict[str, int] = {}
        self._diagnostics = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics)

    # Every match and unmatch of a publisher or subscription is counted, and /diagnostics
    # goes out at once so that its counts are current (see ros/matching.py for their use).
    def create_publisher(self, msg_type, topic, qos_profile, **kwargs):
        on_matched = self._match_counter("subscribers", topic, kwargs)
        if on_matched is not None:
            kwargs["event_callbacks"] = PublisherEventCallbacks(matched=on_matched)
        return super().create_publisher(msg_type, topic, qos_profile, **kwargs)

    def create_subscription(self, msg_type, topic, callback, qos_profile, **kwargs):
        on_matched = self._match_counter("publishers", topic, kwargs)
        if on_matched is not None:
            kwargs["event_callbacks"] = SubscriptionEventCallbacks(matched=on_matched)
        return super().create_subscription(msg_type, topic, callback, qos_profile, **kwargs)

    def _match_counter(self, side: str, topic: str, kwargs: dict):
        """A matched-event callback keeping ``<side>_total/<topic>``: every endpoint the
        entity has matched since the node started, gone ones included. DDS keeps a dead
        process's endpoints matched until their lease runs out (~20 s), so only this total
        shows that a node started again has been matched. None for the plumbing topics and
        for a caller that brings event callbacks of its own."""
        name = self.resolve_topic_name(topic)
        if name in PLUMBING or kwargs.get("event_callbacks") is not None:
            return None

        def on_matched(info) -> None:
            self._matched_total[f"{side}_total{name}"] = info.total_count
            if hasattr(self, "_diagnostics"):
                self._publish_diagnostics()

        return on_matched

    def _declare(self, params: Sequence[Param]) -> SimpleNamespace:
        values = {}
        for p in params:
            try:
                value = self.declare_parameter(p.name, p.default, p.descriptor()).value
            except InvalidParameterTypeException as exc:
                raise ParameterError(
                    f"parameter '{p.name}' must be {_type_name(p.default)} ({p.allowed()}); "
                    f"{str(exc).split(':')[0]}"
                ) from None
            except InvalidParameterValueException:
                raise ParameterError(
                    f"parameter '{p.name}' is out of range: allowed {p.allowed()}"
                ) from None
            problem = None
            if p.choices and value not in p.choices:
                problem = f"allowed {p.allowed()}"
            elif p.check is not None:
                problem = p.check(value)
            if problem:
                raise ParameterError(f"parameter '{p.name}' = {value!r}: {problem}")
            values[p.name] = value
        return SimpleNamespace(**values)

    def parse(self, convert: Callable[..., Any], *args: Any) -> Any:
        """``convert(*args)``, or None after dropping the message when it raises
        BadMessage (the one place a callback turns a bad message into a counted drop)."""
        try:
            return convert(*args)
        except BadMessage as exc:
            self.drop(exc.cause, str(exc))
            return None

    def count(self, what: str, n: int = 1) -> None:
        self.stats[what] = self.stats.get(what, 0) + n

    def diagnostic_values(self) -> dict[str, str]:
        """Extra key/values for /diagnostics; subclasses add their state."""
        return {}

    def _publish_diagnostics(self) -> None:
        dropped = self.drop.total
        message = (
            f"dropped {dropped} bad message(s): "
            + ", ".join(f"{c} {n}" for c, n in sorted(self.drop.counts.items()))
            if dropped
            else "ok"
        )
        values = {f"dropped/{c}": str(n) for c, n in sorted(self.drop.counts.items())}
        values["dropped/total"] = str(dropped)
        values.update({k: str(v) for k, v in sorted(self.stats.items())})
        # endpoints matched to each input and output now, and the totals since start:
        # ros/matching.py reads from them whether the graph is whole
        values.update(match_values(self))
        values.update({k: str(v) for k, v in sorted(self._matched_total.items())})
        values.update(self.diagnostic_values())
        self._diagnostics.publish(status_array(self, values, message, warn=bool(dropped)))


def _type_name(value: Any) -> str:
    return {
        bool: "true or false",
        int: "an integer",
        float: "a floating-point number (e.g. 1.0)",
        str: "a string",
    }.get(type(value), type(value).__name__)


def _node_name(node_class: type, argv: Sequence[str]) -> str:
    """The name the node would have had: a ``__node:=NAME`` remap, else its default."""
    for a in argv:
        for prefix in ("__node:=", "__name:="):
            if a.startswith(prefix):
                return a[len(prefix) :]
    return getattr(node_class, "DEFAULT_NAME", node_class.__name__)


def run(node_class: type, args: Sequence[str] | None = None) -> int:
    """``main`` of a node executable: spin until Ctrl-C / SIGTERM; a bad parameter or
    start-up failure is one line on stderr and exit status 2."""
    rclpy.init(args=args)
    try:
        node = node_class()
    except (ParameterError, StartupError) as exc:
        print(
            f"[{_node_name(node_class, sys.argv if args is None else args)}] cannot start: {exc}",
            file=sys.stderr,
            flush=True,
        )
        # Leave at once: tearing down a half-built node races the middleware's discovery
        # threads and crashed (SIGSEGV in destroy_when_not_in_use, about 1 start in 50
        # under load); a node that never started has nothing to flush or say goodbye to.
        sys.stdout.flush()
        os._exit(2)
    return spin_until_stopped(node)
