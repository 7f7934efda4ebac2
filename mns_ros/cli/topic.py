"""``mns topic list | info | echo | hz | pub``: ros2cli's topic verbs, for machines without
ros2cli. Types are resolved from the graph; mns_msgs and standard types both work."""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections import deque

from ..argtypes import positive_float, positive_int
from ._errors import CliError

ORDER = 80

DEFAULT_TYPE_TIMEOUT_S = 5.0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "topic",
        help="inspect and publish topics (like ros2 topic)",
        description="Inspect and publish ROS 2 topics, as ros2cli's 'ros2 topic'.",
    )
    verbs = p.add_subparsers(dest="topic_verb", metavar="VERB", parser_class=type(p))
    verbs.required = True

    q = verbs.add_parser("list", help="list the topics in the graph")
    q.add_argument("-t", "--show-types", action="store_true", help="print each topic's type")
    q.add_argument(
        "-c", "--count-topics", action="store_true", help="print only the number of topics"
    )
    q.add_argument(
        "--spin-time",
        type=float,
        default=1.0,
        metavar="S",
        help="seconds to let discovery find the graph (default 1.0)",
    )
    q.set_defaults(func=cmd_list)

    q = verbs.add_parser("info", help="type and endpoints of a topic")
    q.add_argument("topic")
    q.add_argument("-v", "--verbose", action="store_true", help="list the nodes and their QoS")
    q.add_argument("--timeout", type=float, default=DEFAULT_TYPE_TIMEOUT_S, metavar="S")
    q.set_defaults(func=cmd_info)

    q = verbs.add_parser("echo", help="print the messages of a topic as YAML")
    q.add_argument("topic")
    q.add_argument("type", nargs="?", help="message type (pkg/msg/Name); default: from the graph")
    q.add_argument("--once", action="store_true", help="print one message and exit")
    q.add_argument("--count", type=positive_int, metavar="N", help="print N messages and exit")
    q.add_argument(
        "--timeout",
        type=positive_float,
        metavar="S",
        help="give up (exit 1) if the topic or the messages do not come within S "
        f"seconds; without it, the type must be found within {DEFAULT_TYPE_TIMEOUT_S:g} s "
        "and messages are awaited forever",
    )
    q.add_argument("--no-arr", action="store_true", help="print sequences as their length only")
    q.add_argument("--no-str", action="store_true", help="print strings as their length only")
    q.add_argument("--flow-style", action="store_true", help="print sequences in YAML's flow style")
    q.add_argument(
        "--field", metavar="A.B", help="print only this field of each message (e.g. header.stamp)"
    )
    q.add_argument(
        "-l",
        "--truncate-length",
        type=positive_int,
        default=128,
        metavar="N",
        help="cut sequences and strings after N items (default 128)",
    )
    q.add_argument(
        "-f", "--full-length", action="store_true", help="never cut sequences or strings"
    )
    q.set_defaults(func=cmd_echo)

    q = verbs.add_parser("hz", help="print the average publishing rate of a topic")
    q.add_argument("topic")
    q.add_argument(
        "--window",
        "-w",
        type=positive_int,
        default=10000,
        metavar="N",
        help="number of intervals in the moving window (default 10000)",
    )
    q.add_argument("--duration", type=positive_float, metavar="S", help="stop after S seconds")
    q.add_argument(
        "--timeout",
        type=positive_float,
        default=DEFAULT_TYPE_TIMEOUT_S,
        metavar="S",
        help=f"seconds to wait for the topic to appear (default {DEFAULT_TYPE_TIMEOUT_S:g})",
    )
    q.set_defaults(func=cmd_hz)

    q = verbs.add_parser("pub", help="publish a message given as YAML")
    q.add_argument("topic")
    q.add_argument("type", help="message type, pkg/msg/Name")
    q.add_argument("values", nargs="?", default="{}", help='field values as YAML, e.g. "{data: 1}"')
    q.add_argument("-r", "--rate", type=positive_float, default=1.0, metavar="HZ", help="default 1")
    q.add_argument("-t", "--times", type=positive_int, metavar="N", help="publish N times and exit")
    q.add_argument("-1", "--once", action="store_true", help="publish once and exit")
    q.add_argument(
        "-w",
        "--wait-matching-subscriptions",
        type=int,
        default=None,
        metavar="N",
        help="wait for N subscribers before publishing (default 1 with --once/--times, else 0)",
    )
    q.add_argument(
        "--best-effort", action="store_true", help="publish best effort (default reliable)"
    )
    q.set_defaults(func=cmd_pub)


