"""The tracking cost of docs/problems.md, its gradients, and the linear cost of an LQ step (the Armijo
slope), as compiled loops over the horizon.
"""
import numpy as np
from numba import njit

from flexarm._kernels.layout import FAST, NU, NX, stage


@njit(**FAST)
def tracking_cost(xs, us, xs_ref, us_ref, Qs, Rs, QT, vmax, rho):
    """J = Σ_{t<T-1} ½‖x_t − x̄_t‖²_Q + ½‖u_t − ū_t‖²_R + ½‖x_{T-1} − x̄_{T-1}‖²_{Q_T} (docs/problems.md),
    plus the soft velocity bound Σ_t Σ_{i=3,4} ½ρ max(0, |x_t,i| − vmax)² (vmax = inf: none).
    Qs (T-1 or 1, n, n) and Rs (T-1 or 1, 1, 1): a leading dimension of 1 means constant."""
    T, n = xs.shape[0], NX
    J = 0.0
    for t in range(T - 1):  # serial: threads saved ~0.1 ms but stalled for ms on a busy 2-core machine
        tq, tr = stage(Qs, t), stage(Rs, t)
        du = us[t, 0] - us_ref[t, 0]
        acc = Rs[tr, 0, 0] * du * du
        for i in range(n):
            dxi = xs[t, i] - xs_ref[t, i]
            for j in range(n):
                acc += dxi * Qs[tq, i, j] * (xs[t, j] - xs_ref[t, j])
        for i in range(2, 4):
            over = abs(xs[t, i]) - vmax
            if over > 0.0:
                acc += rho * over * over
        J += 0.5 * acc
    for i in range(n):
        for j in range(n):
            J += 0.5 * (xs[T - 1, i] - xs_ref[T - 1, i]) * QT[i, j] * (xs[T - 1, j] - xs_ref[T - 1, j])
    for i in range(2, 4):
        over = abs(xs[T - 1, i]) - vmax
        if over > 0.0:
            J += 0.5 * rho * over * over
    return J


@njit(**FAST)
def tracking_gradients(xs, us, xs_ref, us_ref, Qs, Rs, QT, vmax, rho):
    """q_t = Q_t (x_t − x̄_t), r_t = R_t (u_t − ū_t) for t < T-1, q_T = Q_T (x_{T-1} − x̄_{T-1}), each q
    with the soft velocity bound's ρ (|x_i| − vmax) sign(x_i) where it is active."""
    T, n, m = xs.shape[0], NX, NU
    q, r, qT = np.empty((T - 1, n)), np.empty((T - 1, m)), np.empty(n)
    for t in range(T - 1):
        tq, tr = stage(Qs, t), stage(Rs, t)
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += Qs[tq, i, j] * (xs[t, j] - xs_ref[t, j])
            q[t, i] = acc + _bound_slope(xs[t, i], vmax, rho) * (i >= 2)
        for i in range(m):
            acc = 0.0
            for j in range(m):
                acc += Rs[tr, i, j] * (us[t, j] - us_ref[t, j])
            r[t, i] = acc
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += QT[i, j] * (xs[T - 1, j] - xs_ref[T - 1, j])
        qT[i] = acc + _bound_slope(xs[T - 1, i], vmax, rho) * (i >= 2)
    return q, r, qT


@njit(cache=True)
def _bound_slope(v, vmax, rho):
    over = abs(v) - vmax
    return rho * over * np.sign(v) if over > 0.0 else 0.0


@njit(**FAST)
def linear_cost(q, r, qT, dxs, dus):
    """Σ q_tᵀΔx_t + r_tᵀΔu_t + q_Tᵀ Δx_N of an LQ solution (Newton's Armijo slope), without temporaries."""
    N, n = dus.shape[0], NX
    slope = 0.0
    for t in range(N):
        for i in range(n):
            slope += q[t, i] * dxs[t, i]
        slope += r[t, 0] * dus[t, 0]
    for i in range(n):
        slope += qT[i] * dxs[N, i]
    return slope
