"""The ``mns`` command: one entry point, one module per verb.

Every module of this package whose name does not start with '_' is a verb: it defines
``register(subparsers)`` (and optionally ``ORDER``, its place in ``mns --help``) and imports
anything heavy (rclpy, mujoco, numba) inside its handlers, so ``mns --help`` stays fast.
Handlers return an exit status or raise :class:`CliError`, which is printed as one line."""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys

from .. import __version__
from ..ros.dds import apply_loopback
from ._errors import CliError

__all__ = ["CliError", "build_parser", "main"]


def verb_modules() -> list:
    """The verb modules, in the order `mns --help` lists them."""
    names = [m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_")]
    modules = [importlib.import_module(f"{__name__}.{name}") for name in names]
    return sorted(modules, key=lambda m: (getattr(m, "ORDER", 100), m.__name__))


class _Parser(argparse.ArgumentParser):
    """argparse prints usage plus the error; we print one line and point at --help."""

    def error(self, message: str) -> None:
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="mns",
        description="mns_ros: the robotic mirror-neuron-system model (Rebrova 2013) on ROS 2.",
    )
    parser.add_argument("--version", action="version", version=f"mns {__version__}")
    sub = parser.add_subparsers(dest="verb", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for module in verb_modules():
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    prog = f"mns {args.verb}"
    apply_loopback()  # LOCALHOST: every DDS socket of ours on loopback
    try:
        status = args.func(args)
    except CliError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return exc.code
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # `mns topic echo ... | head`: the reader left; not an error of ours.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except Exception as exc:
        if os.environ.get("MNS_DEBUG"):
            raise
        print(
            f"{prog}: internal error: {type(exc).__name__}: {exc} "
            f"(set MNS_DEBUG=1 for the traceback)",
            file=sys.stderr,
        )
        return 1
    return int(status or 0)


if __name__ == "__main__":
    sys.exit(main())
