"""The constrained MPC's window QP, solved in compiled code: a least-distance problem

    min ½‖w‖²  s.t.  lo ≤ M w ≤ hi      (M: m × n, lo < hi, ±inf allowed)

which is what the pre-stabilized, scaled window of :class:`flexarm.control.mpc.QPMPC` is (its
unconstrained optimum w = 0 is the Riccati MPC's input).

Solved by the dual active-set method of Goldfarb and Idnani (Math. Programming 27, 1983) with the
identity Hessian: from the optimum with some bounds active, add the most violated bound, step in the
null space of the active normals, drop a bound whose multiplier would turn negative. Every iterate is
the exact optimum of the problem with its active bounds alone, so the answer is exact to round-off once
no bound is violated. The active normals' Gram matrix is kept as a Cholesky factor, extended by rows
and shrunk by Givens rotations (no refactoring).

Before the one-bound-at-a-time method starts it guesses: the previous window's active bounds (a warm
start), then, for a few rounds, every bound the guess's optimum violates, dropping those whose
multiplier comes out negative. A window whose bounds turn active together (a saturated stretch of the
swing-up) is then found in a round or two instead of fifty single steps, and the exact method only
finishes.

A bound is coded as a signed row number: +(i + 1) for lo_i ≤ M_i w, −(i + 1) for M_i w ≤ hi_i.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from flexarm._kernels.layout import FAST

SOLVED, MAX_ITER, INFEASIBLE = 0, 1, 2
"""The solver's statuses."""
GUESS_ROUNDS = 5
"""Rounds of guessing (see the module's doc) before the exact method: on the swing-up's windows of
50 stages, the p99 solve time falls from ~180 µs with none to ~90 µs with five; more rounds start to
cycle (a bound added, dropped, added again) and cost more than they save."""
DOT = {"cache": True, "fastmath": {"reassoc"}, "error_model": "numpy"}
"""For the inner products: reassociation lets them run in SIMD lanes (no BLAS: its threads, started for
a product of 50 numbers, stall under load); no other fast-math flag: the bounds may be infinite, and FMA
contraction made cached and freshly compiled kernels differ (see _kernels/layout.FAST)."""
TOL = 1e-10
"""A bound counts as violated beyond this, in M w's units (N m for the MPC's input rows)."""
DEPENDENT = 1e-12
"""A normal whose part outside the span of the active ones is below this (relative) is dependent."""


@njit(**DOT)
def _dot(x, y, n):
    """x[:n] · y[:n]."""
    acc = 0.0
    for j in range(n):
        acc += x[j] * y[j]
    return acc


@njit(**DOT)
def _times(N, k, v, out):
    """out[:k] = N[:k] v."""
    for q in range(k):
        out[q] = _dot(N[q], v, N.shape[1])


@njit(**DOT)
def _axpy_rows(N, k, coef, out):
    """out += Σ_q coef[q] N[q] over the first k rows (out = Nᵀ coef added)."""
    for q in range(k):
        c = coef[q]
        for j in range(N.shape[1]):
            out[j] += c * N[q, j]


@njit(**FAST)
def _rhs(lo, hi, code):
    """The right-hand side b of bound ``code`` written as a·w ≥ b."""
    i = abs(code) - 1
    return lo[i] if code > 0 else -hi[i]


@njit(**FAST)
def _normal(M, code, a):
    """Write the normal a (n,) of bound ``code``: a·w ≥ b with a = ±M_i."""
    i = abs(code) - 1
    s = 1.0 if code > 0 else -1.0
    for j in range(M.shape[1]):
        a[j] = s * M[i, j]


@njit(**FAST)
def _extend(L, N, codes, k, k_new):
    """Factor rows k … k_new−1 of N (written, with their codes) into the Gram factor L of the k rows
    before them, dropping any that is dependent on the rows kept before it; returns the rows kept."""
    if k_new == k:
        return k
    n = N.shape[1]
    g = np.empty(k_new)
    kept = k
    for r in range(k, k_new):
        for c in range(kept):
            g[c] = _dot(N[r], N[c], n)
        g[r] = _dot(N[r], N[r], n)
        for c in range(kept):
            acc = g[c]
            for q in range(c):
                acc -= L[c, q] * L[kept, q]
            L[kept, c] = acc / L[c, c]
        d = g[r]
        for q in range(kept):
            d -= L[kept, q] * L[kept, q]
        if d > DEPENDENT * g[r]:
            L[kept, kept] = np.sqrt(d)
            if kept != r:
                N[kept] = N[r]
                codes[kept] = codes[r]
            kept += 1
    return kept


@njit(**FAST)
def _gram_solve(L, k, v, out):
    """out = (L Lᵀ)⁻¹ v for the first k entries."""
    for r in range(k):
        acc = v[r]
        for c in range(r):
            acc -= L[r, c] * out[c]
        out[r] = acc / L[r, r]
    for r in range(k - 1, -1, -1):
        acc = out[r]
        for c in range(r + 1, k):
            acc -= L[c, r] * out[c]
        out[r] = acc / L[r, r]


@njit(**FAST)
def _drop(L, N, codes, lam, k, j):
    """Remove active bound j of k; the Gram factor follows by Givens rotations (O(k²), no refactoring).
    Returns k − 1."""
    for r in range(j, k - 1):
        codes[r] = codes[r + 1]
        lam[r] = lam[r + 1]
        N[r] = N[r + 1]
        for c in range(r + 2):
            L[r, c] = L[r + 1, c]
    # rows j … k−2 now reach one column past the diagonal: rotate columns (r, r+1) to clear it
    for r in range(j, k - 1):
        a, b = L[r, r], L[r, r + 1]
        h = np.hypot(a, b)
        cs, sn = a / h, b / h
        for q in range(r, k - 1):
            x, y = L[q, r], L[q, r + 1]
            L[q, r], L[q, r + 1] = cs * x + sn * y, -sn * x + cs * y
        L[r, r + 1] = 0.0
    for q in range(k - 1):
        L[q, k - 1] = 0.0
    return k - 1


