"""Recording the graph into a bag, as ``ros2 bag record`` does: raw (serialised)
subscriptions, so messages are stored exactly as they travelled; each topic subscribed as
soon as discovery shows a publisher for it, with a QoS that matches every publisher seen
then (reliable only if all are, transient-local only if all are); the publishers' offered
QoS stored with the topic so a player can offer the same.

Timestamps are receive times: the middleware's reception stamp (system clock), or with
``use_sim_time`` the node's ROS clock (``/clock``) when the message is taken.

The bag is flushed every ``flush_interval`` seconds (see :mod:`mns_ros.bags.writer`):
a recorder killed with SIGKILL loses at most that last interval. SIGINT and SIGTERM (via
``stop``) finish the bag: MCAP summary and footer, then metadata.yaml."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from ..ros.gaps import SequenceGaps
from ..ros.introspect import import_type
from ..ros.waits import subscription_qos
from .qos import describe, offered_qos
from .types import UnknownTypeError, registry
from .writer import BagWriter

EXCLUDED_BY_DEFAULT = ("/rosout", "/parameter_events")
DISCOVERY_PERIOD_S = 0.1  # ros2 bag record polls the graph every 100 ms too
# Bursts of a fast graph wait here while the recorder's process is starved of CPU: a
# reliable keep-last reader still drops its oldest sample when its queue is full (seen with
# 100 on a loaded 2-core machine). Losses are counted from the publishers' sequence numbers.
SUBSCRIPTION_DEPTH = 1000


class RecordError(ValueError):
    """A topic the user named cannot be recorded (unknown type, several types...)."""


@dataclass
class RecordSummary:
    path: Path
    storage: str
    counts: dict[str, int]
    types: dict[str, str]
    skipped: dict[str, str] = field(default_factory=dict)
    seconds: float = 0.0
    lost: dict[str, int] = field(default_factory=dict)  # topic -> messages that never came

    def lost_line(self) -> str:
        """'' or '; LOST 3 messages (/joint_states 3): ...' for the summary line."""
        if not self.lost:
            return ""
        n = sum(self.lost.values())
        return (
            f"; LOST {n} message{'s' * (n != 1)} the publishers sent ("
            + ", ".join(f"{t} {k}" for t, k in sorted(self.lost.items()))
            + "): the recorder fell behind"
        )

    @property
    def message_count(self) -> int:
        return sum(self.counts.values())


class Recorder:
    """Subscribes to topics of ``node``'s graph as they appear and writes what arrives to
    ``writer``. ``topics``: exact names to record (None: every topic except
    EXCLUDED_BY_DEFAULT). The node's executor must be spun by the caller."""

    def __init__(
        self,
        node,
        writer: BagWriter,
        topics: Sequence[str] | None = None,
        flush_interval: float = 1.0,
        use_sim_time: bool = False,
        log: Callable[[str], None] = print,
    ):
        if not flush_interval > 0:
            raise ValueError(f"flush_interval must be > 0 seconds, got {flush_interval}")
        self.node = node
        self.writer = writer
        self.wanted = None if topics is None else {_absolute(t) for t in topics}
        self.use_sim_time = use_sim_time
        self.log = log
        self.subscriptions: dict[str, object] = {}
        self.types: dict[str, str] = {}
        self.skipped: dict[str, str] = {}
        self.gaps = SequenceGaps()
        self.error: str | None = None
        self._warned: dict[str, set[str]] = {}

        # wall-clock timers: with use_sim_time the node's clock stands still without /clock
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timers = [
            node.create_timer(DISCOVERY_PERIOD_S, self.discover, clock=steady),
            node.create_timer(flush_interval, writer.flush, clock=steady),
        ]
        self.discover()

    def waiting_for(self) -> list[str]:
        return sorted((self.wanted or set()) - set(self.subscriptions) - set(self.skipped))

    def unmatched(self) -> list[str]:
        """Named topics not yet recording from every publisher discovery shows: not
        subscribed yet, or the subscription not yet matched to each of them. Empty once a
        recording of named topics can miss nothing that is published from now on."""
        out = self.waiting_for()
        for topic, sub in self.subscriptions.items():
            if sub.get_publisher_count() < max(1, self.node.count_publishers(topic)):
                out.append(topic)
        return sorted(out)

    def discover(self) -> None:
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self.subscriptions:
                others = sorted(set(types) - {self.types[topic]} - self._warned.get(topic, set()))
                if others:  # a publisher of another type joined later
                    self._warned.setdefault(topic, set()).update(others)
                    self.log(
                        f"warning: {topic} now also carries {', '.join(others)}; "
                        f"only {self.types[topic]} is recorded"
                    )
                continue
            if topic in self.skipped:
                continue
            if self.wanted is None:
                if topic in EXCLUDED_BY_DEFAULT:
                    continue
            elif topic not in self.wanted:
                continue
            self._subscribe(topic, list(types))

    def _skip(self, topic: str, reason: str) -> None:
        self.skipped[topic] = reason
        if self.wanted is not None:
            self.error = f"cannot record '{topic}': {reason}"
        else:
            self.log(f"not recording {topic}: {reason}")

    def _subscribe(self, topic: str, types: list[str]) -> None:

        if len(types) != 1:
            self._skip(topic, f"it carries {len(types)} types ({', '.join(types)})")
            return
        publishers = self.node.get_publishers_info_by_topic(topic)
        if not publishers:
            return  # only subscribers so far: wait for a publisher, whose QoS we adopt
        try:
            type_name = registry().ensure(types[0])
            msg_class = import_type(type_name)
            msgdef, digest = registry().definition(type_name)
        except UnknownTypeError as exc:
            self._skip(topic, str(exc))
            return
        offered = {str(p.topic_type_hash) for p in publishers} - {digest}
        offered = {h for h in offered if h.startswith("RIHS01_")}
        if offered:
            self._skip(
                topic,
                f"its publishers' {type_name} (type hash {', '.join(sorted(offered))}) "
                f"differs from the definition installed here ({digest})",
            )
            return
        offers = [offered_qos(p.qos_profile) for p in publishers]
        self.writer.add_topic(topic, type_name, offers, msgdef=msgdef, digest=digest)
        qos = subscription_qos(self.node, topic, depth=SUBSCRIPTION_DEPTH)
        self.subscriptions[topic] = self.node.create_subscription(
            msg_class,
            topic,
            lambda data, info, t=topic: self._on_message(t, data, info),
            qos,
            raw=True,
        )
        self.types[topic] = type_name
        self.log(f"recording {topic} [{type_name}] ({describe(offers)})")

    @property
    def lost(self) -> dict[str, int]:
        return self.gaps.lost

    def _on_message(self, topic: str, data: bytes, info: dict) -> None:
        self.gaps.see(topic, info.get("publisher_gid"), info.get("publication_sequence_number"))
        stamp = 0 if self.use_sim_time else info.get("received_timestamp", 0)
        if not stamp:
            stamp = self.node.get_clock().now().nanoseconds
        self.writer.write(topic, stamp, data)

    def close(self) -> None:
        """Stop receiving and finish the bag."""
        for sub in self.subscriptions.values():
            self.node.destroy_subscription(sub)
        for timer in self._timers:
            self.node.destroy_timer(timer)
        self.subscriptions.clear()
        self.writer.close()


