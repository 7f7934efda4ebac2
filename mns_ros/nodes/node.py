"""What every mns node shares: parameters from the graph declaration, publishers and
subscriptions typed and profiled by it, bad-input accounting (drop, warn once per cause
with a rate limit, count on /diagnostics), matches counted both ways, and ``run``, the
``main`` of every node executable."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.serialization import deserialize_message

from ..graph import TOPICS, NodeSpec
from ..params_file import ParamsFileError, check_params_argv
from ..ros.diagnostics import match_values, status_array
from ..ros.gaps import SequenceGaps
from ..ros.introspect import import_type
from ..ros.procs import exit_with_parent
from ..ros.qos import profile
from ..ros.spin import spin_until_stopped
from .drops import Drops
from .errors import BadMessage, ParameterError, StartupError
from .params import Check, declare

__all__ = ["DIAGNOSTICS_PERIOD_S", "MnsNode", "run"]

DIAGNOSTICS_PERIOD_S = 1.0


class MnsNode(Node):
    """Base class of the graph's nodes, one per :class:`~mns_ros.graph.NodeSpec`.

    Parameter values are in ``self.p``. ``self.publisher(topic)`` and
    ``self.subscription(topic, callback)`` take the topic's type and QoS from the
    declaration. ``self.parse(convert, ...)`` drops a bad message (counted, warned at most
    every 10 s per cause); ``self.count(what)`` counts what was processed; both go out on
    /diagnostics every second, with the endpoints matched to each input and output."""

    CHECKS: Mapping[str, Check] = {}  # extra parameter checks of a subclass

    def __init__(
        self,
        spec: NodeSpec,
        name: str | None = None,
        defaults: Mapping[str, Any] | None = None,
        **kwargs: Any,
    ):
        super().__init__(name or spec.name, **kwargs)
        self.spec = spec
        self._matched_total: dict[str, int] = {}
        self._optional: set[str] = set()  # inputs the graph may lack (mns_ros.ros.matching)
        self.gaps = SequenceGaps()
        self.p = declare(self, spec.params, {**spec.fixed, **(defaults or {})}, self.CHECKS)
        self.drop = Drops(self.get_logger().warning)
        self.stats: dict[str, int] = {}
        self.timings: dict[str, tuple[float, float]] = {}  # what -> (last, longest) ms
        self.streams: list = []  # the node's GatedStreams (their state goes on /diagnostics)
        self._diagnostics = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_timer(DIAGNOSTICS_PERIOD_S, self.publish_diagnostics)

    # --- entities of the declared topics -------------------------------------------------
    def publisher(self, topic: str):
        t = TOPICS[topic]
        events = PublisherEventCallbacks(matched=self._match_counter("subscribers", topic))
        return self.create_publisher(
            import_type(t.type), topic, profile(t.qos), event_callbacks=events
        )

    def subscription(self, topic: str, callback: Callable[[Any], None], optional: bool = False):
        """Subscribe to a declared topic. Messages arrive serialized: one larger than the
        type's limit is dropped before any work (``oversized``); the publishers' sequence
        numbers show messages lost on the way (``lost/<topic>`` on /diagnostics). An
        ``optional`` input (the clock) is not required for the graph to count as matched."""
        t = TOPICS[topic]
        cls = import_type(t.type)
        limit = t.max_bytes
        name = self.resolve_topic_name(topic)

        def on_raw(data: bytes, info) -> None:
            if limit is not None and len(data) > limit:
                self.drop("oversized", f"{name}: a message of {len(data)} bytes, at most {limit}")
                return
            self.gaps.see(name, info.get("publisher_gid"), info.get("publication_sequence_number"))
            try:
                msg = deserialize_message(data, cls)
            except Exception as exc:  # the bytes are not a message of this type
                self.drop("undecodable", f"{name}: {type(exc).__name__}")
                return
            callback(msg)

        if optional:
            self._optional.add(name)
        events = SubscriptionEventCallbacks(matched=self._match_counter("publishers", topic))
        return self.create_subscription(
            cls, topic, on_raw, profile(t.qos), raw=True, event_callbacks=events
        )

    def _match_counter(self, side: str, topic: str):
        """A matched-event callback keeping ``<side>_total/<topic>``: every endpoint the
        entity has matched since the node started, gone ones included. DDS keeps a dead
        process's endpoints matched until their lease runs out (~20 s), so only this total
        shows that a node started again has been matched (mns_ros.ros.matching). On a match
        /diagnostics goes out at once, so that waiting clients see it."""
        name = self.resolve_topic_name(topic)

        def on_matched(info) -> None:
            self._matched_total[f"{side}_total{name}"] = info.total_count
            self.publish_diagnostics()

        return on_matched

    # --- inputs and accounting -----------------------------------------------------------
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

    def timed(self, what: str, work: Callable[[], Any]) -> Any:
        """Run ``work``; its last and longest wall time go to /diagnostics as
        ``time/WHAT_ms_last`` and ``_ms_max`` (what a learning step costs the graph)."""
        t0 = time.perf_counter()
        try:
            return work()
        finally:
            ms = (time.perf_counter() - t0) * 1e3
            self.timings[what] = (ms, max(ms, self.timings.get(what, (0.0, 0.0))[1]))

    def diagnostic_values(self) -> dict[str, str]:
        """Extra key/values for /diagnostics; subclasses add their state."""
        return {}

    def publish_diagnostics(self) -> None:
        drops = self.drop
        message = "ok"
        if drops.total:
            causes = ", ".join(f"{c} {n}" for c, n in sorted(drops.counts.items()))
            message = f"dropped {drops.total} bad message(s): {causes}"
        values = {f"dropped/{c}": str(n) for c, n in sorted(drops.counts.items())}
        values["dropped/total"] = str(drops.total)
        values.update({k: str(v) for k, v in sorted(self.stats.items())})
        for what, (last, longest) in sorted(self.timings.items()):
            values[f"time/{what}_ms_last"] = f"{last:.1f}"
            values[f"time/{what}_ms_max"] = f"{longest:.1f}"
        values.update(match_values(self, skip=self._optional))
        values.update({f"lost{t}": str(n) for t, n in sorted(self.gaps.lost.items())})
        values.update({k: str(v) for k, v in sorted(self._matched_total.items())})
        values["rss_mb"] = f"{_rss_mb():.1f}"
        for i, stream in enumerate(self.streams):
            key = "" if len(self.streams) == 1 else f"/{i}"
            values[f"sequences/pending{key}"] = str(stream.gate.pending)
            values[f"inputs/held{key}"] = str(stream.gate.held)
        values.update(self.diagnostic_values())
        self._diagnostics.publish(status_array(self, values, message, warn=bool(drops.total)))


def _rss_mb() -> float:
    """This process's resident memory in MB (Linux /proc; 0 elsewhere)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6
    except (OSError, ValueError, IndexError):
        return 0.0


