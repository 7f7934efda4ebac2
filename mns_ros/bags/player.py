"""Playing a bag back into the graph, as ``ros2 bag play`` does: every message published
as the CDR bytes that were recorded, at its recorded time offset divided by the rate; each
topic offered with a QoS adapted from the recorded offers (:func:`qos.playback_profile`);
optionally in a loop and with ``/clock`` carrying the bag's time.

The schedule is a pure function of the bag (:func:`schedule`); a message is never sent
before its scheduled moment, only after it when the machine is busy."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock

from ..graph import node as graph_node
from ..ros.diagnostics import match_values, status_array
from .qos import playback_profile
from .reader import Bag, BagError, message_classes

CLOCK_TOPIC = "/clock"
MATCH_GRACE_S = 5.0  # how long --wait-for-subscribers waits for a subscriber that cannot match
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
MAX_SLEEP_S = 0.05  # stop requests are noticed within this
STATUS_PERIOD_S = 0.2  # /diagnostics while --wait-for-subscribers holds playback


def due_s(timestamp_ns: int, start_ns: int, rate: float) -> float:
    """Seconds after the start of playback at which a message recorded at
    ``timestamp_ns`` is due (the bag starts at ``start_ns``)."""
    return max(0, timestamp_ns - start_ns) / 1e9 / rate


def schedule(timestamps: Iterable[int], start_ns: int, rate: float) -> list[float]:
    """:func:`due_s` of each timestamp."""
    if not rate > 0:
        raise ValueError(f"rate must be > 0, got {rate}")
    return [due_s(t, start_ns, rate) for t in timestamps]


@dataclass
class PlayStats:
    loops: int = 0
    published: dict[str, int] = field(default_factory=dict)
    clock_ticks: int = 0
    seconds: float = 0.0

    @property
    def message_count(self) -> int:
        return sum(self.published.values())


class Player:
    """Publishes a bag on ``node``. ``clock_hz``: publish /clock at this rate with the bag
    time (then a recorded /clock topic is not replayed)."""

    def __init__(
        self,
        node,
        bag: Bag,
        topics: Sequence[str] | None = None,
        rate: float = 1.0,
        loop: bool = False,
        clock_hz: float | None = None,
    ):
        if not rate > 0:
            raise ValueError(f"rate must be > 0, got {rate}")
        if clock_hz is not None and not clock_hz > 0:
            raise ValueError(f"clock rate must be > 0 Hz, got {clock_hz}")
        self.node, self.bag, self.rate, self.loop, self.clock_hz = node, bag, rate, loop, clock_hz
        self.expect: dict[str, set[str]] = {}
        selected = bag.select(topics)
        if clock_hz is not None and topics is None:
            selected = [t for t in selected if t != CLOCK_TOPIC]
        if not selected:
            raise BagError(f"bag '{bag.path}': no topics to play")
        if sum(bag.topics[t].count for t in selected) == 0:
            raise BagError(f"bag '{bag.path}' holds no messages on {', '.join(selected)}")
        self.topics = selected
        classes = message_classes(bag, selected)
        self.publishers = {
            t: node.create_publisher(classes[t], t, playback_profile(bag.topics[t].offered_qos))
            for t in selected
        }
        self.clock_publisher = None
        if clock_hz is not None:
            self._clock_class = Clock
            # reliable: matches reliable and best-effort /clock subscribers alike
            self.clock_publisher = node.create_publisher(
                Clock, CLOCK_TOPIC, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
            )

    def subscribers_missing(self) -> list[str]:
        """Played topics that no subscriber has matched yet, or that a node of
        :attr:`expect` (topic -> node names) does not subscribe to yet, as discovery shows."""
        out = [t for t, p in self.publishers.items() if p.get_subscription_count() == 0]
        for t, names in self.expect.items():
            if t in self.publishers and t not in out:
                seen = {i.node_name for i in self.node.get_subscriptions_info_by_topic(t)}
                if not names <= seen:
                    out.append(f"{t} (waiting for {', '.join(sorted(names - seen))})")
        return out

    def status(self, state: str):
        """A DiagnosticArray with this player's matches, keyed as the graph's nodes key
        theirs (``subscribers/<topic>``), so that a client can check that the player's
        publishers know every subscriber (ros/matching.py) before playback starts."""

        return status_array(self.node, {"state": state, **match_values(self.node)}, state)

    def subscribers_unmatched(self) -> list[str]:
        """Played topics with a subscriber that discovery shows but that has not matched
        us yet (it is being matched, or its QoS is incompatible with ours)."""
        return [
            t
            for t, p in self.publishers.items()
            if p.get_subscription_count() < self.node.count_subscribers(t)
        ]

    def _publish_clock(self, bag_ns: int) -> None:

        msg = self._clock_class(
            clock=Time(sec=bag_ns // 1_000_000_000, nanosec=bag_ns % 1_000_000_000)
        )
        self.clock_publisher.publish(msg)

    def _wait(
        self, due: float, started: float, should_stop: Callable[[], bool], stats: PlayStats
    ) -> bool:
        """Sleep until ``due`` s after ``started`` while ticking /clock; False if stopped."""
        period = None if self.clock_hz is None else 1.0 / self.clock_hz
        while True:
            if should_stop():
                return False
            now = time.monotonic() - started
            if period is not None and now >= self._next_tick:
                self._publish_clock(self.bag.start_ns + int(now * self.rate * 1e9))
                stats.clock_ticks += 1
                self._next_tick = (int(now / period) + 1) * period
            if now >= due:
                return True
            wake = due if period is None else min(due, self._next_tick)
            time.sleep(min(MAX_SLEEP_S, max(0.0, wake - now)))

    def play(self, should_stop: Callable[[], bool] = lambda: False) -> PlayStats:
        """Play once (or until stopped with ``loop``); returns what was published."""
        stats = PlayStats(published={t: 0 for t in self.topics})
        t0 = time.monotonic()
        while True:
            started = None
            self._next_tick = 0.0
            for msg in self.bag.raw(self.topics):
                if started is None:  # the clock starts once the bag is open and read
                    started = time.monotonic()
                due = due_s(msg.timestamp, self.bag.start_ns, self.rate)
                if not self._wait(due, started, should_stop, stats):
                    stats.seconds = time.monotonic() - t0
                    return stats
                self.publishers[msg.topic].publish(msg.data)
                stats.published[msg.topic] += 1
            stats.loops += 1
            if not self.loop or should_stop():
                break
        stats.seconds = time.monotonic() - t0
        return stats

    def wait_for_acks(self, timeout_s: float = 5.0) -> None:
        """Let reliable subscribers receive the last messages before the publishers go."""

        for p in self.publishers.values():
            p.wait_for_all_acked(Duration(seconds=timeout_s))


def play(
    bag: Bag,
    topics: Sequence[str] | None = None,
    rate: float = 1.0,
    loop: bool = False,
    clock_hz: float | None = None,
    wait_for_subscribers: bool = False,
    wait_for_nodes: Sequence[str] = (),
    should_stop: Callable[[], bool] = lambda: False,
    log: Callable[[str], None] = print,
) -> PlayStats:
    """Play ``bag`` from a node of its own (context of its own, no signal handlers: the
    caller decides when to stop). BagError for a bag or topic that cannot be played."""

    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = rclpy.create_node("mns_player", context=context)
        player = Player(node, bag, topics, rate, loop, clock_hz)
        player.expect = subscribers_of(player.topics, wait_for_nodes)
        if wait_for_subscribers or wait_for_nodes:
            _wait_for_subscribers(player, context, should_stop, log)
        stats = player.play(should_stop)
        player.wait_for_acks(0.5 if should_stop() else 5.0)
        return stats
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)


def subscribers_of(topics: Sequence[str], nodes: Sequence[str]) -> dict[str, set[str]]:
    """Which of the graph's ``nodes`` subscribe to each played topic, by the graph's
    declaration (under any namespace). ValueError for a node the graph does not have."""
    specs = [graph_node(n) for n in nodes]
    return {
        t: names
        for t in topics
        if (
            names := {
                s.name for s in specs if any(t == f"/{i}" or t.endswith(f"/{i}") for i in s.inputs)
            }
        )
    }


def _wait_for_subscribers(
    player: Player, context, should_stop: Callable[[], bool], log: Callable[[str], None]
) -> None:
    """Hold until every played topic has a subscriber and every subscriber discovery shows
    has matched (a topic often has several: the grasp events go to four nodes); one that
    has not matched within MATCH_GRACE_S once all topics have one (incompatible QoS) is
    named and not waited for. Meanwhile the player's matches go out on /diagnostics
    (:meth:`Player.status`), as its node's name."""

    executor = SingleThreadedExecutor(context=context)
    executor.add_node(player.node)
    diagnostics = player.node.create_publisher(DiagnosticArray, "/diagnostics", 10)
    next_status = 0.0

    def spin() -> None:
        nonlocal next_status
        if time.monotonic() >= next_status:
            diagnostics.publish(player.status("waiting for subscribers"))
            next_status = time.monotonic() + STATUS_PERIOD_S
        executor.spin_once(timeout_sec=MAX_SLEEP_S)

    try:
        if player.subscribers_missing():
            log(f"waiting for subscribers on {', '.join(player.subscribers_missing())}")
        while player.subscribers_missing() and not should_stop():
            spin()
        deadline = time.monotonic() + MATCH_GRACE_S
        while player.subscribers_unmatched() and not should_stop():
            if time.monotonic() >= deadline:
                log(
                    f"warning: subscribers on {', '.join(player.subscribers_unmatched())} have not "
                    "matched "
                    f"after {MATCH_GRACE_S:g} s (incompatible QoS?); playing without them"
                )
                break
            spin()
        diagnostics.publish(player.status("playing"))
    finally:
        executor.shutdown()
