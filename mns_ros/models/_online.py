"""The epoch loop shared by the batched associators (BAL, GeneRec): presentation orders,
chunked compiled calls, per-epoch measures, the stopping criterion, progress."""

from __future__ import annotations

from contextlib import contextmanager

import numba
import numpy as np
from tqdm import tqdm


def positive_int(name, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name}: expected a positive integer, got {value!r}")
    return int(value)


def positive_float(name, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a positive number, got {value!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name}: expected a positive number, got {value!r}")
    return v


def check_patterns(X, Y, n_x: int, n_y: int) -> tuple[np.ndarray, np.ndarray]:
    """(P, n_x) and (P, n_y) float64 arrays of equal P >= 1, finite, within [0, 1]."""
    out = []
    for name, a, n in (("X", X, n_x), ("Y", Y, n_y)):
        arr = np.ascontiguousarray(a, dtype=np.float64)
        if arr.ndim != 2 or arr.shape[1] != n or arr.shape[0] < 1:
            raise ValueError(f"{name}: expected shape (P >= 1, {n}), got {arr.shape}")
        if not np.isfinite(arr).all():
            raise ValueError(f"{name}: holds NaN or infinite values")
        if arr.min() < 0 or arr.max() > 1:
            raise ValueError(
                f"{name}: values must lie in [0, 1] (targets of sigmoid units), "
                f"got range [{arr.min():g}, {arr.max():g}]"
            )
        out.append(arr)
    if out[0].shape[0] != out[1].shape[0]:
        raise ValueError(
            f"X, Y: expected the same number of patterns, got {out[0].shape[0]} and "
            f"{out[1].shape[0]}"
        )
    return out[0], out[1]


@contextmanager
def numba_threads(threads: int | None):
    """Run the enclosed compiled calls on ``threads`` threads (None: all numba has)."""

    if threads is None:
        yield
        return
    threads = positive_int("threads", threads)
    old = numba.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        yield
    finally:
        numba.set_num_threads(old)


def train_loop(
    model,
    n_pat: int,
    epochs: int,
    names: tuple[str, ...],
    success: tuple[int, ...],
    kernel,
    flops_per_epoch: float,
    progress: bool,
    callback,
    stop_at_success: bool,
    measure,
    threads: int | None,
    shuffle: bool,
    desc: str,
) -> dict[str, np.ndarray]:
    """Run ``epochs`` epochs of ``kernel(order, active, measure_mask, stats, stop,
    converged, epoch0)`` over ``model.n_nets`` nets in chunks of about a second of work.

    ``measure``: False, True (after every epoch) or an int m (after every m-th epoch of
    the model's life and after the last epoch of the call).

    Every net gets its own order each epoch: a fresh permutation of the P patterns drawn
    from ``model.rng`` (or 0..P-1 if not shuffle), epoch by epoch, net by net. ``success``: the
    columns of the stats
    that must all be 1 for a net to count as converged."""
    epochs = positive_int("epochs", epochs)
    if isinstance(measure, (bool, np.bool_)):
        every = 1 if (measure or stop_at_success) else 0
    else:
        every = positive_int("measure", measure)
    measure = every > 0
    n_nets = model.n_nets
    active = np.ones(n_nets, dtype=np.bool_)
    converged = np.full(n_nets, -1, dtype=np.int64)
    hist = np.full((epochs, n_nets, len(names)), np.nan)
    cost = flops_per_epoch * (1.0 + (0.5 / every if measure else 0.0))
    # with a callback, one epoch per call: the callback sees the weights of its epoch
    chunk = 1 if callback is not None else int(np.clip(3e9 / max(cost, 1.0), 1, 2000))
    bar = None
    if progress:
        bar = tqdm(total=epochs, desc=desc, unit="epoch", leave=False, dynamic_ncols=True)
    done = 0
    try:
        with numba_threads(threads):
            while done < epochs:
                e = min(chunk, epochs - done)
                order = np.tile(np.arange(n_pat, dtype=np.int64), (n_nets * e, 1))
                if shuffle:
                    order = model.rng.permuted(order, axis=1)
                # epoch-major draws: the orders do not depend on how epochs are chunked
                order = np.ascontiguousarray(order.reshape(e, n_nets, n_pat).transpose(1, 0, 2))
                stats = np.full((n_nets, e, len(names)), np.nan)
                life = model.epochs_trained + np.arange(1, e + 1)
                mask = np.zeros(e, dtype=np.bool_)
                if measure:
                    mask = (life % every == 0) | (np.arange(done + 1, done + e + 1) == epochs)
                if active.any():
                    kernel(
                        order,
                        active,
                        mask,
                        stats,
                        bool(stop_at_success),
                        converged,
                        model.epochs_trained,
                    )
                hist[done : done + e] = stats.transpose(1, 0, 2)
                for k in range(e):
                    model.epochs_trained += 1
                    if mask[k]:
                        row = hist[done + k]
                        reached = np.all(row[:, list(success)] == 1.0, axis=1) & (converged < 0)
                        converged[reached] = model.epochs_trained
                    if callback is not None:
                        callback(
                            model.epochs_trained,
                            {name: hist[done + k, :, i].copy() for i, name in enumerate(names)},
                        )
                done += e
                if bar is not None:
                    bar.update(e)
                    if mask.any():
                        last = hist[done - e + int(np.flatnonzero(mask)[-1])]
                        with np.errstate(all="ignore"):
                            post = {names[i]: f"{np.nanmean(last[:, i]):.3f}" for i in success}
                        post["succeeded"] = f"{int((converged > 0).sum())}/{n_nets}"
                        bar.set_postfix(post)
                if stop_at_success and not active.any():
                    hist = hist[:done]
                    break
    finally:
        if bar is not None:
            bar.close()
    out: dict[str, np.ndarray] = {
        "epoch": np.arange(model.epochs_trained - len(hist) + 1, model.epochs_trained + 1)
    }
    if measure:
        for i, name in enumerate(names):
            out[name] = hist[:, :, i]
        out["converged_epoch"] = converged
    return out


def rng_state_restore(rng: np.random.Generator, state, where: str, error) -> None:
    try:
        rng.bit_generator.state = state
    except (TypeError, ValueError, KeyError):
        raise error(f"{where}: damaged generator state") from None
