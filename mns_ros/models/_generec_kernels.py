"""Compiled GeneRec training and settling (numba, cached; nets in parallel threads).

W_ih (n_x+1, n_h), W_ho (n_h+1, n_y), last rows the biases; the output->hidden feedback
uses the tied weights W_ho[:n_h] (see mns_ros.models.generec)."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

FASTMATH = {"contract", "arcp", "afn"}
N_STATS = 3  # mse_F, pat_F, bit_F


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _drive(W_ih, s, out):
    n_x = s.shape[0]
    for j in range(out.shape[0]):
        acc = W_ih[n_x, j]
        for i in range(n_x):
            acc += s[i] * W_ih[i, j]
        out[j] = acc


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _hidden(W_ho, drive, o, h):
    """h = s(drive + W_ho[:n_h] o)."""
    for j in range(h.shape[0]):
        acc = drive[j]
        for k in range(o.shape[0]):
            acc += W_ho[j, k] * o[k]
        h[j] = 1.0 / (1.0 + np.exp(-acc))


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _output(W_ho, h, o):
    n_h = h.shape[0]
    for k in range(o.shape[0]):
        acc = W_ho[n_h, k]
        for j in range(n_h):
            acc += h[j] * W_ho[j, k]
        o[k] = 1.0 / (1.0 + np.exp(-acc))


@njit(cache=True, fastmath=FASTMATH)
def settle(W_ih, W_ho, s, tol, max_rounds, drive, h, o, o_new):
    """Minus phase of one net for input s: from o = 0, alternate h and o until o changes
    by less than tol (at most max_rounds); leaves the settled h, o in the arrays."""
    _drive(W_ih, s, drive)
    for k in range(o.shape[0]):
        o[k] = 0.0
    for _ in range(max_rounds):
        _hidden(W_ho, drive, o, h)
        _output(W_ho, h, o_new)
        change = 0.0
        for k in range(o.shape[0]):
            change = max(change, abs(o_new[k] - o[k]))
            o[k] = o_new[k]
        if change < tol:
            break


@njit(cache=True, fastmath=FASTMATH)
def _evaluate_net(W_ih, W_ho, X, Y, tol, max_rounds, drive, h, o, o_new, stats):
    n_pat, n_y = Y.shape
    se = 0.0
    pat = 0
    bit = 0
    for p in range(n_pat):
        settle(W_ih, W_ho, X[p], tol, max_rounds, drive, h, o, o_new)
        ok = 0
        for k in range(n_y):
            e = Y[p, k] - o[k]
            se += e * e
            if (o[k] > 0.5) == (Y[p, k] > 0.5):
                ok += 1
        bit += ok
        pat += ok == n_y
    stats[0] = se / (n_pat * n_y)
    stats[1] = pat / n_pat
    stats[2] = bit / (n_pat * n_y)


@njit(cache=True, fastmath=FASTMATH, parallel=True)
def evaluate(W_ih, W_ho, X, Y, tol, max_rounds, stats, outputs):
    """stats (n_nets, 3): mse_F, patSucc_F, bitSucc_F; outputs (n_nets, P, n_y) settled o."""
    n_nets = W_ih.shape[0]
    n_h = W_ih.shape[2]
    n_y = W_ho.shape[2]
    for n in prange(n_nets):
        drive = np.empty(n_h)
        h = np.empty(n_h)
        o = np.empty(n_y)
        o_new = np.empty(n_y)
        _evaluate_net(W_ih[n], W_ho[n], X, Y, tol, max_rounds, drive, h, o, o_new, stats[n])
        for p in range(X.shape[0]):
            settle(W_ih[n], W_ho[n], X[p], tol, max_rounds, drive, h, o, o_new)
            for k in range(n_y):
                outputs[n, p, k] = o[k]


@njit(cache=True, fastmath=FASTMATH, parallel=True)
def train(
    W_ih,
    W_ho,
    X,
    Y,
    order,
    lam,
    tol,
    max_rounds,
    active,
    measure_mask,
    stats,
    stop_at_success,
    converged,
    epoch0,
):
    """Online GeneRec (eq. 3.19) for every active net, as the BAL kernel's ``train``."""
    n_nets, n_epochs, n_pat = order.shape
    n_x = X.shape[1]
    n_h = W_ih.shape[2]
    n_y = W_ho.shape[2]
    for n in prange(n_nets):
        if not active[n]:
            continue
        A = W_ih[n]
        B = W_ho[n]
        drive = np.empty(n_h)
        h_minus = np.empty(n_h)
        h_plus = np.empty(n_h)
        o_minus = np.empty(n_y)
        o_new = np.empty(n_y)
        dh = np.empty(n_h)
        do = np.empty(n_y)
        for e in range(n_epochs):
            for t in range(n_pat):
                i = order[n, e, t]
                s = X[i]
                target = Y[i]
                settle(A, B, s, tol, max_rounds, drive, h_minus, o_minus, o_new)
                _hidden(B, drive, target, h_plus)
                for j in range(n_h):
                    dh[j] = lam * (h_plus[j] - h_minus[j])
                for k in range(n_y):
                    do[k] = lam * (target[k] - o_minus[k])
                for p in range(n_x):
                    sp = s[p]
                    if sp != 0.0:
                        for j in range(n_h):
                            A[p, j] += sp * dh[j]
                for j in range(n_h):
                    A[n_x, j] += dh[j]
                for j in range(n_h):
                    hj = h_minus[j]
                    for k in range(n_y):
                        B[j, k] += hj * do[k]
                for k in range(n_y):
                    B[n_h, k] += do[k]
            if measure_mask[e]:
                _evaluate_net(
                    A, B, X, Y, tol, max_rounds, drive, h_minus, o_minus, o_new, stats[n, e]
                )
                if stop_at_success and stats[n, e, 1] == 1.0:
                    active[n] = False
                    converged[n] = epoch0 + e + 1
                    break