def _absolute(topic: str) -> str:
    return topic if topic.startswith("/") else "/" + topic


def record(
    path: str | Path,
    topics: Sequence[str] | None = None,
    storage: str = "mcap",
    compression: str = "none",
    duration: float | None = None,
    flush_interval: float = 1.0,
    use_sim_time: bool = False,
    stop: threading.Event | None = None,
    log: Callable[[str], None] = print,
    ready: threading.Event | None = None,
    custom_data: dict[str, str] | None = None,
) -> RecordSummary:
    """Record until ``stop`` is set or ``duration`` seconds pass, on a ROS context of its
    own (so it can run beside other nodes in one process). ``ready`` is set once every
    named topic is subscribed and matched to every publisher of it discovery shows (see
    :meth:`Recorder.unmatched`). If rclpy is shut down from outside (another context's
    signal handler in this process on Ctrl-C or SIGTERM), the recording ends as if
    stopped. Raises ValueError for a bad output path or option, RecordError when a named
    topic cannot be recorded (the bag is finished first)."""

    stop = stop or threading.Event()
    writer = BagWriter(path, storage=storage, compression=compression)
    context = rclpy.Context()
    # Signals are the caller's business: it decides when to stop, and the bag is then
    # finished here, not torn down by rclpy's own handler.
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = executor = recorder = None
    started = time.monotonic()
    try:
        overrides = [Parameter("use_sim_time", value=True)] if use_sim_time else []
        node = rclpy.create_node("mns_recorder", context=context, parameter_overrides=overrides)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        writer.set_custom_data("mns_ros.recorded_by", "mns record")
        for key, value in (custom_data or {}).items():
            writer.set_custom_data(key, value)
        writer.open()
        recorder = Recorder(node, writer, topics, flush_interval, use_sim_time, log)
        if recorder.waiting_for():
            log(f"waiting for {', '.join(recorder.waiting_for())}")
        deadline = None if duration is None else started + duration
        while not stop.is_set() and recorder.error is None:
            if deadline is not None and time.monotonic() >= deadline:
                break
            try:
                executor.spin_once(timeout_sec=0.05)
            except ExternalShutdownException:
                break
            except Exception:
                # A callback that ran as the context was being shut down from outside
                # (discovery on a dead context raises RCLError): that is a stop too.
                if not context.ok():
                    break
                raise
            if (
                ready is not None
                and not ready.is_set()
                and recorder.wanted is not None
                and not recorder.unmatched()
            ):
                ready.set()
    finally:
        if recorder is not None:
            recorder.close()
        else:
            writer.close()
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    summary = RecordSummary(
        Path(path),
        storage,
        dict(writer.counts),
        dict(recorder.types),
        dict(recorder.skipped),
        time.monotonic() - started,
        dict(recorder.lost),
    )
    if recorder.error:
        raise RecordError(recorder.error)
    return summary


