"""The thesis's BAL experiments (section 5.2) as functions: data sets, runs over batches of
nets, results beside the thesis's numbers, learning-rate sweeps, pictures.

Tasks (``TASKS``):
- ``encoder``: the 4-2-4 encoder (5.2.1), x = y = the four one-hot patterns;
- ``sparse``: 100 random pairs of 144-bit vectors with 12 ones, 144-120-144 (5.2.2);
- ``complex``: the 1:4 association of 16-bit (4x4, k = 3) codes (5.2.3): every target y
  has four patterns x that all share one active unit; F (x -> y) is unambiguous, B
  (y -> x) cannot know which of the four to give. The thesis does not say how many
  targets; ``complex_targets`` sets it, default 3 (12 pairs) everywhere (data set, runs,
  CLI), because the thesis reports F "optimal" and 3 targets reproduce that while 4
  (16 pairs) do not: F then reaches only 0.38-0.75 (measured, docs/NEURAL_CORE.md, "The
  thesis's BAL experiments", Complex). A reason to expect the line there: BAL's hidden
  layer is not error-driven, so F's output layer must separate whatever hidden codes the
  F/B pull settles on, and P points in general position in n_H = 14 dimensions can be
  split in every way by a linear unit when P <= n_H + 1 = 15 (12 pairs: yes; 16: no).
  That bound is sufficient, not necessary: 16 pairs can still succeed when their hidden
  codes happen to be separable, which is why the 4-target runs land between 0.38 and 0.75
  rather than at 0.

A run trains ``nets`` independent networks (all at once) and reports, over the nets,
mean and standard deviation of each final measure per direction, the share of nets with
patSucc = 1 in both directions (``success_rate``; GeneRec: F only) and, for nets that got
there, the median first epoch of success (``epochs_median``). In the encoder task a net
stops at success (the thesis's stopping criterion); the others train all epochs.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from typing import Any

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from ..models.bal import BAL
from ..models.generec import GeneRec
from ..models.kwta import kwta
from .thesis import ALGOS, DEFAULTS, DIRECTIONS, KEYS, SWEEP_LRS, TASKS, THESIS


# ---------------------------------------------------------------------- data sets
def _unique_codes(rng: np.random.Generator, n: int, dim: int, k: int) -> np.ndarray:
    """n distinct binary vectors of dim bits with k ones, uniformly at random."""
    codes: list[np.ndarray] = []
    seen: set[bytes] = set()
    while len(codes) < n:
        c = kwta(rng.random(dim), k)
        key = c.tobytes()
        if key not in seen:
            seen.add(key)
            codes.append(c)
    return np.array(codes, dtype=np.float64)


def encoder_patterns() -> tuple[np.ndarray, np.ndarray]:
    x = np.eye(4)
    return x, x.copy()


def sparse_patterns(
    rng: np.random.Generator, n_pairs: int = 100, dim: int = 144, k: int = 12
) -> tuple[np.ndarray, np.ndarray]:
    """Two sets of ``n_pairs`` distinct random k-of-dim codes, paired one to one."""
    return _unique_codes(rng, n_pairs, dim, k), _unique_codes(rng, n_pairs, dim, k)


def complex_patterns(
    rng: np.random.Generator, n_targets: int = 3, per_target: int = 4, side: int = 4, k: int = 3
) -> tuple[np.ndarray, np.ndarray]:
    """``n_targets`` distinct k-of-side^2 targets y, each paired with ``per_target``
    distinct patterns x that share one active unit (chosen at random per target) and
    draw their other k-1 units at random; all x distinct. Returns X, Y row-aligned."""
    dim = side * side
    ys = _unique_codes(rng, n_targets, dim, k)
    xs, targets, seen = [], [], set()
    for t in range(n_targets):
        shared = int(rng.integers(dim))
        group = 0
        while group < per_target:
            x = np.zeros(dim)
            x[shared] = 1.0
            others = rng.choice(np.delete(np.arange(dim), shared), k - 1, replace=False)
            x[others] = 1.0
            key = x.tobytes()
            if key in seen:
                continue
            seen.add(key)
            xs.append(x)
            targets.append(ys[t])
            group += 1
    return np.array(xs), np.array(targets)


def task_patterns(task: str, seed: int, complex_targets: int = 3) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng([seed, 1])  # data drawn apart from the weights
    if task == "encoder":
        return encoder_patterns()
    if task == "sparse":
        return sparse_patterns(rng)
    if task == "complex":
        return complex_patterns(rng, n_targets=complex_targets)
    raise ValueError(f"task: expected one of {', '.join(TASKS)}, got {task!r}")


# ---------------------------------------------------------------------- analysis
def encoder_separable_share(bal: BAL) -> float | None:
    """For a fresh 4-2-4 BAL on the encoder: the share of nets that can ever succeed.

    With one-hot x = y = e_i, eq. 3.22-3.23 change the hidden net inputs eta^F_i and
    eta^B_i by opposite amounts, so c_i = eta^F_i + eta^B_i is conserved and the hidden
    codes converge to h_i = s(c_i / 2), fixed by the initial weights. The output layer can
    then get every pattern right only if each h_i can be cut off from the other three by
    a line, i.e. the four points are in convex position. None if not a 4-2-4 net."""
    if (bal.n_x, bal.n_h, bal.n_y) != (4, 2, 4):
        return None
    c = bal.W_IH[:, :4, :] + bal.W_IH[:, 4:, :] + bal.W_OH[:, :4, :] + bal.W_OH[:, 4:, :]
    h = 1.0 / (1.0 + np.exp(-c / 2.0))  # (nets, 4 patterns, 2)
    inside = np.zeros(len(h), dtype=bool)
    for i in range(4):
        a, b, d = (h[:, j] for j in range(4) if j != i)
        p = h[:, i]

        def cross(u, v, w):
            return (u[:, 0] - w[:, 0]) * (v[:, 1] - w[:, 1]) - (v[:, 0] - w[:, 0]) * (
                u[:, 1] - w[:, 1]
            )

        s1, s2, s3 = cross(p, a, b), cross(p, b, d), cross(p, d, a)
        inside |= ((s1 >= 0) & (s2 >= 0) & (s3 >= 0)) | ((s1 <= 0) & (s2 <= 0) & (s3 <= 0))
    return float((~inside).mean())


def critical_lr(X: np.ndarray, Y: np.ndarray) -> float:
    """The learning rate above which BAL's pull of h^F and h^B together overshoots and
    grows: lambda_c = 2 / (s' (|x|^2 + |y|^2 + 2)) with s' = 1/4, averaged over the pairs
    (docs/NEURAL_CORE.md): 2.0 for the encoder, 1.0 for the complex task, 0.31 sparse."""
    n = float(np.mean((X**2).sum(1)) + np.mean((Y**2).sum(1)) + 2.0)
    return 8.0 / n


def _summary(values: np.ndarray) -> dict[str, float]:
    return {"mean": float(np.mean(values)), "std": float(np.std(values))}


def _filled(hist: np.ndarray) -> np.ndarray:
    """(E, nets) with NaN rows of a stopped net replaced by its last measured value."""
    out = hist.copy()
    for e in range(1, len(out)):
        gap = np.isnan(out[e])
        out[e, gap] = out[e - 1, gap]
    return out


# ---------------------------------------------------------------------- runs
@dataclass
class Run:
    """A finished experiment: the result (JSON-ready) and the per-epoch mean curves."""

    result: dict[str, Any]
    curves: dict[str, np.ndarray] = field(default_factory=dict)


def run_experiment(
    task: str,
    algo: str = "bal",
    nets: int | None = None,
    lr: float | None = None,
    epochs: int | None = None,
    hidden: int | None = None,
    seed: int = 0,
    lr_hidden: float | None = None,
    complex_targets: int = 3,
    measure_every: int | None = None,
    threads: int | None = None,
    progress: bool = True,
    init: str = "fan_in",
) -> Run:
    """Train ``nets`` nets on ``task`` and summarise them (see the module docstring).
    ``init``: BAL's reading of the initial weights' spread (models.bal.INITS; the 5.2
    experiments' default is the standard-deviation reading, the pipeline's the variance
    one)."""
    if task not in TASKS:
        raise ValueError(f"task: expected one of {', '.join(TASKS)}, got {task!r}")
    if algo not in ALGOS:
        raise ValueError(f"algo: expected one of {', '.join(ALGOS)}, got {algo!r}")
    if algo == "generec" and lr_hidden is not None:
        raise ValueError("lr_hidden: the two-learning-rate variant exists for BAL only")
    if algo == "generec" and init != "fan_in":
        raise ValueError("init: the initial-weight readings are BAL's")
    d = DEFAULTS[task]
    nets = d["nets"] if nets is None else nets
    lr = d["lr"] if lr is None else lr
    epochs = d["epochs"] if epochs is None else epochs
    hidden = d["hidden"] if hidden is None else hidden
    X, Y = task_patterns(task, seed, complex_targets)
    stop = task == "encoder"
    every = measure_every if measure_every is not None else (1 if stop else max(1, epochs // 250))
    if algo == "bal":
        model = BAL(
            X.shape[1],
            hidden,
            Y.shape[1],
            n_nets=nets,
            lam=lr,
            seed=seed,
            lam_hidden=lr_hidden,
            init=init,
        )
        ceiling = encoder_separable_share(model) if task == "encoder" else None
    else:
        model = GeneRec(X.shape[1], hidden, Y.shape[1], n_nets=nets, lam=lr, seed=seed)
        ceiling = None
    t0 = time.perf_counter()
    hist = model.train(
        X, Y, epochs, progress=progress, stop_at_success=stop, measure=every, threads=threads
    )
    seconds = time.perf_counter() - t0
    final = model.evaluate(X, Y, threads=threads)
    conv = hist["converged_epoch"]
    if algo == "bal":
        ok = (final["pat_succ_F"] == 1.0) & (final["pat_succ_B"] == 1.0)
    else:
        ok = final["pat_succ_F"] == 1.0
    reached = conv[(conv > 0) & ok]
    result: dict[str, Any] = {
        "task": task,
        "algo": algo,
        "nets": nets,
        "lr": lr,
        "lr_hidden": lr_hidden,
        "init": init if algo == "bal" else None,
        "epochs": epochs,
        "hidden": hidden,
        "seed": seed,
        "pairs": int(X.shape[0]),
        "shape": f"{X.shape[1]}-{hidden}-{Y.shape[1]}",
        "success_rate": float(ok.mean()),
        "epochs_median": float(np.median(reached)) if reached.size else None,
    }
    for key in KEYS:
        for dname in DIRECTIONS:
            name = f"{key}_{dname}"
            result[name] = _summary(final[name]) if name in final else None
    if ceiling is not None:
        result["separable_share"] = ceiling
    if algo == "bal":
        result["lambda_critical"] = round(critical_lr(X, Y), 4)
    result["thesis"] = THESIS.get((task, algo), {})
    result["seconds"] = round(seconds, 2)
    measured = ~np.all(np.isnan(hist["mse_F"]), axis=1)
    curves = {"epoch": hist["epoch"][measured]}
    for name in final:
        curves[name] = np.nanmean(_filled(hist[name])[measured], axis=1)
    return Run(result, curves)


def lr_sweep(
    task: str,
    lrs=None,
    algos=("bal",),
    nets: int | None = None,
    epochs: int | None = None,
    hidden: int | None = None,
    seed: int = 0,
    complex_targets: int = 3,
    threads: int | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Performance as a function of the learning rate (thesis Figs. 5.3, 5.5, 5.8):
    ``{task, lrs, algos, runs: {algo: [result per lr]}}``."""
    if task not in TASKS:
        raise ValueError(f"task: expected one of {', '.join(TASKS)}, got {task!r}")
    lrs = tuple(SWEEP_LRS[task] if lrs is None else lrs)
    if not lrs:
        raise ValueError("lrs: no learning rates")
    runs: dict[str, list] = {}
    for algo in algos:
        runs[algo] = []
        for lr in lrs:
            run = run_experiment(
                task,
                algo,
                nets=nets,
                lr=float(lr),
                epochs=epochs,
                hidden=hidden,
                seed=seed,
                complex_targets=complex_targets,
                threads=threads,
                progress=progress,
            )
            runs[algo].append(run.result)
    return {"task": task, "lrs": [float(v) for v in lrs], "algos": list(algos), "runs": runs}


# ---------------------------------------------------------------------- pictures
def _pyplot():

    matplotlib.use("Agg")

    return plt


def plot_curves(run: Run, path: str | os.PathLike) -> None:
    """Mean performance of the nets over training (as thesis Figs. 5.4, 5.6, 5.9)."""
    plt = _pyplot()
    r = run.result
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for ax, key, label in zip(axes, KEYS, ("MSE per unit", "pattern success", "bit success")):
        for dname, style in (("F", "-"), ("B", "--")):
            name = f"{key}_{dname}"
            if name in run.curves:
                ax.plot(run.curves["epoch"], run.curves[name], style, label=dname)
        ax.set_xlabel("epoch")
        ax.set_title(label)
        ax.grid(alpha=0.3)
        ax.legend()
    fig.suptitle(
        f"{r['algo'].upper()} {r['task']} {r['shape']}, lambda {r['lr']:g}, {r['nets']} nets "
        f"(mean over nets)"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_sweep(sweep: dict[str, Any], path: str | os.PathLike) -> None:
    """Success measures against lambda (as thesis Figs. 5.3, 5.5 left, 5.8 left)."""
    plt = _pyplot()
    lrs = sweep["lrs"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    for algo, results in sweep["runs"].items():
        tag = algo.upper()
        if sweep["task"] == "encoder":
            axes[0].plot(lrs, [r["success_rate"] for r in results], "o-", label=tag)
            if algo == "bal" and all("separable_share" in r for r in results):
                axes[0].plot(
                    lrs,
                    [r["separable_share"] for r in results],
                    ":",
                    color="grey",
                    label="BAL ceiling (separable hidden codes)",
                )
            axes[1].plot(
                lrs,
                [np.nan if r["epochs_median"] is None else r["epochs_median"] for r in results],
                "o-",
                label=tag,
            )
        else:
            for dname, style in (("F", "o-"), ("B", "s--")):
                for ax, key in zip(axes, ("pat_succ", "bit_succ")):
                    vals = [r[f"{key}_{dname}"] for r in results]
                    if all(v is not None for v in vals):
                        ax.errorbar(
                            lrs,
                            [v["mean"] for v in vals],
                            yerr=[v["std"] for v in vals],
                            fmt=style,
                            capsize=3,
                            label=f"{tag} {dname}",
                        )
    bal_runs = sweep["runs"].get("bal", [])
    if bal_runs and "lambda_critical" in bal_runs[0]:
        for ax in axes:
            ax.axvline(
                bal_runs[0]["lambda_critical"],
                color="grey",
                ls="--",
                lw=1,
                label="lambda_c (BAL pull unstable)",
            )
    ref = THESIS.get((sweep["task"], "bal"), {})
    lr0 = DEFAULTS[sweep["task"]]["lr"]
    marks = (
        [(0, ref.get("success_rate"), "thesis BAL")]
        if sweep["task"] == "encoder"
        else [
            (0, ref.get("pat_succ_F"), "thesis F"),
            (0, ref.get("pat_succ_B"), "thesis B"),
            (1, ref.get("bit_succ_B"), "thesis B"),
        ]
    )
    for i, (ax_i, value, label) in enumerate(marks):
        if value is not None:
            axes[ax_i].plot([lr0], [value], "*", ms=13, color=f"C{3 + i}", label=label)
    if sweep["task"] == "encoder":
        axes[0].set_ylabel("share of nets converged")
        axes[1].set_ylabel("median epochs to success")
    else:
        axes[0].set_ylabel("pattern success")
        axes[1].set_ylabel("bit success")
    for ax in axes:
        ax.set_xlabel("learning rate lambda")
        ax.grid(alpha=0.3)
        ax.legend()
    first = next(iter(sweep["runs"].values()))[0]
    fig.suptitle(
        f"{sweep['task']} {first['shape']}: {first['nets']} nets, {first['epochs']} epochs, seed "
        f"{first['seed']}"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_json(obj: Any, path: str | os.PathLike) -> None:
    tmp = f"{os.fspath(path)}.tmp"
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=1, sort_keys=False)
        f.write("\n")
    os.replace(tmp, path)
