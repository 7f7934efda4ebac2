"""Speed of the neural core: MSOM training steps/s beside a plain numpy step, BAL
presentations/s and GFLOP/s beside numpy's own matrix-vector and matrix-matrix speed
measured in the same run, and the thesis's robotic BAL schedule (50 nets, 1,200 epochs on
29 pairs, then 3,600 on 116 pairs, 144-240-256).

Floors (issue 3): MSOM >= 40,000 steps/s on 16x16 with 40-dim input; online BAL >= half
the numpy matrix-vector GFLOP/s; the robotic schedule in under 20 minutes on both cores.
The schedule is extrapolated from timed epochs of each phase, with the six measures
taken after every 10th epoch (training curves at that resolution; --measure-every sets
it, and the figure with measures after every epoch is reported beside), or run in full
with --full-schedule.
"""

from __future__ import annotations

import argparse
import os
import time

import numba
import numpy as np

from ..argtypes import positive_float, positive_int
from ..models.bal import BAL
from ..models.kwta import kwta
from ..models.msom import MSOM, reference_train_step

MSOM_FLOOR = 40_000.0
SCHEDULE_FLOOR_S = 20 * 60.0
SHAPE = (144, 240, 256)  # F5 code - PF - STSp code
K = 16  # active units per code (Table 5.2)
PHASES = ((29, 1200), (116, 3600))


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--seconds",
        type=positive_float,
        default=1.5,
        metavar="S",
        help="time spent on each measurement (default 1.5)",
    )
    p.add_argument(
        "--nets", type=positive_int, default=50, help="BAL nets trained at once (default 50)"
    )
    p.add_argument(
        "--measure-every",
        type=positive_int,
        default=10,
        metavar="M",
        help="robotic schedule: measure the nets after every M-th epoch (default 10)",
    )
    p.add_argument(
        "--full-schedule",
        action="store_true",
        help="run the whole robotic BAL schedule instead of extrapolating it (minutes)",
    )


def _best(fn, seconds: float, min_calls: int = 3) -> float:
    """Seconds of the fastest of repeated calls of fn (for about ``seconds`` in all, at least
    ``min_calls``): on a shared machine the fastest call is the one least disturbed."""
    best = float("inf")
    calls = 0
    t_end = time.perf_counter() + seconds
    while calls < min_calls or time.perf_counter() < t_end:
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
        calls += 1
    return best


def _sequences(rng, n: int, length: int, dim: int):
    """Smooth random walks in [-1, 1], like joint-angle or retina trajectories."""

    steps = rng.normal(0, 0.15, (n, length, dim))
    return [np.clip(np.cumsum(s, axis=0) + rng.uniform(-0.5, 0.5, dim), -1, 1) for s in steps]


def msom_figures(seconds: float) -> dict:

    rng = np.random.default_rng(0)
    out = {}
    for rows, dim in ((16, 40), (12, 16)):
        seqs = _sequences(rng, 40, 20, dim)
        m = MSOM(rows, rows, dim, alpha=0.3, beta=0.7, gamma=0.1, seed=0)
        m.train(seqs[:1], 1, progress=False)  # load the compiled kernel
        dt = _best(lambda m=m, seqs=seqs: m.train(seqs, 1, progress=False), seconds)
        out[f"msom_{rows}x{rows}x{dim}_steps_per_s"] = 40 * 20 / dt
    # the plain numpy step, on the 16x16x40 map
    seqs = _sequences(rng, 4, 20, 40)
    w = rng.uniform(-0.1, 0.1, (256, 40))
    c = rng.uniform(-0.1, 0.1, (256, 40))

    def one_pass():
        for seq in seqs:
            prev = -1
            for x in seq:
                prev = reference_train_step(w, c, x, prev, 0.3, 0.7, 0.1, 2.0, 16)

    out["msom_reference_steps_per_s"] = 4 * 20 / _best(one_pass, seconds)
    # the online path a node calls per message
    m = MSOM(16, 16, 40, seed=0)
    x = seqs[0]
    m.step(x[0])
    n = 2000

    def steps():
        m.reset()
        for i in range(n):
            m.step(x[i % 20])

    out["msom_online_step_us"] = _best(steps, seconds / 3) / n * 1e6
    return out


