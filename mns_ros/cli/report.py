"""``mns report RUN_DIR``: the run's figures in the thesis's manner (PNG) and a Markdown
summary beside the thesis's numbers, into RUN_DIR/report/."""

from __future__ import annotations

import argparse

from ._errors import CliError

ORDER = 22


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "report",
        help="write a run's figures (PNG) and summary (Markdown)",
        description="Figures after thesis Figs. 5.12, 5.14, 5.18-5.21 and a summary of "
        "the run's numbers beside the thesis's, into RUN_DIR/report/.",
    )
    p.add_argument("run_dir", metavar="RUN_DIR")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..pipeline.report import write_report
    from ..pipeline.rundir import RunDir, RunDirError

    try:
        paths = write_report(RunDir(args.run_dir))
    except RunDirError as exc:
        raise CliError(str(exc)) from None
    for p in paths:
        print(p)
    return 0
