"""``mns record``: record the graph's topics into a rosbag2 bag (MCAP by default), as
``ros2 bag record`` does. Ctrl-C or SIGTERM finishes the bag; SIGKILL loses at most the
last flush interval (docs/BAGS.md)."""

from __future__ import annotations

import argparse
import os
import signal
import threading
import time

from ..argtypes import positive_float
from ._errors import CliError

ORDER = 60


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "record",
        help="record topics into a rosbag2 bag (like ros2 bag record)",
        description="Record topics of the running graph into a rosbag2 directory "
        "(metadata.yaml version 8 plus MCAP or sqlite3) that ros2 bag "
        "info/play accept. Without --topics, every topic is recorded "
        "as it appears (except /rosout and /parameter_events). Ctrl-C "
        "or SIGTERM finishes the bag.",
    )
    p.add_argument(
        "-o",
        "--output",
        metavar="BAG",
        help="bag directory to create (default: rosbag2_YYYY_MM_DD-HH_MM_SS)",
    )
    p.add_argument(
        "--topics",
        nargs="+",
        metavar="TOPIC",
        help="record only these topics (each is subscribed when it appears)",
    )
    p.add_argument(
        "-s",
        "--storage",
        choices=("mcap", "sqlite3"),
        default="mcap",
        help="storage format (default mcap)",
    )
    p.add_argument(
        "--compression",
        choices=("none", "zstd"),
        default="none",
        help="zstd-compress MCAP chunks (default none)",
    )
    p.add_argument(
        "-d", "--duration", type=positive_float, metavar="S", help="stop after S seconds"
    )
    p.add_argument(
        "--flush-interval",
        type=positive_float,
        default=1.0,
        metavar="S",
        help="write what arrived to disk every S seconds: a killed recorder loses at "
        "most the last S seconds (default 1)",
    )
    p.add_argument(
        "--use-sim-time",
        action="store_true",
        help="stamp messages with the /clock time instead of the reception time",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..bags.recorder import RecordError, record

    output = args.output or time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S")
    if os.path.exists(output):
        raise CliError(
            f"'{output}' exists already; a bag is never written over (choose another -o)"
        )
    if args.compression != "none" and args.storage != "mcap":
        raise CliError(
            "--compression zstd needs --storage mcap (sqlite3 bags are not compressed here)"
        )
    stop = threading.Event()
    previous = {
        sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)
    }
    what = ", ".join(args.topics) if args.topics else "every topic as it appears"
    print(
        f"recording to {output} ({args.storage}, flushed every {args.flush_interval:g} s): "
        f"{what}; Ctrl-C to stop",
        flush=True,
    )
    log = lambda line: print(line, flush=True)
    try:
        summary = record(
            output,
            args.topics,
            storage=args.storage,
            compression=args.compression,
            duration=args.duration,
            flush_interval=args.flush_interval,
            use_sim_time=args.use_sim_time,
            stop=stop,
            log=log,
        )
    except RecordError as exc:
        raise CliError(f"{exc} (the bag {output} was finished with what was recorded)") from None
    except ValueError as exc:
        raise CliError(str(exc)) from None
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    print(
        f"wrote {summary.message_count} messages on {len(summary.counts)} topics to {output} "
        f"in {summary.seconds:.1f} s{summary.lost_line()}",
        flush=True,
    )
    return 0