def numpy_figures(seconds: float) -> dict:

    rng = np.random.default_rng(1)
    n_in, n_out = SHAPE[1] + 1, SHAPE[2]  # the largest BAL matrix, W_HO
    W = rng.random((n_in, n_out))
    v = rng.random(n_in)
    reps = 200
    matvec = 2.0 * n_in * n_out * reps / _best(lambda: [v @ W for _ in range(reps)], seconds) / 1e9
    A = rng.random((512, 512))
    gemm = 2.0 * 512**3 / _best(lambda: A @ A, seconds) / 1e9
    return {"numpy_matvec_gflops": matvec, "numpy_gemm_gflops": gemm}


def _codes(rng, n: int, dim: int):

    return kwta(rng.random((n, dim)), K).astype(float)


def bal_flops_per_presentation(nnz_x: float, nnz_y: float, dense: bool = False) -> float:
    """Multiply-adds x2 of one online step (4 propagations + 4 rank-1 updates): the weight
    rows of inactive (exactly 0) presynaptic units are skipped unless ``dense``."""
    n_x, n_h, n_y = SHAPE
    rows_x = n_x + 1 if dense else nnz_x + 1
    rows_y = n_y + 1 if dense else nnz_y + 1
    return 4.0 * (rows_x * n_h + (n_h + 1) * n_y + rows_y * n_h + (n_h + 1) * n_x)


def bal_epoch_times(
    nets: int, n_pairs: int, seconds: float, threads: int | None
) -> tuple[float, float]:
    """(seconds of one training epoch, seconds of one evaluation of all nets on all pairs),
    each the fastest of repeated calls, on random k-WTA pair codes."""

    rng = np.random.default_rng(2)
    X, Y = _codes(rng, n_pairs, SHAPE[0]), _codes(rng, n_pairs, SHAPE[2])
    b = BAL(*SHAPE, n_nets=nets, lam=0.2, seed=0)
    b.train(X[:2], Y[:2], 1, progress=False, measure=True, threads=threads)  # load kernels
    train = _best(lambda: b.train(X, Y, 1, progress=False, measure=False, threads=threads), seconds)
    evaluate = _best(lambda: b.evaluate(X, Y, threads=threads), seconds / 3)
    return train, evaluate


def bal_figures(nets: int, seconds: float, full_schedule: bool, every: int) -> dict:

    threads = numba.get_num_threads()
    t_1, _ = bal_epoch_times(nets, 116, seconds, 1)
    times = {n_pairs: bal_epoch_times(nets, n_pairs, seconds, None) for n_pairs, _ in PHASES}
    pres_1 = nets * 116 / t_1
    pres_all = nets * 116 / times[116][0]
    flops = bal_flops_per_presentation(K, K)
    out = {
        "bal_threads": threads,
        "bal_presentations_per_s": pres_all,
        "bal_presentations_per_s_1_thread": pres_1,
        "bal_gflops": pres_all * flops / 1e9,
        "bal_gflops_1_thread": pres_1 * flops / 1e9,
        "bal_dense_equivalent_gflops": pres_all
        * bal_flops_per_presentation(K, K, dense=True)
        / 1e9,
    }
    total = sum(n_pairs * epochs for n_pairs, epochs in PHASES) * nets
    if full_schedule:
        rng = np.random.default_rng(3)
        motor = _codes(rng, 29, SHAPE[0])
        visual = _codes(rng, 116, SHAPE[2])
        b = BAL(*SHAPE, n_nets=nets, lam=0.2, seed=0)
        t0 = time.perf_counter()
        b.train(motor, visual[:29], PHASES[0][1], progress=True, measure=every)
        b.train(np.repeat(motor, 4, axis=0), visual, PHASES[1][1], progress=True, measure=every)
        out["bal_robotic_schedule_s"] = time.perf_counter() - t0
        out["bal_robotic_schedule_how"] = f"run in full, measures every {every} epochs"
    else:
        # epochs x (a training epoch + an evaluation every m-th epoch), per phase
        for key, m in (
            ("bal_robotic_schedule_s", every),
            ("bal_robotic_schedule_measure_every_epoch_s", 1),
        ):
            out[key] = sum(
                epochs * (times[n_pairs][0] + times[n_pairs][1] / m) for n_pairs, epochs in PHASES
            )
        out["bal_robotic_schedule_how"] = (
            f"extrapolated from the fastest timed epoch and evaluation of "
            f"each phase, measures every {every} epochs"
        )
    out["bal_robotic_schedule_presentations"] = total
    return out