class BackgroundRecording:
    """:func:`record` in a thread of this process (its own ROS context), for a program that
    records while it works (``mns demo --record``): :meth:`start`, :meth:`wait_ready`
    before the first message that must be in the bag, :meth:`finish` at the end. The bag
    is finished on every way out - :meth:`finish`, Ctrl-C or SIGTERM (rclpy's handler shuts
    the recorder's context down, which ends the recording as if stopped); a SIGKILL leaves
    what was flushed (every ``flush_interval`` seconds), readable as an unfinished bag."""

    def __init__(
        self, path: str | Path, topics: Sequence[str], log: Callable[[str], None] = print, **options
    ):
        self.path = Path(path)
        self.topics = list(topics)
        self.log = log
        self.options = options
        self.stop = threading.Event()
        self.ready = threading.Event()
        self.summary: RecordSummary | None = None
        self.error: BaseException | None = None
        self._thread: threading.Thread | None = None

    def start(self) -> BackgroundRecording:
        self._thread = threading.Thread(target=self._run, name="mns-recorder", daemon=True)
        self._thread.start()
        return self

    def _run(self) -> None:
        try:
            self.summary = record(
                self.path,
                self.topics,
                stop=self.stop,
                log=self.log,
                ready=self.ready,
                **self.options,
            )
        except BaseException as exc:
            self.error = exc
        finally:
            self.ready.set()  # nobody waits for a recording that has ended

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def wait_ready(self, timeout: float) -> bool:
        """True once every topic is recorded from each of its publishers; False on
        timeout or when the recording ended (see :meth:`finish` for why)."""
        return self.ready.wait(timeout) and self.running

    def finish(self, timeout: float = 30.0) -> RecordSummary:
        """Stop, finish the bag and return what was recorded; re-raises the recording's
        error (RecordError, ValueError), RuntimeError if it does not end in ``timeout`` s."""
        self.stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
            if self._thread.is_alive():
                raise RuntimeError(
                    f"the recorder of '{self.path}' did not finish within {timeout:g} s"
                )
        if self.error is not None:
            raise self.error
        if self.summary is None:
            raise RuntimeError(f"the recording of '{self.path}' never started")
        return self.summary
