"""``python -m mns_ros.nodes NAME [--ros-args ...]``: run the node NAME of the graph
declaration (its module's entry point), with no console script on PATH needed."""

from __future__ import annotations

import importlib
import sys

from ..graph import EXTRA_EXECUTABLES, GRAPH
from ..params_file import ParamsFileError, check_params_argv
from ..ros.procs import exit_with_parent


def main(argv: list[str]) -> int:
    entries = {s.executable: f"{s.import_path}:{s.entry}" for s in GRAPH}
    entries["msom"] = EXTRA_EXECUTABLES["msom"]
    if not argv or argv[0] not in entries:
        print(
            f"usage: python -m mns_ros.nodes {{{','.join(entries)}}} [--ros-args ...]",
            file=sys.stderr,
        )
        return 2
    exit_with_parent()  # before the slow imports of the node's module
    try:  # and the parameters file too (run() checks it again for console scripts)
        check_params_argv(argv)
    except ParamsFileError as exc:
        name = next((a.split(":=", 1)[1] for a in argv if a.startswith("__node:=")), argv[0])
        print(f"[{name}] cannot start: {exc}", file=sys.stderr, flush=True)
        return 2
    module, func = entries[argv[0]].split(":")
    sys.argv = [argv[0], *argv[1:]]
    return getattr(importlib.import_module(module), func)()


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
