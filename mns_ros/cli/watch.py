"""``mns watch [AREA ...]``: the maps' sparse codes as live terminal grids.

Each area's latest SparseCode is drawn as its rows x cols map ('#' active, '.' not), side by
side, with the sequence, step and whether the code is final. On a terminal the view is
redrawn in place; otherwise (a pipe, a test) each update is printed once."""

from __future__ import annotations

import argparse
import sys
import time

from ._errors import CliError

ORDER = 45

AREAS = {
    "f5": ("/f5/code", "F5 (motor)"),
    "stsp": ("/stsp/code", "STSp (visual)"),
    "mirror": ("/f5/mirror", "F5 mirror (seen)"),
    "expected": ("/stsp/expected", "STSp expected"),
    "stsa": ("/stsa/code", "STSa"),
}
DEFAULT = ("f5", "stsp", "mirror", "stsa")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "watch",
        help="live terminal view of the maps' codes",
        description="Draw the latest sparse code of each map as a grid.",
    )
    p.add_argument(
        "areas",
        nargs="*",
        metavar="AREA",
        help=f"any of {', '.join(AREAS)} (default: {' '.join(DEFAULT)})",
    )
    p.add_argument("--count", type=int, metavar="N", help="exit after N updates")
    p.add_argument(
        "--timeout", type=float, metavar="S", help="exit 1 if no code arrives within S seconds"
    )
    p.add_argument("--final-only", action="store_true", help="show only final (sequence) codes")
    p.set_defaults(func=run)


def render_grid(active, rows: int, cols: int) -> list[str]:
    on = set(int(i) for i in active)
    return ["".join("#" if r * cols + c in on else "." for c in range(cols)) for r in range(rows)]


def render(latest: dict, areas: list[str]) -> str:
    """All areas side by side; an area with no code yet shows a placeholder."""
    blocks = []
    for area in areas:
        title = AREAS[area][1]
        msg = latest.get(area)
        if msg is None:
            blocks.append([title, "(waiting)"])
            continue
        head = f"seq {msg.sequence_id} step {msg.step}{' final' if msg.final else ''}"
        blocks.append([title, head] + render_grid(msg.active, msg.rows, msg.cols))
    width = [max(len(line) for line in b) for b in blocks]
    height = max(len(b) for b in blocks)
    lines = []
    for i in range(height):
        lines.append(
            "   ".join(
                (b[i] if i < len(b) else "").ljust(w) for b, w in zip(blocks, width)
            ).rstrip()
        )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    areas = args.areas or list(DEFAULT)
    unknown = [a for a in areas if a not in AREAS]
    if unknown:
        raise CliError(f"unknown area {', '.join(unknown)}; choose from {', '.join(AREAS)}")
    import rclpy
    from mns_msgs.msg import SparseCode

    from ..ros.cli_node import cli_node
    from ..ros.qos import STREAM

    tty = sys.stdout.isatty()
    latest: dict = {}
    updates = 0
    started = time.monotonic()

    def on_code(area: str, msg) -> None:
        nonlocal updates
        if args.final_only and not msg.final:
            return
        latest[area] = msg
        updates += 1
        text = render(latest, areas)
        if tty:
            sys.stdout.write("\x1b[H\x1b[2J" + text + "\n")
        else:
            sys.stdout.write(text + "\n\n")
        sys.stdout.flush()

    try:
        with cli_node("watch") as node:
            for area in areas:
                node.create_subscription(
                    SparseCode, AREAS[area][0], lambda m, a=area: on_code(a, m), STREAM
                )
            if tty:
                sys.stdout.write("\x1b[H\x1b[2J" + render(latest, areas) + "\n")
            while args.count is None or updates < args.count:
                if (
                    args.timeout is not None
                    and updates == 0
                    and time.monotonic() - started > args.timeout
                ):
                    raise CliError(
                        f"no code on {', '.join(AREAS[a][0] for a in areas)} within "
                        f"{args.timeout:g} s",
                        code=1,
                    )
                rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    return 0
