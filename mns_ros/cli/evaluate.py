"""``mns evaluate RUN_DIR [--json]``: every measure of a trained run, recomputed from its
files (mns_ros.pipeline.evaluate); --json prints the machine-readable form."""

from __future__ import annotations

import argparse
import json

from ._errors import CliError

ORDER = 21


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "evaluate",
        help="measure a trained run (maps, codes, BAL, mirror, STSa)",
        description="Recompute a run's measures on its train and held-out instances "
        "from the model files, with the BAL statistics over all trained nets.",
    )
    p.add_argument("run_dir", metavar="RUN_DIR")
    p.add_argument(
        "--json", action="store_true", help='print JSON (the shape: docs/MIND.md, "The measures")'
    )
    p.set_defaults(func=run)


def _line(name: str, d: dict, keys) -> str:
    return f"  {name:<10}" + "  ".join(f"{k} {d[k]:.3f}" for k in keys if d.get(k) is not None)


def text(m: dict) -> str:
    out = [
        f"run: profile {m['run'].get('profile')}, seed {m['run'].get('seed')}, "
        f"{m['run'].get('train')} train / {m['run'].get('heldout')} held-out instances "
        f"({m['run'].get('dataset_source')})",
        "msom (train):",
    ]
    for area in ("F5", "STSp"):
        e = m["msom"][area]
        out.append(
            _line(area, e, ("wd", "entropy", "qe", "te"))
            + f"  ({e.get('rows', '?')}x{e.get('cols', '?')}, k {e.get('k', '?')}, code "
            f"{e.get('response', '?')})"
        )
    c = m["codes"]
    out.append(
        f"codes: unique motor {c['unique_motor_fraction']:.3f} of {c['motor_codes']}, "
        f"unique visual {c['unique_visual_fraction']:.3f} of {c['visual_codes']} (train)"
    )
    b = m["bal"]
    ti = b.get("train_instances", {})
    out.append(
        f"bal ({b.get('nets')} nets, train; mean; pairs from {ti.get('phase1')}/{ti.get('phase2')} "
        "instances, "
        f"pruning {b.get('prune')}):"
    )
    for ph in ("phase1", "phase2"):
        for d in "FB":
            e = b[ph][d]
            out.append(
                f"  {ph} {d}  mse {e['mse']['mean']:.3f}  pat_succ {e['pat_succ']['mean']:.3f} "
                f"± {e['pat_succ']['std']:.3f}  bit_succ {e['bit_succ']['mean']:.3f}"
            )
    for split in ("train", "heldout"):
        mm = m["mirror"].get(split)
        if mm:
            out.append(
                f"mirror ({split}, live net): "
                + "  ".join(
                    f"{p}: rec {mm[p]['recognition']:.3f} pat {mm[p]['pat_succ']:.3f}"
                    for p in ("0", "90", "180", "270")
                )
            )
    for split in ("train", "heldout"):
        s = m["stsa"].get(split)
        if s:
            out.append(
                f"stsa ({split}): grasp {s['grasp_accuracy']:.3f}, perspective "
                f"{s['perspective_accuracy']:.3f} "
                "(chance 0.25), overlap same grasp/other view "
                f"{s['overlap']['same_grasp_other_perspective']:.3f} "
                f"vs other grasp {s['overlap']['other_grasp']:.3f}"
            )
    return "\n".join(out)


def run(args: argparse.Namespace) -> int:
    from ..pipeline.evaluate import evaluate_run
    from ..pipeline.rundir import RunDir, RunDirError

    try:
        m = evaluate_run(RunDir(args.run_dir))
    except RunDirError as exc:
        raise CliError(str(exc)) from None
    print(json.dumps(m, indent=1) if args.json else text(m))
    return 0
