"""The MPCs' compiled laws (:mod:`flexarm.control.mpc` builds them): the Riccati MPC's step, its equivalent
gains and its real-time iteration; the constrained MPC's window QP, condensed and pre-stabilized, its
free-response gains and its step, solved by :mod:`flexarm._kernels.qp`.
"""
from typing import NamedTuple

import numpy as np
from numba import njit

from flexarm import _kernels as _k
from flexarm._kernels.qp import INFEASIBLE, SOLVED, solve_least_distance


@njit(cache=True)
def mpc_riccati_step(As, Bs, Q, R, P_end, xs_ref, us_ref, t, N, y, K, P):
    """u_t of the window LQ [t, e) from the measured y, by a short Riccati sweep; K (N, 1, 4) and
    P (N+1, 4, 4) receive the window's gains and cost-to-go. Few arguments: numba's call overhead
    grows with each, and at N = 5 it is most of the time of a step."""
    e = min(t + N, As.shape[0])
    n = e - t
    zq, zr = np.zeros((n, 4)), np.zeros((n, 1))
    sig, pv = np.empty((n, 1)), np.empty((n + 1, 4))
    _k.lq_backward(As[t:e], Bs[t:e], Q, R, np.zeros((1, 1, 4)), zq, zr, np.zeros((1, 4)), P_end[e], np.zeros(4),
                   K[:n], sig, P[:n + 1], pv, np.full((1, 1), -np.inf), np.full((1, 1), np.inf))
    u = us_ref[t, 0] + sig[0, 0]
    for j in range(4):
        u += K[0, 0, j] * (y[j] - xs_ref[t, j])
    return u


@njit(cache=True)
def mpc_gain_schedule(As, Bs, Q, R, P_end, N, out):
    """The first gain of every sample's window LQ, out (T-1, 1, 4): with no affine terms and no
    constraints the MPC law is u_t = ū_t + K^(N)_t (y_t − x̄_t), K^(N)_t independent of the state."""
    K = np.empty((N, 1, 4))
    P = np.empty((N + 1, 4, 4))
    y = np.zeros(4)
    zx = np.zeros((As.shape[0] + 1, 4))
    zu = np.zeros((As.shape[0] + 1, 1))
    for t in range(As.shape[0]):
        mpc_riccati_step(As, Bs, Q, R, P_end, zx, zu, t, N, y, K, P)
        out[t] = K[0]


@njit(cache=True)
def mpc_rti_step(xs_ref, us_ref, Q, R, P_end, t, N, y, Kprev, p, dt, method, K, P):
    """One real-time iteration on the window [t, e): predict from y under u = ū + Kprev (x − x̄),
    linearize there, solve the LQ in deviations from the prediction, return the first input."""
    e = min(t + N, xs_ref.shape[0] - 1)
    n = e - t
    zx = np.empty((n + 1, 4))
    zu = np.empty((n, 1))
    x = y.copy()
    zx[0] = x
    for s in range(n):
        v = us_ref[t + s, 0]
        for j in range(4):
            v += Kprev[s, 0, j] * (zx[s, j] - xs_ref[t + s, j])
        zu[s, 0] = v
        a1, a2, a3, a4 = _k.step_scalar(zx[s, 0], zx[s, 1], zx[s, 2], zx[s, 3], v, p, dt, method)
        zx[s + 1, 0], zx[s + 1, 1], zx[s + 1, 2], zx[s + 1, 3] = a1, a2, a3, a4
    A = np.empty((n, 4, 4))
    B = np.empty((n, 4, 1))
    _k.linearize_into(zx, zu, p, dt, method, A, B)
    q = np.empty((n, 4))
    r = np.empty((n, 1))
    for s in range(n):
        for i in range(4):
            acc = 0.0
            for j in range(4):
                acc += Q[0, i, j] * (zx[s, j] - xs_ref[t + s, j])
            q[s, i] = acc
        r[s, 0] = R[0, 0, 0] * (zu[s, 0] - us_ref[t + s, 0])
    qT = np.zeros(4)
    for i in range(4):
        for j in range(4):
            qT[i] += P_end[e, i, j] * (zx[n, j] - xs_ref[e, j])
    sig, pv = np.empty((n, 1)), np.empty((n + 1, 4))
    _k.lq_backward(A, B, Q, R, np.zeros((1, 1, 4)), q, r, np.zeros((1, 4)), P_end[e], qT, K[:n], sig, P[:n + 1], pv,
                   np.full((1, 1), -np.inf), np.full((1, 1), np.inf))
    return zu[0, 0] + sig[0, 0]  # δx_t = 0: the measured state is the prediction's start