def _absolute(topic: str) -> str:
    return topic if topic.startswith("/") else "/" + topic


def _resolve_type(node, topic: str, timeout: float | None, given: str | None = None) -> type:
    from ..ros.introspect import UnknownTypeError, import_type
    from ..ros.waits import poll_until, topic_types

    if given:
        try:
            return import_type(given)
        except UnknownTypeError as exc:
            raise CliError(str(exc)) from None
    found: list[str] = []

    def known() -> bool:
        found[:] = topic_types(node, topic)
        return bool(found)

    wait = DEFAULT_TYPE_TIMEOUT_S if timeout is None else timeout
    if not poll_until(known, wait):
        raise CliError(
            f"topic '{topic}' did not appear in the graph within {wait:g} s "
            f"(no publisher or subscriber on ROS_DOMAIN_ID "
            f"{_domain()}); 'mns topic list' shows what is there",
            code=1,
        )
    if len(found) > 1:
        raise CliError(f"topic '{topic}' has several types ({', '.join(found)}); name one")
    try:
        return import_type(found[0])
    except UnknownTypeError as exc:
        raise CliError(f"topic '{topic}': {exc}", code=1) from None


def _domain() -> str:
    import os

    return os.environ.get("ROS_DOMAIN_ID", "0")


def cmd_list(args: argparse.Namespace) -> int:
    from ..ros.cli_node import cli_node
    from ..ros.waits import poll_until

    with cli_node("topic_list") as node:
        # The graph only grows while discovery runs; take what is there after spin-time.
        poll_until(lambda: False, args.spin_time)
        topics = sorted(node.get_topic_names_and_types())
    if args.count_topics:
        print(len(topics))
        return 0
    for name, types in topics:
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    from ..ros.cli_node import cli_node
    from ..ros.waits import poll_until, topic_types

    topic = _absolute(args.topic)
    with cli_node("topic_info") as node:
        if not poll_until(lambda: bool(topic_types(node, topic)), args.timeout):
            raise CliError(f"unknown topic '{topic}' (not seen within {args.timeout:g} s)", code=1)
        types = topic_types(node, topic)
        pubs = node.get_publishers_info_by_topic(topic)
        subs = node.get_subscriptions_info_by_topic(topic)
    print(f"Type: {', '.join(types)}")
    for label, infos in (("Publisher", pubs), ("Subscription", subs)):
        print(f"{label} count: {len(infos)}")
        if args.verbose:
            for i in infos:
                ns = i.node_namespace.rstrip("/")
                q = i.qos_profile
                print(
                    f"  {ns}/{i.node_name}: reliability {q.reliability.name}, "
                    f"durability {q.durability.name}, history {q.history.name} depth {q.depth}"
                )
    return 0


def cmd_echo(args: argparse.Namespace) -> int:
    import rclpy

    from ..ros.cli_node import cli_node
    from ..ros.introspect import echo_text, select_field
    from ..ros.waits import subscription_qos

    topic = _absolute(args.topic)
    wanted = 1 if args.once else args.count
    truncate = None if args.full_length else args.truncate_length
    started = time.monotonic()
    printed = 0
    try:
        with cli_node("topic_echo") as node:
            msg_type = _resolve_type(node, topic, args.timeout, args.type)
            try:
                select_field(msg_type(), args.field)
            except ValueError as exc:
                raise CliError(f"--field: {exc}") from None
            options = dict(
                truncate_length=truncate,
                no_arr=args.no_arr,
                no_str=args.no_str,
                flow_style=args.flow_style,
            )

            def on_message(msg) -> None:
                nonlocal printed
                if wanted is not None and printed >= wanted:
                    return
                sys.stdout.write(echo_text(msg, args.field, **options))
                sys.stdout.flush()
                printed += 1

            node.create_subscription(msg_type, topic, on_message, subscription_qos(node, topic))
            while wanted is None or printed < wanted:
                left = None if args.timeout is None else args.timeout - (time.monotonic() - started)
                if left is not None and left <= 0:
                    raise CliError(
                        f"{printed} of {wanted or 'the awaited'} messages on '{topic}' "
                        f"arrived within {args.timeout:g} s",
                        code=1,
                    )
                rclpy.spin_once(node, timeout_sec=0.1 if left is None else min(0.1, left))
    except KeyboardInterrupt:
        pass
    return 0


