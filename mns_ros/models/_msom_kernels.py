"""Compiled MSOM kernels (numba, cached on disk so a process does not recompile them).

One merge-SOM step, eq. 3.29-3.32 of the thesis:

    q(t)   = (1 - beta) w_{i*(t-1)} + beta c_{i*(t-1)}          (q = 0 at the first step)
    d_i(t) = (1 - alpha) ||s(t) - w_i||^2 + alpha ||q(t) - c_i||^2
    i*(t)  = argmin_i d_i(t)            (lowest index wins a tie)
    w_i   += gamma h(i, i*) (s(t) - w_i),   c_i += gamma h(i, i*) (q(t) - c_i)
    h(i, i*) = exp(-||r_i - r_i*||^2 / sigma^2)   (r: grid position)

Weights are float64, unit-major (N, dim). The loops below are over units and components,
which is what lets LLVM vectorise them; fastmath allows re-association of the two distance
sums (results stay deterministic for a given machine, not bitwise equal to numpy's order).
"""

from __future__ import annotations

import numpy as np
from numba import njit

# No 'nnan'/'ninf': inputs are validated, but a NaN must never be silently optimised away.
FASTMATH = {"contract", "arcp", "afn", "reassoc", "nsz"}


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _context(W, C, prev, beta, q):
    """Eq. 3.30; the context of the first step of a sequence (prev < 0) is the zero vector."""
    dim = q.shape[0]
    if prev < 0:
        for m in range(dim):
            q[m] = 0.0
    else:
        for m in range(dim):
            q[m] = (1.0 - beta) * W[prev, m] + beta * C[prev, m]


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _distances(W, C, x, q, alpha, d):
    """Eq. 3.29 for every unit into d; returns (winner, runner-up, ||s - w_winner||^2)."""
    n_units, dim = W.shape
    best = 0
    second = 0
    d_best = np.inf
    d_second = np.inf
    e_best = 0.0
    for i in range(n_units):
        a = 0.0
        b = 0.0
        for m in range(dim):
            u = x[m] - W[i, m]
            v = q[m] - C[i, m]
            a += u * u
            b += v * v
        di = (1.0 - alpha) * a + alpha * b
        d[i] = di
        if di < d_best:
            second = best
            d_second = d_best
            best = i
            d_best = di
            e_best = a
        elif di < d_second:
            second = i
            d_second = di
    if n_units == 1:
        second = 0
    return best, second, e_best


@njit(cache=True, fastmath=FASTMATH)
def train_epoch(
    W,
    C,
    data,
    starts,
    lengths,
    order,
    alpha,
    beta,
    gamma,
    cols,
    sigma_start,
    sigma_end,
    step0,
    total_steps,
    win_out,
    second_out,
    qerr_out,
):
    """Present the sequences ``order`` (indices into starts/lengths) once, each from its
    start with the context reset, updating W and C in place. ``step0`` is the global index
    of the first step (sigma shrinks linearly from sigma_start at step 0 to sigma_end at
    step total_steps - 1). Per step, the winner, runner-up and ||s - w_winner|| are written
    to the out arrays (in presentation order). Returns the global step index after."""
    n_units, dim = W.shape
    q = np.empty(dim)
    d = np.empty(n_units)
    span = max(total_steps - 1, 1)
    s = step0
    k = 0
    for j in range(order.shape[0]):
        seq = order[j]
        start = starts[seq]
        prev = -1
        for t in range(lengths[seq]):
            x = data[start + t]
            _context(W, C, prev, beta, q)
            best, second, e_best = _distances(W, C, x, q, alpha, d)
            sigma = sigma_start + (sigma_end - sigma_start) * (min(s, span) / span)
            inv = 1.0 / (sigma * sigma)
            br = best // cols
            bc = best - br * cols
            for i in range(n_units):
                ir = i // cols
                dr = ir - br
                dc = i - ir * cols - bc
                g = gamma * np.exp(-(dr * dr + dc * dc) * inv)
                for m in range(dim):
                    W[i, m] += g * (x[m] - W[i, m])
                    C[i, m] += g * (q[m] - C[i, m])
            win_out[k] = best
            second_out[k] = second
            qerr_out[k] = np.sqrt(e_best)
            prev = best
            s += 1
            k += 1
    return s


@njit(cache=True, fastmath=FASTMATH)
def run(
    W, C, data, starts, lengths, alpha, beta, d_all, keep_all, d_last, win_out, second_out, qerr_out
):
    """Inference over sequences (no learning), each from its start with the context reset.
    If keep_all, d_all[row] receives every step's distances (rows follow data); d_last[j]
    receives the distances after the last step of sequence j (the sequence response)."""
    n_units, dim = W.shape
    q = np.empty(dim)
    d = np.empty(n_units)
    for j in range(starts.shape[0]):
        start = starts[j]
        prev = -1
        for t in range(lengths[j]):
            row = start + t
            _context(W, C, prev, beta, q)
            best, second, e_best = _distances(W, C, data[row], q, alpha, d)
            if keep_all:
                for i in range(n_units):
                    d_all[row, i] = d[i]
            win_out[row] = best
            second_out[row] = second
            qerr_out[row] = np.sqrt(e_best)
            prev = best
        for i in range(n_units):
            d_last[j, i] = d[i]


@njit(cache=True, fastmath=FASTMATH)
def step(W, C, x, prev, alpha, beta, d_out):
    """One online inference step: distances of x given the previous winner; returns the
    new winner."""
    q = np.empty(W.shape[1])
    _context(W, C, prev, beta, q)
    best, _second, _e = _distances(W, C, x, q, alpha, d_out)
    return best
