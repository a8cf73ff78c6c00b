"""A torque-rate penalty for a plan: ½ W Σ_{t≥1} (u_t − u_{t−1})² added to a problem's tracking cost.

The OCP kernels are fixed at 4 states and 1 input, so the rate is handled here, outside them: Gauss–Newton
(the cost's Hessian, as the 'regularized' Newton) on the state augmented by the last input, z = (x, u_{t−1}),
with the input's increment v = u_t − u_{t−1} as the decision, started from a solution of the problem
without the penalty. The first command's step from rest (u_{−1} = 0) is not penalized; the problem's box
|u| ≤ u_max becomes a stiff quadratic penalty ½ ρ max(0, |u| − u_max)². Diagonal, constant Q and R only.

This is the one place with a Riccati sweep of its own (5 states): the shared solver of
:mod:`flexarm.ocp.lq` is compiled for the arm's 4. It is tested against a dense solve of the same
quadratic model (tests/test_rate.py). It serves the board plans, which are solved once.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from flexarm._kernels.dynamics import step


@njit(cache=True)
def _rollout(x0, xs, us, Kx, Ku, sig, gamma, p, dt, method, xs_new, us_new):
    """v_t = v̄_t + γσ_t + K_t (z⁺_t − z̄_t), u⁺_t = u⁺_{t−1} + v_t, x⁺_{t+1} = F(x⁺_t, u⁺_t); the first
    sample that blows up, or −1."""
    xs_new[0] = x0
    uprev_new, uprev = 0.0, 0.0
    out = np.empty(4)
    for t in range(us.shape[0]):
        v = (us[t] - uprev) + gamma * sig[t] + Kx[t] @ (xs_new[t] - xs[t]) + Ku[t] * (uprev_new - uprev)
        u = uprev_new + v
        us_new[t] = u
        step(xs_new[t], u, p, dt, method, out)
        xs_new[t + 1] = out
        if not np.isfinite(out).all():
            return t
        uprev, uprev_new = us[t], u
    return -1


@njit(cache=True)
def _cost(xs, us, xref, Q, R, QT, W, umax, rho):
    J = 0.0
    for t in range(us.shape[0]):
        e = xs[t] - xref[t]
        J += 0.5 * (e * Q * e).sum() + 0.5 * R * us[t] ** 2
        if t >= 1:
            J += 0.5 * W * (us[t] - us[t - 1]) ** 2
        o = abs(us[t]) - umax
        if o > 0:
            J += 0.5 * rho * o * o
    e = xs[us.shape[0]] - xref[us.shape[0]]
    return J + 0.5 * (e * QT * e).sum()


@njit(cache=True)
def _backward(xs, us, xref, As, Bs, Q, R, QT, W, umax, rho, Kx, Ku, sig):
    """The Riccati sweep on z = (x, u_{t−1}), v = u_t − u_{t−1}; Σ σ_t q_u,t (< 0 for a descent), or
    −inf if some Q_vv is not positive."""
    T1, n = us.shape[0], 5
    P, pv = np.zeros((n, n)), np.zeros(n)
    for i in range(4):
        P[i, i] = QT[i]
        pv[i] = QT[i] * (xs[T1, i] - xref[T1, i])
    dV = 0.0
    for t in range(T1 - 1, -1, -1):
        u = us[t]
        Wt = W if t >= 1 else 0.0
        Rt, ru = R, R * u
        o = abs(u) - umax
        if o > 0:
            Rt += rho
            ru += rho * o * np.sign(u)
        Hzz, hz = np.zeros((n, n)), np.zeros(n)
        for i in range(4):
            Hzz[i, i] = Q[i]
            hz[i] = Q[i] * (xs[t, i] - xref[t, i])
        Hzz[4, 4], hz[4] = Rt, ru
        Hvz = np.zeros(n)
        Hvz[4] = Rt
        hv = ru + Wt * (u - (us[t - 1] if t >= 1 else 0.0))
        Az, Bz = np.zeros((n, n)), np.zeros(n)
        Az[:4, :4] = As[t]
        Az[:4, 4] = Bs[t, :, 0]
        Bz[:4] = Bs[t, :, 0]
        Az[4, 4], Bz[4] = 1.0, 1.0
        PB = P @ Bz
        Qvv = Rt + Wt + Bz @ PB
        if not Qvv > 0:
            return -np.inf
        Qvz = Hvz + PB @ Az
        qv = hv + Bz @ pv
        k, Kz = -qv / Qvv, -Qvz / Qvv
        sig[t], Kx[t], Ku[t] = k, Kz[:4], Kz[4]
        dV += k * qv
        P = Hzz + Az.T @ P @ Az + np.outer(Qvz, Kz)
        P = 0.5 * (P + P.T)
        pv = hz + Az.T @ pv + Qvz * k
    return dV


def refine_rate(problem, xs, us, W: float, rho: float = 1e6, max_iter: int = 500, tol: float = 1e-10):
    """``problem``'s plan (xs, us) refined with the rate penalty of weight W [1/(N m)² per sample]: (xs (T, 4),
    us (T, 1), cost, iterations, status). Status 'converged' when Σ σ_t² < tol, 'line_search_failed' when no
    step length down to 1e-6 lowers the cost (round-off at the optimum), else 'max_iterations'."""
    Q, R, QT = problem.cost.Q, problem.cost.R, problem.cost.Q_T
    if Q.ndim != 2 or R.ndim != 2:
        raise ValueError("refine_rate takes constant weights")
    Q, QT, R = np.ascontiguousarray(np.diag(Q)), np.ascontiguousarray(np.diag(QT)), float(R[0, 0])
    if problem.reference.us.any():
        raise ValueError("refine_rate takes a reference with zero inputs")
    xref, umax = problem.reference.xs, problem.bound
    p, dt, method = problem.model.kernel_params
    xs = np.array(xs, float)
    us = np.array(us, float).reshape(-1)[: len(xs) - 1]
    T1 = len(us)
    Kx, Ku, sig = np.zeros((T1, 4)), np.zeros(T1), np.zeros(T1)
    xn, un = np.empty_like(xs), np.empty_like(us)
    J = _cost(xs, us, xref, Q, R, QT, W, umax, rho)
    status = "max_iterations"
    for it in range(max_iter):
        As, Bs = problem.model.linearize(xs, us[:, None])
        dV = _backward(xs, us, xref, As, Bs, Q, R, QT, W, umax, rho, Kx, Ku, sig)
        if not np.isfinite(dV):
            raise ValueError("refine_rate: the rate-penalized problem is not convex in the inputs here")
        if float(np.square(sig).sum()) < tol:
            status = "converged"
            break
        gamma = 1.0
        while gamma > 1e-6:
            if _rollout(xs[0], xs, us, Kx, Ku, sig, gamma, p, dt, method, xn, un) < 0:
                Jn = _cost(xn, un, xref, Q, R, QT, W, umax, rho)
                if Jn < J + 1e-4 * gamma * dV:
                    break
            gamma *= 0.5
        else:
            status = "line_search_failed"
            break
        xs, xn, us, un, J = xn, xs, un, us, Jn
    return xs.copy(), np.append(us, 0.0)[:, None], J, it, status