@njit(**FAST)
def _dual_feasible(L, N, codes, lam, b, lo, hi, k, w):
    """Solve for the multipliers of the k active bounds as equalities, dropping every negative one until
    none is left; writes w = Nᵀλ, the optimum with those bounds alone, and returns their number."""
    while True:
        for q in range(k):
            b[q] = _rhs(lo, hi, codes[q])
        _gram_solve(L, k, b, lam)
        k_before = k
        for q in range(k - 1, -1, -1):
            if lam[q] < 0.0:
                k = _drop(L, N, codes, lam, k, q)
        if k == k_before:
            break
    w[:] = 0.0
    _axpy_rows(N, k, lam, w)
    return k


@njit(**FAST)
def solve_least_distance(M, lo, hi, w, active, n_warm):
    """Solve min ½‖w‖² s.t. lo ≤ M w ≤ hi exactly (dual active set); writes w (n,).

    Parameters
    ----------
    M : (m, n) C-contiguous;  lo, hi : (m,) with lo < hi (±inf: no bound)
    w : (n,) out: the solution
    active : (≥ min(m, n),) int64, in and out: the first ``n_warm`` entries are a guess of the active
        bounds (signed row codes, see the module's doc), e.g. the previous window's; on return the first
        entries are the solution's active bounds

    Returns
    -------
    (status, k, iterations): SOLVED, MAX_ITER (more than 2 m + 10 bounds added one at a time) or
    INFEASIBLE; the number of active bounds; the bounds added one at a time after the guesses.

    No argument has a default: numba dispatches a call that omits one ~20× slower.
    """
    m, n = M.shape
    kmax = min(m, n)
    max_iter, tol = 2 * m + 10, TOL
    L = np.zeros((kmax + 1, kmax + 1))
    N = np.zeros((kmax + m + 1, n))  # room for a round's candidates after the kept rows
    codes = np.empty(kmax + m + 1, dtype=np.int64)
    lam, b, r = np.zeros(kmax + 1), np.empty(kmax + 1), np.empty(kmax + 1)
    a = np.empty(n)
    k = 0
    for q in range(n_warm):  # the warm start, minus dependent, repeated or infinite bounds
        if np.isfinite(_rhs(lo, hi, active[q])) and k < kmax:
            _normal(M, active[q], N[k])
            codes[k] = active[q]
            k = _extend(L, N, codes, k, k + 1)
    Mw = np.empty(m)
    for _ in range(GUESS_ROUNDS):  # then every bound the guess's optimum violates, at once
        k = _dual_feasible(L, N, codes, lam, b, lo, hi, k, w)
        _times(M, m, w, Mw)
        k_new = k
        for i in range(m):
            code = (i + 1) if Mw[i] - lo[i] < -tol else (-(i + 1) if hi[i] - Mw[i] < -tol else 0)
            if code != 0:
                _normal(M, code, N[k_new])
                codes[k_new] = code
                k_new += 1
        if k_new == k:
            break
        k = _extend(L, N, codes, k, min(k_new, kmax))
    else:
        k = _dual_feasible(L, N, codes, lam, b, lo, hi, k, w)
    added = 0
    Na, z = np.empty(kmax + 1), np.empty(n)
    while True:
        _times(M, m, w, Mw)
        viol, p = -tol, 0  # the most violated bound
        for i in range(m):
            if Mw[i] - lo[i] < viol:
                viol, p = Mw[i] - lo[i], i + 1
            if hi[i] - Mw[i] < viol:
                viol, p = hi[i] - Mw[i], -(i + 1)
        if p == 0:
            break
        if added >= max_iter:
            active[:k] = codes[:k]
            return MAX_ITER, k, added
        added += 1
        _normal(M, p, a)
        aa = _dot(a, a, n)
        lam_p = 0.0
        while True:  # steps towards bound p, dropping bounds whose multiplier reaches 0 on the way
            _times(N, k, a, Na)
            _gram_solve(L, k, Na, r)
            z[:] = a  # the step in the null space of the active normals: z = a − Nᵀ r
            for q in range(k):
                r[q] = -r[q]
            _axpy_rows(N, k, r, z)
            for q in range(k):
                r[q] = -r[q]
            zz = _dot(z, a, n)
            t1, jd = np.inf, -1  # the dual step's limit
            for q in range(k):
                if r[q] > 0.0 and lam[q] / r[q] < t1:
                    t1, jd = lam[q] / r[q], q
            t2 = -viol / zz if zz > DEPENDENT * aa else np.inf  # the full step: bound p met
            if t1 == np.inf and t2 == np.inf:
                active[:k] = codes[:k]
                return INFEASIBLE, k, added
            t = min(t1, t2)
            if t2 < np.inf:
                w += t * z
                viol += t * zz
            for q in range(k):
                lam[q] -= t * r[q]
            lam_p += t
            if t2 <= t1:
                N[k] = a
                codes[k] = p
                k_after = _extend(L, N, codes, k, k + 1)
                if k_after > k:
                    lam[k] = lam_p
                k = k_after
                break
            k = _drop(L, N, codes, lam, k, jd)
    active[:k] = codes[:k]
    return SOLVED, k, added