@njit(**_k.FAST)
def _closed_loop_stages(As, Bs, K, Acl):
    """Acl[s] = A_s + B_s K_s for the window's n = len(K) stages."""
    for s in range(K.shape[0]):
        for i in range(4):
            for j in range(4):
                Acl[s, i, j] = As[s, i, j] + Bs[s, i, 0] * K[s, 0, j]


@njit(**_k.FAST)
def _free_response(Acl, K, first, x, u, vel):
    """From the deviation x (4,) at stage ``first``, the window policy's inputs u[s] = K_s x_s and the
    velocities of x_{s+1} = Acl_s x_s into vel[2s], vel[2s+1], for s = first … n − 1."""
    x0, x1, x2, x3 = x[0], x[1], x[2], x[3]
    for s in range(first, K.shape[0]):
        u[s] = K[s, 0, 0] * x0 + K[s, 0, 1] * x1 + K[s, 0, 2] * x2 + K[s, 0, 3] * x3
        A = Acl[s]
        x0, x1, x2, x3 = (A[0, 0] * x0 + A[0, 1] * x1 + A[0, 2] * x2 + A[0, 3] * x3,
                          A[1, 0] * x0 + A[1, 1] * x1 + A[1, 2] * x2 + A[1, 3] * x3,
                          A[2, 0] * x0 + A[2, 1] * x1 + A[2, 2] * x2 + A[2, 3] * x3,
                          A[3, 0] * x0 + A[3, 1] * x1 + A[3, 2] * x2 + A[3, 3] * x3)
        vel[2 * s], vel[2 * s + 1] = x2, x3


@njit(**_k.FAST)
def condense_window(As, Bs, K, dx, G, g, V, vg, Acl):
    """The window in the pre-stabilized input v: with Δu_s = K_s Δx_s + v_s, write Δu_s = g_s + Σ_j G_sj v_j
    and the velocity deviations of Δx_{s+1} as vg + V v (rows (stage, joint)). G is lower triangular
    with unit diagonal; only the entries (s, c ≤ s) of G and (2s + j, c ≤ s) of V are written (v_c acts
    from stage c on: the others are zero and left as they are). As, Bs are the window's open-loop stages; the
    feedback K is added here. O(n²) with no temporaries: the closed-loop stages A_s + B_s K_s first, into
    Acl (≥ n, 4, 4)."""
    _closed_loop_stages(As, Bs, K, Acl)
    _free_response(Acl, K, 0, dx, g, vg)
    for c in range(K.shape[0]):  # v_c enters at stage c: Δx_{c+1} = B_c, then the policy's response
        G[c, c] = 1.0
        V[2 * c, c], V[2 * c + 1, c] = Bs[c, 2, 0], Bs[c, 3, 0]
        _free_response(Acl, K, c + 1, Bs[c, :, 0], G[:, c], V[:, c])


class QPWork(NamedTuple):
    """The constrained MPC's buffers for windows of up to N stages, allocated once (:func:`qp_work`) and
    reused by every sample: at N = 5 allocating them each time cost more than the arithmetic."""

    K: np.ndarray        # (N, 1, 4) the window's gains
    P: np.ndarray        # (N+1, 4, 4) its cost-to-go
    sig: np.ndarray      # (N, 1) the sweep's feed-forward (zero: no affine terms)
    pv: np.ndarray       # (N+1, 4)
    zeros_x: np.ndarray  # (N, 4) zero gradients
    zeros_u: np.ndarray  # (N, 1)
    S: np.ndarray        # (1, 1, 4) no cross weight
    c: np.ndarray        # (1, 4) no defects
    lo_u: np.ndarray     # (1, 1) the sweep's feed-forward box: none
    hi_u: np.ndarray     # (1, 1)
    Acl: np.ndarray      # (N, 4, 4) closed-loop stages
    G: np.ndarray        # (N, N) the inputs' response to v
    V: np.ndarray        # (2N, N) the velocities' response to v
    g: np.ndarray        # (N,) the inputs' free response
    vg: np.ndarray       # (2N,) the velocities' free response
    M: np.ndarray        # (3N·N,) the QP's rows, (m, n) row-major
    lo: np.ndarray       # (3N,) its bounds
    hi: np.ndarray       # (3N,)
    scale: np.ndarray    # (N,) W^(-1/2)
    w: np.ndarray        # (N,) the QP's solution
    active: np.ndarray   # (3N,) int64: its active bounds, the next sample's warm start
    state: np.ndarray    # (3,) int64: their count, the sample solved, its window length


