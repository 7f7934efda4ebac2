"""``mns bag info | grasps | recover``: inspect bags (topics, types, counts, duration, and
the grasps from their GraspEvent messages) and finish bags a killed recorder left."""

from __future__ import annotations

import argparse
import json
import time

from ._errors import CliError
from ._progress import bars

ORDER = 61


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "bag",
        help="inspect bags and recover unfinished ones",
        description="Inspect rosbag2 bags (as ros2 bag info, plus the grasps they "
        "contain) and finish bags whose recorder was killed.",
    )
    verbs = p.add_subparsers(dest="bag_verb", metavar="VERB", parser_class=type(p))
    verbs.required = True

    q = verbs.add_parser("info", help="topics, types, counts, duration and grasps of a bag")
    q.add_argument("bag", metavar="BAG", help="bag directory (or one .mcap/.db3 file)")
    q.add_argument("--json", action="store_true", help="print one JSON document")
    q.add_argument(
        "--events",
        default=None,
        metavar="TOPIC",
        help="topic of the mns_msgs/msg/GraspEvent messages (default /mns/grasp_event)",
    )
    q.set_defaults(func=cmd_info)

    q = verbs.add_parser(
        "grasps",
        help="each grasp with the messages recorded during it",
        description="List the grasps of a bag (START..END of each sequence_id) "
        "with the number of messages of each topic that belong to "
        "it. Exit 2 if the bag has no grasp events.",
    )
    q.add_argument("bag", metavar="BAG")
    q.add_argument(
        "--topics",
        nargs="+",
        metavar="TOPIC",
        help="topics to attribute (default: every topic of the bag)",
    )
    q.add_argument(
        "--events",
        default=None,
        metavar="TOPIC",
        help="topic of the grasp events (default /mns/grasp_event)",
    )
    q.add_argument("--json", action="store_true", help="print one JSON document")
    q.set_defaults(func=cmd_grasps)

    q = verbs.add_parser(
        "recover",
        help="write a finished copy of an unfinished or damaged bag",
        description="Read every complete message of a bag from its storage files "
        "(ignoring metadata.yaml) and write them into a new finished "
        "bag. The original is left as it is.",
    )
    q.add_argument("bag", metavar="BAG")
    q.add_argument(
        "-o", "--output", metavar="OUT", help="new bag directory (default BAG_recovered)"
    )
    q.add_argument(
        "-s",
        "--storage",
        choices=("mcap", "sqlite3"),
        default=None,
        help="storage of the new bag (default: as the original)",
    )
    q.set_defaults(func=cmd_recover)


def _open(path: str):
    from ..bags.reader import BagError, open_bag

    try:
        return open_bag(path)
    except BagError as exc:
        raise CliError(str(exc)) from None


def _size(n: int) -> str:
    """A size as ros2 bag info prints it: bytes without decimals, else one (KiB .. TiB)."""
    units, size, i = ("B", "KiB", "MiB", "GiB", "TiB"), float(n), 0
    while size >= 1024 and i < 4:
        size, i = size / 1024, i + 1
    return f"{size:.{0 if i == 0 else 1}f} {units[i]}"


def _seconds(ns: int) -> str:
    return f"{ns // 1_000_000_000}.{ns % 1_000_000_000:09d}"


