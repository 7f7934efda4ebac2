"""``mns play``: publish a bag's messages with their recorded timing, as ``ros2 bag play``
does: scaled by --rate, optionally looped and with /clock carrying the bag's time."""

from __future__ import annotations

import argparse
import signal
import threading

from ..argtypes import positive_float
from ._errors import CliError

ORDER = 62
DEFAULT_CLOCK_HZ = 40.0  # ros2 bag play's default for --clock


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "play",
        help="publish a bag's messages with their recorded timing (like ros2 bag play)",
        description="Publish the messages of a rosbag2 bag as they were recorded (the "
        "same bytes, the recorded time offsets divided by --rate), each "
        "topic with a QoS adapted from the recorded publishers' offers.",
    )
    p.add_argument("bag", metavar="BAG", help="bag directory (or one .mcap/.db3 file)")
    p.add_argument(
        "-r",
        "--rate",
        type=positive_float,
        default=1.0,
        metavar="R",
        help="playback speed factor: 2 plays twice as fast (default 1)",
    )
    p.add_argument("--topics", nargs="+", metavar="TOPIC", help="play only these topics")
    p.add_argument(
        "-l", "--loop", action="store_true", help="play again from the start until stopped"
    )
    p.add_argument(
        "--clock",
        nargs="?",
        type=positive_float,
        const=DEFAULT_CLOCK_HZ,
        default=None,
        metavar="HZ",
        help=f"publish /clock with the bag's time at HZ (default "
        f"{DEFAULT_CLOCK_HZ:g}); a recorded /clock is then not replayed",
    )
    p.add_argument(
        "--wait-for-subscribers",
        action="store_true",
        help="start only when every played topic has a subscriber",
    )
    p.add_argument(
        "--wait-for-nodes",
        nargs="+",
        default=[],
        metavar="NODE",
        help="start only when each of these graph nodes subscribes to every played topic "
        "it reads (by the graph's declaration) and has matched the player",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..bags.player import play
    from ..bags.reader import BagError, open_bag
    from ..graph import node

    for name in args.wait_for_nodes:
        try:
            node(name)
        except ValueError as exc:
            raise CliError(f"--wait-for-nodes: {exc}") from None
    stop = threading.Event()
    previous = {
        sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)
    }
    log = lambda line: print(line, flush=True)
    try:
        bag = open_bag(args.bag)
        if not bag.finished:
            log(f"note: {bag.note}")
        topics = args.topics if args.topics else None
        shown = ", ".join(args.topics) if args.topics else f"{len(bag.topics)} topics"
        log(
            f"playing {bag.path}: {shown}, {bag.duration_ns / 1e9:.3f} s at rate {args.rate:g}"
            + (" in a loop" if args.loop else "")
            + (f", /clock at {args.clock:g} Hz" if args.clock else "")
        )
        stats = play(
            bag,
            topics,
            rate=args.rate,
            loop=args.loop,
            clock_hz=args.clock,
            wait_for_subscribers=args.wait_for_subscribers,
            wait_for_nodes=args.wait_for_nodes,
            should_stop=stop.is_set,
            log=log,
        )
    except BagError as exc:
        raise CliError(str(exc)) from None
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    log(
        f"published {stats.message_count} messages ({stats.loops} complete plays) in "
        f"{stats.seconds:.2f} s"
    )
    return 0