def run(args: argparse.Namespace) -> dict:
    seconds, nets = args.seconds, args.nets
    load = os.getloadavg()[0]
    result = {"cpus": os.cpu_count(), "load_average_1min_at_start": round(load, 2)}
    result.update(msom_figures(seconds))
    result.update(numpy_figures(seconds))
    result.update(bal_figures(nets, seconds, args.full_schedule, args.measure_every))
    result["msom_speedup_vs_reference"] = (
        result["msom_16x16x40_steps_per_s"] / result["msom_reference_steps_per_s"]
    )
    result["msom_floor_ratio"] = result["msom_16x16x40_steps_per_s"] / MSOM_FLOOR
    result["bal_vs_numpy_matvec"] = result["bal_gflops"] / result["numpy_matvec_gflops"]
    result["bal_schedule_vs_floor"] = result["bal_robotic_schedule_s"] / SCHEDULE_FLOOR_S
    return result


def rows(r: dict) -> list[tuple[str, str, str]]:
    def n(v):
        return f"{v:,.0f}"

    return [
        (
            "machine",
            f"{r['cpus']} cpus",
            f"load average {r['load_average_1min_at_start']} at start",
        ),
        (
            "MSOM 16x16x40 training",
            f"{n(r['msom_16x16x40_steps_per_s'])} steps/s",
            f"x{r['msom_speedup_vs_reference']:.1f} the numpy step; x{r['msom_floor_ratio']:.2f} "
            "the floor 40,000",
        ),
        ("MSOM 12x12x16 training", f"{n(r['msom_12x12x16_steps_per_s'])} steps/s", ""),
        (
            "MSOM numpy step 16x16x40",
            f"{n(r['msom_reference_steps_per_s'])} steps/s",
            "plain per-step numpy reference",
        ),
        (
            "MSOM online step 16x16x40",
            f"{r['msom_online_step_us']:.1f} us",
            "per message in a node",
        ),
        (
            "numpy matrix-vector",
            f"{r['numpy_matvec_gflops']:.1f} GFLOP/s",
            f"{SHAPE[1] + 1}x{SHAPE[2]} float64",
        ),
        ("numpy matrix-matrix", f"{r['numpy_gemm_gflops']:.1f} GFLOP/s", "512x512 float64"),
        (
            f"BAL {SHAPE[0]}-{SHAPE[1]}-{SHAPE[2]} online",
            f"{n(r['bal_presentations_per_s'])} pres/s",
            f"{r['bal_threads']} threads; 1 thread {n(r['bal_presentations_per_s_1_thread'])}",
        ),
        (
            "BAL achieved",
            f"{r['bal_gflops']:.1f} GFLOP/s",
            f"x{r['bal_vs_numpy_matvec']:.2f} numpy matrix-vector (floor x0.5); 1 thread "
            f"{r['bal_gflops_1_thread']:.1f}; dense-equivalent "
            f"{r['bal_dense_equivalent_gflops']:.1f}",
        ),
        (
            "BAL robotic schedule",
            f"{r['bal_robotic_schedule_s'] / 60:.1f} min",
            f"x{r['bal_schedule_vs_floor']:.2f} the 20 min floor; {r['bal_robotic_schedule_how']}",
        ),
    ] + (
        [
            (
                "  measuring every epoch",
                f"{r['bal_robotic_schedule_measure_every_epoch_s'] / 60:.1f} min",
                "",
            )
        ]
        if "bal_robotic_schedule_measure_every_epoch_s" in r
        else []
    )