def _when(ns: int) -> str:
    """A time as ros2 bag info prints it: local date and time to the nanosecond, and the
    seconds since the epoch."""
    t = time.localtime(ns // 1_000_000_000)
    return time.strftime("%b %e %Y %H:%M:%S", t) + f".{ns % 1_000_000_000:09d} ({_seconds(ns)})"


def _is_service_event(name: str, type_name: str) -> bool:
    return name.endswith("/_service_event") and type_name.endswith("_Event")


def ros2_bag_info(bag) -> str:
    """The text ``ros2 bag info BAG`` prints (rosbag2's layout: fields padded to 19
    columns, topics sorted by name, service event topics as services)."""
    pad = " " * 19
    topics = sorted(bag.topics.values(), key=lambda t: t.name)
    services = [t for t in topics if _is_service_event(t.name, t.type)]
    plain = [t for t in topics if t not in services]
    start = bag.start_ns or 0
    lines = ["", "Files:             " + ("\n" + pad).join(f.name for f in bag.files)]
    lines += [
        f"Bag size:          {_size(bag.size_bytes)}",
        f"Storage id:        {bag.storage}",
        f"ROS Distro:        {bag.ros_distro or 'unknown'}",
        f"Duration:          {_seconds(bag.duration_ns)}s",
        f"Start:             {_when(start)}",
        f"End:               {_when(start + bag.duration_ns)}",
        f"Messages:          {bag.message_count - sum(t.count for t in services)}",
    ]
    rows = [
        f"Topic: {t.name} | Type: {t.type} | Count: {t.count} | "
        f"Serialization Format: {t.serialization_format}"
        for t in plain
    ]
    lines.append("Topic information: " + ("\n" + pad).join(rows))
    lines.append(f"Service:           {len(services)}")
    rows = [
        f"Service: {t.name.removesuffix('/_service_event')} | "
        f"Type: {t.type.removesuffix('_Event')} | Event Count: {t.count} | "
        f"Serialization Format: {t.serialization_format}"
        for t in services
    ]
    lines.append("Service information: " + ("\n" + pad + "  ").join(rows))
    return "\n".join(lines)


def cmd_info(args: argparse.Namespace) -> int:
    from ..bags.grasps import GRASP_EVENT_TOPIC, grasps
    from ..bags.qos import describe, qos_to_dict
    from ..bags.reader import BagError

    bag = _open(args.bag)
    events = args.events or GRASP_EVENT_TOPIC
    try:
        found = grasps(bag, events, require=args.events is not None)
    except BagError as exc:
        raise CliError(str(exc)) from None
    if args.json:
        doc = {
            "path": str(bag.path),
            "storage": bag.storage,
            "finished": bag.finished,
            "note": bag.note,
            "files": [f.name for f in bag.files],
            "size_bytes": bag.size_bytes,
            "ros_distro": bag.ros_distro,
            "message_count": bag.message_count,
            "start_ns": bag.start_ns,
            "end_ns": bag.end_ns,
            "duration_s": bag.duration_ns / 1e9,
            "topics": [
                {
                    "name": t.name,
                    "type": t.type,
                    "count": t.count,
                    "serialization_format": t.serialization_format,
                    "type_hash": t.digest,
                    "offered_qos": [qos_to_dict(q) for q in t.offered_qos],
                }
                for t in bag.topics.values()
            ],
            "grasp_event_topic": events,
            "grasps": [g.to_dict() for g in found],
        }
        print(json.dumps(doc, indent=2))
        return 0
    label = lambda name: f"{name + ':':<19}"
    print(ros2_bag_info(bag))
    # beyond ros2 bag info: whether the bag was finished, the QoS offered, its grasps
    print(label("Status") + ("finished" if bag.finished else bag.note))
    for i, t in enumerate(sorted(bag.topics.values(), key=lambda t: t.name)):
        print(
            (label("Offered QoS") if i == 0 else " " * 19) + f"{t.name}: {describe(t.offered_qos)}"
        )
    complete = sum(g.complete for g in found)
    note = "" if events in bag.topics else f" (no topic {events})"
    print(label("Grasps") + f"{len(found)} ({complete} complete){note}")
    if found:
        w = max(5, *(len(str(g.sequence_id)) for g in found))  # ids may be large (random start)
        print(
            f"  {'seq':>{w}}  {'grasp':<10} {'actor':<6} {'view':>4}  {'start_s':>8}  "
            f"{'length_s':>8}  "
            f"{'steps':>5}  success"
        )
        for g in found:
            start = "-" if g.start_ns is None else f"{(g.start_ns - bag.start_ns) / 1e9:.3f}"
            length = "-" if not g.complete else f"{(g.end_ns - g.start_ns) / 1e9:.3f}"
            steps = "-" if g.steps is None else str(g.steps)
            ok = "-" if g.success is None else ("yes" if g.success else "no")
            tail = (
                ""
                if g.complete
                else ("  (no END)" if g.start_event is not None else "  (no START)")
            )
            print(
                f"  {g.sequence_id:>{w}}  {g.grasp:<10} {g.actor:<6} {g.perspective:>4}  "
                f"{start:>8}  "
                f"{length:>8}  {steps:>5}  {ok}{tail}"
            )
    return 0


def cmd_grasps(args: argparse.Namespace) -> int:
    from ..bags.grasps import GRASP_EVENT_TOPIC, grasp_sequences
    from ..bags.reader import BagError

    bag = _open(args.bag)
    events = args.events or GRASP_EVENT_TOPIC
    topics = args.topics or [t for t in bag.topics if t != events]
    try:
        seqs = grasp_sequences(bag, topics, event_topic=events, require=True)
    except BagError as exc:
        raise CliError(str(exc)) from None
    if args.json:
        print(
            json.dumps(
                {
                    "path": str(bag.path),
                    "topics": topics,
                    "grasps": [
                        {
                            **s.grasp.to_dict(),
                            "messages": {t: len(v) for t, v in s.messages.items()},
                        }
                        for s in seqs
                    ],
                },
                indent=2,
            )
        )
        return 0
    width = max([len(t) for t in topics] + [5])
    for s in seqs:
        g = s.grasp
        state = (
            "complete" if g.complete else ("no END" if g.start_event is not None else "no START")
        )
        print(
            f"grasp {g.sequence_id}: {g.grasp}, actor {g.actor}, {g.perspective} deg, "
            f"steps {g.steps if g.steps is not None else '-'}, "
            f"success {'-' if g.success is None else ('yes' if g.success else 'no')} ({state})"
        )
        for t in topics:
            print(f"  {t:<{width}}  {len(s.messages[t])} messages")
    return 0


def cmd_recover(args: argparse.Namespace) -> int:
    from ..bags.reader import BagError
    from ..bags.recover import recover_bag

    try:
        old, new = recover_bag(args.bag, args.output, args.storage, progress=bars())
    except (BagError, ValueError) as exc:
        raise CliError(str(exc)) from None
    print(f"read {args.bag}: {old.note}")
    print(
        f"wrote {new.path}: {new.message_count} messages on {len(new.topics)} topics, "
        f"{new.duration_ns / 1e9:.3f} s, finished ({new.storage})"
    )
    return 0
