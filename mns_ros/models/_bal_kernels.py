"""Compiled BAL training (numba, cached; nets run in parallel threads, one net per task).

Weights of one net, presynaptic-major, the last row the bias (fed a constant 1):
W_IH (n_x+1, n_h), W_HO (n_h+1, n_y) forward; W_OH (n_y+1, n_h), W_HI (n_h+1, n_x) backward.

One online step (thesis Table 3.2, eq. 3.22-3.23) for a pair (x, y):
    h^F = s(W_IH' [x;1]),  y^F = s(W_HO' [h^F;1]),  h^B = s(W_OH' [y;1]),  x^B = s(W_HI' [h^B;1])
    W_IH += lam_h [x;1]   (h^B - h^F)'      W_HO += lam_v [h^F;1] (y - y^F)'
    W_OH += lam_h [y;1]   (h^F - h^B)'      W_HI += lam_v [h^B;1] (x - x^B)'
(lam_h = lam_v = lambda in the thesis; two rates are the named BAL2 variant.)

Two exact economies, neither of which changes a single result:
- a presynaptic unit with activity exactly 0 contributes nothing to a net input and gets no
  weight change, so its row is skipped (k-WTA codes: 16 of 145 or 257 rows are touched);
- each weight is updated and, in the same pass, used for the next pattern's net input
  (update-then-propagate fused), so the weights stream through the cache once per step.
Propagation accumulates rows in unit order, so the fused and plain orders give identical
numbers; this is what the tests check against a numpy transcription of the equations.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

# Only contraction to FMA and fast reciprocal/exp: no re-association of sums.
FASTMATH = {"contract", "arcp", "afn"}

N_STATS = 6  # mse_F, mse_B, pat_F, pat_B, bit_F, bit_B


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _sigmoid(v):
    for q in range(v.shape[0]):
        v[q] = 1.0 / (1.0 + np.exp(-v[q]))


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _prop(W, a, out):
    """out = s(W' [a; 1])."""
    n_in = a.shape[0]
    n_out = out.shape[0]
    for q in range(n_out):
        out[q] = W[n_in, q]
    for p in range(n_in):
        ap = a[p]
        if ap != 0.0:
            row = W[p]
            for q in range(n_out):
                out[q] += ap * row[q]
    _sigmoid(out)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _update(W, a, delta, lam):
    """W += lam [a; 1] delta'."""
    n_in = a.shape[0]
    n_out = delta.shape[0]
    for p in range(n_in):
        g = lam * a[p]
        if g != 0.0:
            row = W[p]
            for q in range(n_out):
                row[q] += g * delta[q]
    for q in range(n_out):
        W[n_in, q] += lam * delta[q]


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _update_prop(W, a, delta, lam, a_next, out):
    """W += lam [a; 1] delta', then out = s(W' [a_next; 1]) with the new W, in one pass."""
    n_in = a.shape[0]
    n_out = delta.shape[0]
    for q in range(n_out):
        w = W[n_in, q] + lam * delta[q]
        W[n_in, q] = w
        out[q] = w
    for p in range(n_in):
        g = lam * a[p]
        an = a_next[p]
        row = W[p]
        if g != 0.0:
            if an != 0.0:
                for q in range(n_out):
                    w = row[q] + g * delta[q]
                    row[q] = w
                    out[q] += an * w
            else:
                for q in range(n_out):
                    row[q] += g * delta[q]
        elif an != 0.0:
            for q in range(n_out):
                out[q] += an * row[q]
    _sigmoid(out)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _score(out, target):
    """(sum of squared errors, all units correct, correct units)."""
    se = 0.0
    ok = 0
    for q in range(out.shape[0]):
        e = target[q] - out[q]
        se += e * e
        if (out[q] > 0.5) == (target[q] > 0.5):
            ok += 1
    return se, ok == out.shape[0], ok


@njit(cache=True, fastmath=FASTMATH)
def _evaluate_net(A, B, C, D, X, Y, hF, yF, hB, xB, stats):
    n_pat, n_x = X.shape
    n_y = Y.shape[1]
    se_f = 0.0
    se_b = 0.0
    pat_f = 0
    pat_b = 0
    bit_f = 0
    bit_b = 0
    for p in range(n_pat):
        _prop(A, X[p], hF)
        _prop(B, hF, yF)
        se, all_ok, ok = _score(yF, Y[p])
        se_f += se
        pat_f += all_ok
        bit_f += ok
        _prop(C, Y[p], hB)
        _prop(D, hB, xB)
        se, all_ok, ok = _score(xB, X[p])
        se_b += se
        pat_b += all_ok
        bit_b += ok
    stats[0] = se_f / (n_pat * n_y)
    stats[1] = se_b / (n_pat * n_x)
    stats[2] = pat_f / n_pat
    stats[3] = pat_b / n_pat
    stats[4] = bit_f / (n_pat * n_y)
    stats[5] = bit_b / (n_pat * n_x)


@njit(cache=True, fastmath=FASTMATH, parallel=True)
def evaluate(W_IH, W_HO, W_OH, W_HI, X, Y, stats):
    """stats (n_nets, 6): mse_F, mse_B, patSucc_F, patSucc_B, bitSucc_F, bitSucc_B."""
    n_nets = W_IH.shape[0]
    n_h = W_IH.shape[2]
    for n in prange(n_nets):
        hF = np.empty(n_h)
        yF = np.empty(Y.shape[1])
        hB = np.empty(n_h)
        xB = np.empty(X.shape[1])
        _evaluate_net(W_IH[n], W_HO[n], W_OH[n], W_HI[n], X, Y, hF, yF, hB, xB, stats[n])


@njit(cache=True, fastmath=FASTMATH, parallel=True)
def train(
    W_IH,
    W_HO,
    W_OH,
    W_HI,
    X,
    Y,
    order,
    lam_h,
    lam_v,
    active,
    measure_mask,
    stats,
    stop_at_success,
    converged,
    epoch0,
):
    """Online training of every active net on its own presentation order.

    order (n_nets, E, P): pattern indices, epoch by epoch. After epoch e, if
    measure_mask[e], stats[n, e] receives the 6 measures of net n (else it is left alone). With
    stop_at_success, a net whose patSucc is 1 in both directions stops (active[n] = False)
    and converged[n] = epoch0 + e + 1 (epochs count from 1)."""
    n_nets, n_epochs, n_pat = order.shape
    n_x = X.shape[1]
    n_y = Y.shape[1]
    n_h = W_IH.shape[2]
    for n in prange(n_nets):
        if not active[n]:
            continue
        A = W_IH[n]
        B = W_HO[n]
        C = W_OH[n]
        D = W_HI[n]
        hF = np.empty(n_h)
        yF = np.empty(n_y)
        hB = np.empty(n_h)
        xB = np.empty(n_x)
        hF2 = np.empty(n_h)
        yF2 = np.empty(n_y)
        hB2 = np.empty(n_h)
        xB2 = np.empty(n_x)
        d_hF = np.empty(n_h)
        d_hB = np.empty(n_h)
        d_y = np.empty(n_y)
        d_x = np.empty(n_x)
        eh = np.empty(n_h)
        ey = np.empty(n_y)
        eh2 = np.empty(n_h)
        ex = np.empty(n_x)
        i = order[n, 0, 0]
        _prop(A, X[i], hF)
        _prop(B, hF, yF)
        _prop(C, Y[i], hB)
        _prop(D, hB, xB)
        for e in range(n_epochs):
            for t in range(n_pat):
                x = X[i]
                y = Y[i]
                for q in range(n_h):
                    d_hF[q] = hB[q] - hF[q]
                    d_hB[q] = hF[q] - hB[q]
                for q in range(n_y):
                    d_y[q] = y[q] - yF[q]
                for q in range(n_x):
                    d_x[q] = x[q] - xB[q]
                last = (t + 1 == n_pat) and (e + 1 == n_epochs)
                if last:
                    _update(A, x, d_hF, lam_h)
                    _update(C, y, d_hB, lam_h)
                    _update(B, hF, d_y, lam_v)
                    _update(D, hB, d_x, lam_v)
                else:
                    j = order[n, e + (t + 1) // n_pat, (t + 1) % n_pat]
                    _update(A, x, d_hF, lam_h)
                    _prop(A, X[j], hF2)
                    _update(C, y, d_hB, lam_h)
                    _prop(C, Y[j], hB2)
                    _update_prop(B, hF, d_y, lam_v, hF2, yF2)
                    _update_prop(D, hB, d_x, lam_v, hB2, xB2)
                    hF, hF2 = hF2, hF
                    yF, yF2 = yF2, yF
                    hB, hB2 = hB2, hB
                    xB, xB2 = xB2, xB
                    i = j
            if measure_mask[e]:
                _evaluate_net(A, B, C, D, X, Y, eh, ey, eh2, ex, stats[n, e])
                if stop_at_success and stats[n, e, 2] == 1.0 and stats[n, e, 3] == 1.0:
                    active[n] = False
                    converged[n] = epoch0 + e + 1
                    break
