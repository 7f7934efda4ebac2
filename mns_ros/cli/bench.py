"""``mns bench NAME``: speed benchmarks (modules of mns_ros.bench, see its docstring).

Prints a table of the figures and ratios; with --json the result is also the last line of
stdout, one JSON object. A benchmark module is imported only when it runs (its help comes
from its docstring, read without importing it), so ``mns --help`` stays fast."""

from __future__ import annotations

import argparse
import ast
import importlib
import json
import os
import pkgutil
import sys

from ._errors import CliError

ORDER = 60


def _bench_dir() -> str:
    return os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "bench")


def bench_names() -> dict[str, str]:
    """Benchmark name -> its docstring, read from the source."""
    out = {}
    for m in sorted(pkgutil.iter_modules([_bench_dir()]), key=lambda m: m.name):
        if m.name.startswith("_"):
            continue
        with open(os.path.join(_bench_dir(), f"{m.name}.py")) as f:
            out[m.name] = (ast.get_docstring(ast.parse(f.read())) or m.name).strip()
    return out


def register(sub: argparse._SubParsersAction) -> None:
    names = bench_names()
    listing = "\n".join(f"  {n:<8} {doc.splitlines()[0]}" for n, doc in names.items())
    p = sub.add_parser(
        "bench",
        help=f"speed benchmarks ({', '.join(names)})",
        description=f"{__doc__}\n\nbenchmarks:\n{listing}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("bench", metavar="NAME", choices=list(names), help="the benchmark to run")
    p.add_argument("options", nargs=argparse.REMAINDER, help="its options (mns bench NAME --help)")
    p.set_defaults(func=run)


def _parser(name: str, module) -> argparse.ArgumentParser:
    from . import _Parser

    doc = (module.__doc__ or name).strip()
    b = _Parser(
        prog=f"mns bench {name}",
        description=doc,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    if hasattr(module, "add_arguments"):
        module.add_arguments(b)
    b.add_argument("--json", action="store_true", help="print the result as one JSON line last")
    return b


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
    module = importlib.import_module(f"mns_ros.bench.{args.bench}")
    opts = _parser(args.bench, module).parse_args(args.options)
    try:
        result = module.run(opts)
    except ValueError as exc:  # a bad option or input: the benchmark did not start
        raise CliError(str(exc)) from None
    except RuntimeError as exc:  # the benchmark ran and failed
        raise CliError(str(exc), code=1) from None
    if not isinstance(result, dict):
        raise CliError(
            f"benchmark {args.bench} returned {type(result).__name__}, not a dict", code=1
        )
    rows = module.rows(result) if hasattr(module, "rows") else _flat(result)
    print(table([("figure", "value", "")] + rows))
    if opts.json:
        sys.stdout.write(json.dumps(result) + "\n")
    return 0
