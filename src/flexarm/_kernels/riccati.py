"""The LQ sweeps of the Newton step and of the MPC: the difference Riccati recursion backward and the
affine policy's rollout forward, written for this plant's sizes (n = 4 states, one input).
"""
import numpy as np
from numba import njit

from flexarm._kernels.layout import FAST, NU, NX, NZ, stage


@njit(**FAST)
def lq_backward(A, B, Q, R, S, q, r, c, QT, qT, K, sig, P, pv, lo, hi, Fzz=None):
    """Difference Riccati sweep of the affine LQ problem (see ``lq.py`` for the maths).

    Shapes: A (N,n,n), B (N,n,1), Q (N,n,n), R (N,1,1), S (N,1,n), q (N,n), r (N,1), c (N,n),
    QT (n,n), qT (n,); writes K (N,1,n), sig (N,1), P (N+1,n,n), pv (N+1,n). Q, R, S and c may have
    a leading dimension of 1, meaning constant. Returns -1, or the stage t at which
    Q_uu,t = R + BᵀPB (+ the curvature's uu entry) is not positive.

    Fzz (N,n,n+1,n+1), optional: the dynamics' second derivatives ∂²F_i/∂z², z = (x, u). Stage t's
    Hessian [[Q, Sᵀ], [S, R]] then gets Σ_i p_{t+1,i} Fzz[t, i], weighted by the value function's
    gradient from the stage after, as DDP does. Without it (None) numba prunes those branches at compile
    time: the plain sweep does the same arithmetic as before the option existed, to the bit.

    lo, hi (N or 1, 1) box the feed-forward, lo_t ≤ σ_t ≤ hi_t (±inf: none), as control-limited DDP
    does: a clamped σ_t gets K_t = 0 (the input sits on its bound whatever Δx), and the cost-to-go is
    that of the clamped policy, P = Q_xx, p = q_x + Q_uxᵀ σ.

    Written for this plant's sizes: n = NX = 4 is a compile-time constant (the loops unroll) and the
    single input makes Q_uu a scalar; no array views are taken inside the loop. About 3× faster than
    the same sweep with run-time sizes and a Cholesky solve.
    """
    N, n = B.shape[0], NX
    P[N] = QT
    pv[N] = qT
    PA = np.empty((n, n))
    PB = np.empty(n)
    pc = np.empty(n)
    Qux = np.empty(n)
    if Fzz is not None:
        H = np.empty((NZ, NZ))
    for t in range(N - 1, -1, -1):
        tq, tr, ts, tc = stage(Q, t), stage(R, t), stage(S, t), stage(c, t)
        if Fzz is not None:  # p_{t+1}, not the open-loop co-state: the closed-loop sweep keeps it bounded
            for j in range(NZ):
                for l in range(j, NZ):
                    acc = 0.0
                    for i in range(n):
                        acc += pv[t + 1, i] * Fzz[t, i, j, l]
                    H[j, l] = acc
        for i in range(n):
            acc_c = pv[t + 1, i]
            acc_b = 0.0
            for l in range(n):
                acc_c += P[t + 1, i, l] * c[tc, l]
                acc_b += P[t + 1, i, l] * B[t, l, 0]
            pc[i] = acc_c
            PB[i] = acc_b
            for j in range(n):
                acc = 0.0
                for l in range(n):
                    acc += P[t + 1, i, l] * A[t, l, j]
                PA[i, j] = acc
        quu = R[tr, 0, 0]
        if Fzz is not None:
            quu += H[NX, NX]
        qu = r[t, 0]
        for l in range(n):
            quu += B[t, l, 0] * PB[l]
            qu += B[t, l, 0] * pc[l]
        if not quu > 0.0:
            return t
        inv = 1.0 / quu
        for j in range(n):
            acc = S[ts, 0, j]
            if Fzz is not None:
                acc += H[j, NX]
            for l in range(n):
                acc += B[t, l, 0] * PA[l, j]
            Qux[j] = acc
            K[t, 0, j] = -inv * acc
        s_free = -inv * qu
        tb = stage(lo, t)
        s_box = min(max(s_free, lo[tb, 0]), hi[tb, 0])
        sig[t, 0] = s_box
        if s_box != s_free:
            for j in range(n):
                K[t, 0, j] = 0.0
        # P = Q + AᵀPA + Quxᵀ K, p = q + Aᵀ(p + Pc) + Quxᵀ σ; the upper triangle, mirrored.
        for i in range(n):
            acc = q[t, i] + Qux[i] * sig[t, 0]
            for l in range(n):
                acc += A[t, l, i] * pc[l]
            pv[t, i] = acc
            for j in range(i, n):
                qxx = Q[tq, i, j]
                if Fzz is not None:
                    qxx += H[i, j]
                acc = qxx + Qux[i] * K[t, 0, j]
                for l in range(n):
                    acc += A[t, l, i] * PA[l, j]
                P[t, i, j] = acc
                P[t, j, i] = acc
    return -1


@njit(**FAST)
def lq_forward(A, B, c, K, sig, dx0, dx, du):
    """Δu_t = K_t Δx_t + σ_t, Δx_{t+1} = A_t Δx_t + B_t Δu_t + c_t from Δx_0 = dx0 (sizes as lq_backward)."""
    N, n, m = B.shape[0], NX, NU
    dx[0] = dx0
    for t in range(N):
        tc = stage(c, t)
        for i in range(m):
            acc = sig[t, i]
            for j in range(n):
                acc += K[t, i, j] * dx[t, j]
            du[t, i] = acc
        for i in range(n):
            acc = c[tc, i]
            for j in range(n):
                acc += A[t, i, j] * dx[t, j]
            for j in range(m):
                acc += B[t, i, j] * du[t, j]
            dx[t + 1, i] = acc