def _node_name(default: str, argv: Sequence[str]) -> str:
    """The name the node would have had: a ``__node:=NAME`` remap, else its default."""
    for a in argv:
        for prefix in ("__node:=", "__name:="):
            if a.startswith(prefix):
                return a[len(prefix) :]
    return default


def run(make: Callable[[], MnsNode], name: str, args: Sequence[str] | None = None) -> int:
    """``main`` of a node executable: spin until Ctrl-C / SIGTERM; a bad parameter or
    start-up failure is one line on stderr and exit status 2. Started by the launcher, it
    exits with its parent."""
    exit_with_parent()
    argv = sys.argv if args is None else args
    try:
        check_params_argv(argv)
    except ParamsFileError as exc:
        print(f"[{_node_name(name, argv)}] cannot start: {exc}", file=sys.stderr, flush=True)
        return 2
    rclpy.init(args=args)
    try:
        node = make()
    except (ParameterError, StartupError) as exc:
        shown = _node_name(name, argv)
        print(f"[{shown}] cannot start: {exc}", file=sys.stderr, flush=True)
        # Leave at once: tearing down a half-built node races the middleware's discovery
        # threads and crashed (SIGSEGV in destroy_when_not_in_use, about 1 start in 50
        # under load); a node that never started has nothing to flush or say goodbye to.
        sys.stdout.flush()
        os._exit(2)
    except Exception:
        if rclpy.ok():
            raise
        # Stopped (SIGTERM, the parent's end) while it was being built: entities made on
        # the dead context fail; that is the stop, not an error. Leave at once, as above.
        sys.stdout.flush()
        os._exit(0)
    return spin_until_stopped(node)