@njit(cache=True)
def qp_work(N):
    """Buffers for the constrained MPC's windows of up to N stages, with no warm start (a QPWork)."""
    return QPWork(np.empty((N, 1, 4)), np.empty((N + 1, 4, 4)), np.empty((N, 1)), np.empty((N + 1, 4)),
                  np.zeros((N, 4)), np.zeros((N, 1)), np.zeros((1, 1, 4)), np.zeros((1, 4)),
                  np.full((1, 1), -np.inf), np.full((1, 1), np.inf), np.empty((N, 4, 4)),
                  np.empty((N, N)), np.empty((2 * N, N)), np.empty(N), np.empty(2 * N),
                  np.empty(3 * N * N), np.empty(3 * N), np.empty(3 * N), np.empty(N), np.empty(N),
                  np.zeros(3 * N, dtype=np.int64), np.array([0, -2, 0], dtype=np.int64))


@njit(cache=True)
def _window_sweep(As, Bs, Q, R, P_end, t, N, ws):
    """The Riccati sweep of the window [t, e), e = min(t + N, T − 1), into ws.K, ws.P; returns its length."""
    e = min(t + N, As.shape[0])
    n = e - t
    _k.lq_backward(As[t:e], Bs[t:e], Q, R, ws.S, ws.zeros_x[:n], ws.zeros_u[:n], ws.c, P_end[e], ws.zeros_x[0],
                   ws.K[:n], ws.sig[:n], ws.P[:n + 1], ws.pv[:n + 1], ws.lo_u, ws.hi_u)
    return n


@njit(cache=True)
def window_qp(As, Bs, Q, R, P_end, xs_ref, us_ref, t, N, y, u_max, v_max, ws):
    """The constrained window [t, e) from the measured y as the least-distance QP of :class:`OSQPMPC`:
    min ½‖w‖² s.t. lo ≤ M w ≤ hi, the rows the n inputs and (if v_max < inf) the 2n predicted
    velocities; the input is then u_t = ū_t + g_0 + scale_0 w_0. u_max, v_max: the bounds (inf: none).
    Writes the QPWork ``ws`` (K, P, g, scale, ...) and returns (M (m, n), lo (m,), hi (m,)), views of it."""
    n = _window_sweep(As, Bs, Q, R, P_end, t, N, ws)
    e = t + n
    dx = y - xs_ref[t]
    G, V, g, vg, scale = ws.G, ws.V, ws.g, ws.vg, ws.scale
    condense_window(As[t:e], Bs[t:e], ws.K[:n], dx, G, g, V, vg, ws.Acl)
    vel = v_max < np.inf
    m = 3 * n if vel else n
    M, lo, hi = ws.M[:m * n].reshape((m, n)), ws.lo[:m], ws.hi[:m]
    for s in range(n):  # w_s = √W_s v_s, W_s = R + B_sᵀ P_{s+1} B_s: the Hessian in w is the identity
        Wt = R[0, 0, 0]
        for i in range(4):
            for j in range(4):
                Wt += Bs[t + s, i, 0] * ws.P[s + 1, i, j] * Bs[t + s, j, 0]
        scale[s] = 1.0 / np.sqrt(Wt)
    for s in range(n):
        for c in range(n):
            M[s, c] = G[s, c] * scale[c] if c <= s else 0.0
        u_free = us_ref[t + s, 0] + g[s]
        lo[s], hi[s] = -u_max - u_free, u_max - u_free
        if vel:
            for j in range(2):
                row = n + 2 * s + j
                for c in range(n):
                    M[row, c] = V[2 * s + j, c] * scale[c] if c <= s else 0.0
                v_free = xs_ref[t + 1 + s, 2 + j] + vg[2 * s + j]
                lo[row], hi[row] = -v_max - v_free, v_max - v_free
    return M, lo, hi