class RateWindow:
    """Receipt intervals of the last ``window`` messages, as ``ros2 topic hz`` reports them."""

    def __init__(self, window: int):
        self.intervals: deque[float] = deque(maxlen=window)
        self.last: float | None = None
        self.new = 0

    def tick(self, now: float) -> None:
        if self.last is not None:
            self.intervals.append(now - self.last)
        self.last = now
        self.new += 1

    def report(self) -> str | None:
        if not self.intervals:
            return None
        n = len(self.intervals)
        mean = sum(self.intervals) / n
        std = math.sqrt(sum((d - mean) ** 2 for d in self.intervals) / n)
        return (
            f"average rate: {1.0 / mean:.3f}\n"
            f"\tmin: {min(self.intervals):.3f}s max: {max(self.intervals):.3f}s "
            f"std dev: {std:.5f}s window: {n + 1}"
        )


def cmd_hz(args: argparse.Namespace) -> int:
    import rclpy

    from ..ros.cli_node import cli_node
    from ..ros.waits import subscription_qos

    topic = _absolute(args.topic)
    rates = RateWindow(args.window)
    try:
        with cli_node("topic_hz") as node:
            msg_type = _resolve_type(node, topic, args.timeout)
            # raw: count messages without paying for deserialisation
            node.create_subscription(
                msg_type,
                topic,
                lambda _b: rates.tick(time.monotonic()),
                subscription_qos(node, topic),
                raw=True,
            )
            started = next_report = time.monotonic()
            while args.duration is None or time.monotonic() - started < args.duration:
                rclpy.spin_once(node, timeout_sec=0.05)
                now = time.monotonic()
                if now - next_report >= 1.0:
                    next_report = now
                    if rates.new == 0:
                        print("no new messages", flush=True)
                    else:
                        print(rates.report() or "waiting for a second message", flush=True)
                    rates.new = 0
    except KeyboardInterrupt:
        pass
    return 0


def cmd_pub(args: argparse.Namespace) -> int:
    import rclpy
    import yaml
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from ..ros.cli_node import cli_node
    from ..ros.introspect import UnknownTypeError, import_type, set_fields
    from ..ros.waits import poll_until

    topic = _absolute(args.topic)
    try:
        msg_type = import_type(args.type)
    except UnknownTypeError as exc:
        raise CliError(str(exc)) from None
    try:
        values = yaml.safe_load(args.values)
    except yaml.YAMLError as exc:
        raise CliError(f"values are not valid YAML: {str(exc).splitlines()[0]}") from None
    msg = msg_type()
    try:
        set_fields(msg, values if values is not None else {})
    except (TypeError, ValueError, AttributeError) as exc:
        raise CliError(f"values do not fit {args.type}: {exc}") from None
    times = 1 if args.once else args.times
    wait_subs = args.wait_matching_subscriptions
    if wait_subs is None:
        wait_subs = 1 if times else 0
    qos = QoSProfile(depth=10)
    qos.reliability = (
        ReliabilityPolicy.BEST_EFFORT if args.best_effort else ReliabilityPolicy.RELIABLE
    )
    sent = 0
    try:
        with cli_node("topic_pub") as node:
            pub = node.create_publisher(msg_type, topic, qos)
            if wait_subs > 0:
                print(f"waiting for {wait_subs} matching subscription(s) on {topic}", flush=True)
                poll_until(lambda: pub.get_subscription_count() >= wait_subs, None, node)
            period = 1.0 / args.rate
            next_at = time.monotonic()
            while times is None or sent < times:
                pub.publish(msg)
                sent += 1
                print(f"publishing #{sent}", flush=True)
                next_at += period
                if times is not None and sent >= times:
                    break
                while time.monotonic() < next_at:
                    rclpy.spin_once(node, timeout_sec=max(0.0, next_at - time.monotonic()))
            # Let reliable delivery finish before the node goes away.
            pub.wait_for_all_acked(rclpy.duration.Duration(seconds=2.0))
    except KeyboardInterrupt:
        pass
    return 0
