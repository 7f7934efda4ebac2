"""``mns experiment``: the thesis's BAL experiments (section 5.2) on batches of nets.

    mns experiment bal-encoder [--nets 100] [--lr 0.9] [--epochs 5000] [--algo bal|generec]
    mns experiment bal-sparse  [--nets 50]  [--lr 0.2] [--epochs 2500]
    mns experiment bal-complex [--nets 50]  [--lr 1.0] [--epochs 2500]
    mns experiment lr-sweep --task encoder|sparse|complex --out DIR [--lrs 0.1,0.2,...]

Each prints a table beside the thesis's numbers; with --json the result is also the last
line of stdout, one JSON object. --out DIR writes the result as JSON and a PNG.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from ..argtypes import positive_float, positive_int
from ._errors import CliError

# models.bal.INITS, spelled out: importing the model here would load numba for every command
BAL_INITS = ("fan_in", "input", "fan_in_var", "input_var")

ORDER = 40
TASK_OF = {"bal-encoder": "encoder", "bal-sparse": "sparse", "bal-complex": "complex"}


def _float_list(text: str) -> list[float]:
    try:
        values = [positive_float(part) for part in text.split(",") if part.strip()]
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated positive numbers ({exc})"
        ) from None
    if not values:
        raise argparse.ArgumentTypeError("expected at least one learning rate")
    return values


def _common(p: argparse.ArgumentParser, task: str | None) -> None:
    from ..pipeline.thesis import DEFAULTS

    d = DEFAULTS.get(task, {}) if task else {}

    def dflt(key):
        return f" (default {d[key]})" if key in d else " (default: the task's thesis value)"

    p.add_argument("--nets", type=positive_int, help="number of independent nets" + dflt("nets"))
    p.add_argument("--epochs", type=positive_int, help="training epochs" + dflt("epochs"))
    p.add_argument("--hidden", type=positive_int, help="hidden units n_H" + dflt("hidden"))
    p.add_argument(
        "--seed", type=int, default=0, help="seed of the data and the weights (default 0)"
    )
    p.add_argument("--threads", type=positive_int, help="compute threads (default: all cores)")
    p.add_argument(
        "--complex-targets",
        type=positive_int,
        default=3,
        metavar="N",
        help="complex task: number of targets, each with 4 patterns (default 3)",
    )
    p.add_argument("--json", action="store_true", help="print the result as one JSON line last")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "experiment",
        help="the thesis's BAL experiments (encoder, sparse, complex, lr sweeps)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    tasks = p.add_subparsers(dest="experiment", metavar="EXPERIMENT", parser_class=type(p))
    tasks.required = True
    for name, task, text in (
        ("bal-encoder", "encoder", "the 4-2-4 encoder (thesis 5.2.1)"),
        ("bal-sparse", "sparse", "100 sparse 144-bit pairs, 144-120-144 (5.2.2)"),
        ("bal-complex", "complex", "the 1:4 association of 4x4 k=3 codes (5.2.3)"),
    ):
        t = tasks.add_parser(name, help=text, description=f"BAL experiment: {text}.")
        _common(t, task)
        from ..pipeline.thesis import DEFAULTS

        t.add_argument(
            "--lr",
            type=positive_float,
            help=f"learning rate lambda (default {DEFAULTS[task]['lr']})",
        )
        t.add_argument(
            "--lr-hidden",
            type=positive_float,
            metavar="LR",
            help="BAL2 variant: own learning rate for the weights into the hidden layer",
        )
        t.add_argument(
            "--algo", choices=("bal", "generec"), default="bal", help="algorithm (default bal)"
        )
        t.add_argument(
            "--init",
            choices=BAL_INITS,
            default="fan_in",
            help="BAL's initial weights: sigma = (n + 1)^(-1/2) read as the standard deviation "
            "(fan_in, default; input: n = n_x throughout) or (n + 1)^(-1/4) as the variance "
            "reading gives it (fan_in_var, input_var: what mns train uses)",
        )
        t.add_argument("--out", metavar="DIR", help="write result.json and curves.png here")
        t.set_defaults(func=run_one)
    s = tasks.add_parser(
        "lr-sweep",
        help="performance as a function of lambda (Figs. 5.3, 5.5, 5.8)",
        description="Run a task at several learning rates; write sweep.json and "
        "sweep.png to --out.",
    )
    s.add_argument("--task", choices=("encoder", "sparse", "complex"), required=True)
    s.add_argument(
        "--out", metavar="DIR", required=True, help="directory for sweep-TASK.json and .png"
    )
    s.add_argument(
        "--lrs",
        type=_float_list,
        metavar="L1,L2,...",
        help="learning rates (default: a grid around the thesis's range)",
    )
    s.add_argument(
        "--algo",
        default="bal",
        metavar="bal[,generec]",
        help="algorithms to compare, comma-separated (default bal)",
    )
    _common(s, None)
    s.set_defaults(func=run_sweep)


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, dict):
        return f"{v['mean']:.3f} +- {v['std']:.3f}"
    if isinstance(v, float):
        return f"{v:.0f}" if v.is_integer() and abs(v) > 1 else f"{v:.3f}"
    return str(v)


def _table(result: dict) -> str:
    thesis = result.get("thesis", {})
    rows = [("measure", "this run", "thesis")]
    for key in (
        "success_rate",
        "separable_share",
        "lambda_critical",
        "epochs_median",
        "mse_F",
        "mse_B",
        "pat_succ_F",
        "pat_succ_B",
        "bit_succ_F",
        "bit_succ_B",
    ):
        if key in result and not (result[key] is None and key.endswith("_B")):
            rows.append((key, _fmt(result[key]), _fmt(thesis.get(key))))
    if "epochs_mean" in thesis:
        rows.append(("epochs_mean", "-", _fmt(thesis["epochs_mean"])))
    w = [max(len(r[i]) for r in rows) for i in range(3)]
    lines = [
        f"{result['algo'].upper()} {result['task']} {result['shape']}: {result['pairs']} pairs, "
        f"{result['nets']} nets, lambda {result['lr']:g}"
        + (f", lambda_hidden {result['lr_hidden']:g}" if result.get("lr_hidden") else "")
        + f", {result['epochs']} epochs, seed {result['seed']} ({result['seconds']:.1f} s)"
    ]
    for i, r in enumerate(rows):
        lines.append("  ".join(c.ljust(w[j]) for j, c in enumerate(r)))
        if i == 0:
            lines.append("  ".join("-" * w[j] for j in range(3)))
    return "\n".join(lines)


def _out_dir(path: str) -> str:
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise CliError(f"--out {path}: cannot create the directory ({exc.strerror})") from None
    if not os.access(path, os.W_OK):
        raise CliError(f"--out {path}: directory is not writable")
    return path


def run_one(args: argparse.Namespace) -> int:
    if args.algo == "generec" and args.lr_hidden is not None:
        raise CliError("--lr-hidden: the two-learning-rate variant exists for BAL only")
    if args.algo == "generec" and args.init != "fan_in":
        raise CliError("--init: the initial-weight readings are BAL's")
    task = TASK_OF[args.experiment]
    out = _out_dir(args.out) if args.out else None
    from ..pipeline.experiments import plot_curves, run_experiment, write_json

    run = run_experiment(
        task,
        args.algo,
        nets=args.nets,
        lr=args.lr,
        epochs=args.epochs,
        hidden=args.hidden,
        seed=args.seed,
        lr_hidden=args.lr_hidden,
        complex_targets=args.complex_targets,
        threads=args.threads,
        progress=not args.no_progress,
        init=args.init,
    )
    print(_table(run.result))
    if out:
        write_json(run.result, os.path.join(out, f"{task}-{args.algo}.json"))
        plot_curves(run, os.path.join(out, f"{task}-{args.algo}.png"))
        print(f"wrote {os.path.join(out, f'{task}-{args.algo}.json')} and .png")
    if args.json:
        sys.stdout.write(json.dumps(run.result) + "\n")
    return 0


def run_sweep(args: argparse.Namespace) -> int:
    from ..pipeline.experiments import lr_sweep, plot_sweep, write_json
    from ..pipeline.thesis import ALGOS

    algos = tuple(a.strip() for a in args.algo.split(",") if a.strip())
    bad = [a for a in algos if a not in ALGOS]
    if bad or not algos:
        raise CliError(f"--algo: expected bal and/or generec, got {args.algo!r}")
    out = _out_dir(args.out)
    sweep = lr_sweep(
        args.task,
        args.lrs,
        algos,
        nets=args.nets,
        epochs=args.epochs,
        hidden=args.hidden,
        seed=args.seed,
        complex_targets=args.complex_targets,
        threads=args.threads,
        progress=not args.no_progress,
    )
    json_path = os.path.join(out, f"sweep-{args.task}.json")
    png_path = os.path.join(out, f"sweep-{args.task}.png")
    write_json(sweep, json_path)
    plot_sweep(sweep, png_path)
    head = ["lambda"] + [
        f"{a}: {'success' if args.task == 'encoder' else 'patSucc F / B'}" for a in algos
    ]
    rows = [head]
    for i, lr in enumerate(sweep["lrs"]):
        row = [f"{lr:g}"]
        for a in algos:
            r = sweep["runs"][a][i]
            if args.task == "encoder":
                row.append(f"{r['success_rate']:.2f}")
            else:
                b = r["pat_succ_B"]
                row.append(
                    f"{r['pat_succ_F']['mean']:.3f} / " + ("-" if b is None else f"{b['mean']:.3f}")
                )
        rows.append(row)
    w = [max(len(r[j]) for r in rows) for j in range(len(head))]
    print(f"lr sweep, task {args.task}")
    for r in rows:
        print("  ".join(c.ljust(w[j]) for j, c in enumerate(r)))
    print(f"wrote {json_path} and {png_path}")
    if args.json:
        sys.stdout.write(json.dumps(sweep) + "\n")
    return 0