@njit(cache=True)
def free_response_gains(As, Bs, Q, R, P_end, N, velocities, Gam, Psi):
    """For every sample t, the window's free response as gains on the measured deviation Δx_t: the
    inputs ū + Gam[t] Δx_t (N, 4) and, if ``velocities``, the predicted velocities x̄ + Psi[t] Δx_t
    (2N, 4) of the window's own Riccati policy (rows past a shortened window's end are zero). They
    depend on t only, so a sample whose free response meets every bound (the QP's optimum is then
    w = 0) costs a few products instead of a sweep and a condensation."""
    ws = qp_work(N)
    Gam[:] = 0.0
    Psi[:] = 0.0
    unit = np.eye(4)
    for t in range(As.shape[0]):
        n = _window_sweep(As, Bs, Q, R, P_end, t, N, ws)
        _closed_loop_stages(As[t:t + n], Bs[t:t + n], ws.K[:n], ws.Acl)
        for j in range(4):  # the response to a unit deviation in state j
            _free_response(ws.Acl, ws.K[:n], 0, unit[j], Gam[t, :, j], Psi[t, :, j] if velocities else ws.vg)


@njit(cache=True)
def qp_mpc_step(As, Bs, Q, R, P_end, xs_ref, us_ref, t, N, y, u_max, v_max, Gam, Psi, ws):
    """u_t of the constrained window [t, e) from the measured y (:func:`window_qp`, solved by
    :func:`~flexarm._kernels.qp.solve_least_distance`); NaN if the QP is infeasible, inf if the solver
    hit its iteration cap. When the window's free response (its Riccati input, w = 0; by the gains
    Gam, Psi of :func:`free_response_gains`) meets every bound it is the optimum and no QP is set up.
    Otherwise the last sample's active bounds, one stage on, warm-start the solver (``ws.active``,
    ``ws.state``); a call at any sample other than the next one starts cold.
    """
    state = ws.state
    e = min(t + N, As.shape[0])
    n = e - t
    free = True  # does the window's free response (the QP's w = 0) meet every bound?
    for s in range(n):
        u = us_ref[t + s, 0]
        for j in range(4):
            u += Gam[t, s, j] * (y[j] - xs_ref[t, j])
        if s == 0:
            u0 = u
        if abs(u) > u_max:
            free = False
            break
        if v_max < np.inf:
            for i in range(2):
                v = xs_ref[t + 1 + s, 2 + i]
                for j in range(4):
                    v += Psi[t, 2 * s + i, j] * (y[j] - xs_ref[t, j])
                if abs(v) > v_max:
                    free = False
        if not free:
            break
    if free:
        state[0], state[1], state[2] = 0, t, n
        return u0
    M, lo, hi = window_qp(As, Bs, Q, R, P_end, xs_ref, us_ref, t, N, y, u_max, v_max, ws)
    m = M.shape[0]
    active, w = ws.active, ws.w[:n]
    k = 0  # the warm start: the last window's active bounds, one stage on
    if state[1] == t - 1:
        n_prev = state[2]
        for q in range(state[0]):
            i = abs(active[q]) - 1
            if i < n_prev:  # an input row
                i -= 1
            else:  # a velocity row: (stage, joint) after the n_prev input rows
                i = n + (i - n_prev) - 2
                if i < n:
                    i = -1
            if 0 <= i < m:
                active[k] = (i + 1) if active[q] > 0 else -(i + 1)
                k += 1
    status, k, _ = solve_least_distance(M, lo, hi, w, active, k)
    state[0], state[1], state[2] = k, t, n
    if status != SOLVED:
        state[0], state[1] = 0, -2
        return np.nan if status == INFEASIBLE else np.inf
    return us_ref[t, 0] + ws.g[0] + w[0] * ws.scale[0]
