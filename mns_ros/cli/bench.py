"""``mns bench NAME``: speed benchmarks (modules of mns_ros.bench, see its docstring).

Prints a table of the figures and ratios; with --json the result is also the last line of
stdout, one JSON object."""

from __future__ import annotations

import argparse
import importlib
import json
import pkgutil
import sys

from ._errors import CliError

ORDER = 60


def bench_modules() -> dict:
    from .. import bench

    names = sorted(
        m.name for m in pkgutil.iter_modules(bench.__path__) if not m.name.startswith("_")
    )
    return {name: importlib.import_module(f"{bench.__name__}.{name}") for name in names}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "bench",
        help="speed benchmarks (core, ...)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    names = p.add_subparsers(dest="bench", metavar="NAME", parser_class=type(p))
    names.required = True
    for name, module in bench_modules().items():
        doc = (module.__doc__ or name).strip()
        b = names.add_parser(
            name,
            help=doc.splitlines()[0],
            description=doc,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        if hasattr(module, "add_arguments"):
            module.add_arguments(b)
        b.add_argument("--json", action="store_true", help="print the result as one JSON line last")
        b.set_defaults(func=run, bench_module=module)


def _flat(result: dict, prefix: str = "") -> list[tuple[str, str, str]]:
    rows = []
    for key, value in result.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            rows += _flat(value, name + ".")
        else:
            rows.append((name, _fmt(value), ""))
    return rows


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:,.0f}" if abs(value) >= 1000 else f"{value:.3g}"
    return str(value)


def table(rows: list[tuple[str, str, str]]) -> str:
    w = [max(len(r[i]) for r in rows) for i in range(2)]
    return "\n".join(f"{a.ljust(w[0])}  {b.rjust(w[1])}  {c}".rstrip() for a, b, c in rows)


def run(args: argparse.Namespace) -> int:
    module = args.bench_module
    result = module.run(args)
    if not isinstance(result, dict):
        raise CliError(
            f"benchmark {args.bench} returned {type(result).__name__}, not a dict", code=1
        )
    rows = module.rows(result) if hasattr(module, "rows") else _flat(result)
    print(table([("figure", "value", "")] + rows))
    if args.json:
        sys.stdout.write(json.dumps(result) + "\n")
    return 0
