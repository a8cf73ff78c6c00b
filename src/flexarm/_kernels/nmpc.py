"""The NMPC's compiled real-time iteration (:class:`flexarm.control.nmpc.SwingUpNMPC` calls it): the closed-loop
rollout and its cost, the box-constrained Riccati step along the window, the line search and the shift.
"""
import numpy as np
from numba import njit

from flexarm import _kernels as _k
from flexarm._kernels.dynamics import coulomb_free
from flexarm._kernels.layout import RK4
from flexarm._kernels.trajectories import rk4_linearize_smooth


@njit(cache=True)
def rollout_cost(y, xw, uw, sig, K, alpha, ref, Q, R, QT, p, dt, method, u_max, xs, us):
    """Closed-loop rollout from y under u_s = clip(uw_s + α σ_s + K_s (x_s − xw_s)) into xs, us; its cost."""
    N = uw.shape[0]
    xs[0] = y
    cost = 0.0
    for s in range(N):
        v = uw[s, 0] + alpha * sig[s, 0]
        for j in range(4):
            v += K[s, 0, j] * (xs[s, j] - xw[s, j])
        v = min(max(v, -u_max), u_max)
        us[s, 0] = v
        for i in range(4):
            e = xs[s, i] - ref[i]
            cost += 0.5 * Q[i] * e * e
        cost += 0.5 * R * v * v
        a1, a2, a3, a4 = _k.step_scalar(xs[s, 0], xs[s, 1], xs[s, 2], xs[s, 3], v, p, dt, method)
        xs[s + 1, 0], xs[s + 1, 1], xs[s + 1, 2], xs[s + 1, 3] = a1, a2, a3, a4
    for i in range(4):
        e = xs[N, i] - ref[i]
        cost += 0.5 * QT[i] * e * e
    if not np.isfinite(cost):
        return np.inf
    return cost


@njit(cache=True)
def box_lq_step(xs, us, ref, Q, R, QT, mu, p, dt, method, u_max, K, A, B, q, r, sig, P, pv, lo, hi):
    """The box-constrained Riccati step along the window (xs (N+1, 4), us (N, 1)) towards ref, for the cost
    of diagonals Q, QT and weight R (its curvature damped by mu): gains into K, feed-forward into sig.
    Returns lq_backward's first non-convex stage, or −1."""
    N = us.shape[0]
    # the step's exact Jacobians (an O(dt²) stand-in lost a fifth of the global board's uptime at the speeds
    # a reset leaves), fused for RK4 without Coulomb friction
    if method == RK4 and coulomb_free(p):
        rk4_linearize_smooth(xs, us, p, dt, A, B)
    else:
        _k.linearize_into(xs, us, p, dt, method, A, B)
    for s in range(N):
        for i in range(4):
            q[s, i] = Q[i] * (xs[s, i] - ref[i])
        r[s, 0] = R * us[s, 0]
        lo[s, 0], hi[s, 0] = -u_max - us[s, 0], u_max - us[s, 0]
    Qm, Rm, QTm = np.zeros((1, 4, 4)), np.full((1, 1, 1), R + mu), np.zeros((4, 4))
    qT = np.empty(4)
    for i in range(4):
        Qm[0, i, i], QTm[i, i], qT[i] = Q[i], QT[i], QT[i] * (xs[N, i] - ref[i])
    return _k.lq_backward(A, B, Qm, Rm, np.zeros((1, 1, 4)), q, r, np.zeros((1, 4)), QTm, qT, K, sig, P, pv, lo, hi)


@njit(cache=True)
def nmpc_iteration(y, xw, uw, Kw, ref, Q, R, QT, p, dt, method, u_max, steps, xs, us, K, A, B, q, r, sig, P, pv,
                   xt, ut, lo, hi, zero, first_lower=False):
    """One real-time iteration on the window (xw (N+1, 4), uw (N, 1), Kw (N, 1, 4)) from the measured y.
    Writes the new window into xs, us, K and returns its cost. Q, QT: diagonals (4,); R: scalar; the rest
    are work arrays of the window's sizes (zero: (N, 1) zeros). The line search keeps the best of the
    step lengths, or with ``first_lower`` the first that lowers the cost (fewer rollouts)."""
    best = rollout_cost(y, xw, uw, zero, Kw, 0.0, ref, Q, R, QT, p, dt, method, u_max, xs, us)
    bad = box_lq_step(xs, us, ref, Q, R, QT, 0.0, p, dt, method, u_max, K, A, B, q, r, sig, P, pv, lo, hi)
    if bad >= 0:  # not convex here: keep the previous policy along the rollout
        K[:] = Kw
        return best
    # the step lengths, around the rollout just made (α = 0 would reproduce it: its cost is ``best``)
    xw[:] = xs
    uw[:, 0] = us[:, 0]
    for a in steps:
        c = rollout_cost(y, xw, uw, sig, K, a, ref, Q, R, QT, p, dt, method, u_max, xt, ut)
        if c < best:
            best = c
            xs[:] = xt
            us[:, 0] = ut[:, 0]
            if first_lower:
                break
    return best


@njit(cache=True)
def shift_window(xs, us, K, K_top, ref, xw, uw, Kw):
    """The next sample's window: the new one moved on by one sample, its last stage holding the top."""
    N = us.shape[0]
    xw[:N] = xs[1:]
    xw[N] = ref
    uw[:N - 1] = us[1:]
    uw[N - 1] = 0.0
    Kw[:N - 1] = K[1:]
    Kw[N - 1] = K_top


@njit(cache=True)
def window_from_plan(plan_xs, plan_us, plan_K, K_top, k, m, upright, xw, uw, Kw):
    """The plan's window of N stages of m samples each from sample k into xw, uw, Kw (the plan at samples
    k, k + m, ...); past the plan's end (T = len(plan_K) stages), upright at rest under the top LQR K_top
    (1, 4)."""
    T, N = plan_K.shape[0], uw.shape[0]
    for s in range(N + 1):
        xw[s] = plan_xs[k + s * m] if k + s * m < T else upright
    for s in range(N):
        if k + s * m < T:
            uw[s, 0], Kw[s] = plan_us[k + s * m, 0], plan_K[k + s * m]
        else:
            uw[s, 0], Kw[s] = 0.0, K_top


@njit(cache=True)
def shift_fraction(xs, us, K, K_top, ref, f, xw, uw, Kw):
    """The next sample's window when a stage lasts 1/f samples: the new window moved on by the fraction f
    of a stage, each node interpolated linearly between its neighbours (past the last: the top at rest,
    no torque, the top's LQR)."""
    N = us.shape[0]
    for s in range(N):
        nxt_u = us[s + 1, 0] if s + 1 < N else 0.0
        uw[s, 0] = (1.0 - f) * us[s, 0] + f * nxt_u
        for i in range(4):
            xw[s, i] = (1.0 - f) * xs[s, i] + f * xs[s + 1, i]
            nxt_k = K[s + 1, 0, i] if s + 1 < N else K_top[0, i]
            Kw[s, 0, i] = (1.0 - f) * K[s, 0, i] + f * nxt_k
    for i in range(4):
        xw[N, i] = (1.0 - f) * xs[N, i] + f * ref[i]


@njit(cache=True)
def whole_turns(d):
    """The whole turns in the angle d [rad], as an angle: 2π round(d / 2π) (halves to even)."""
    return 2 * np.pi * np.round(d / (2 * np.pi))


@njit(cache=True)
def first_window(y, first, plan_xs, plan_us, plan_K, K_top, upright, xw, uw, Kw):
    """On a run's first call (``first[0]``, cleared here): keep the plan's window only if the arm starts where
    the plan does (within 0.1 in every coordinate), else the top's (upright at rest under the top's LQR)."""
    if first[0]:
        first[0] = False
        far = 0.0
        for i in range(4):
            far = max(far, abs(y[i] - plan_xs[0, i]))
        if far > 0.1:
            window_from_plan(plan_xs, plan_us, plan_K, K_top, plan_K.shape[0], 1, upright, xw, uw, Kw)


@njit(cache=True)
def hold_top(y, plan_xs, plan_us, plan_K, K_top, ref, u_max, xw, uw, Kw):
    """When every rollout of the window diverged (a long stage at the speeds a reset can leave; its torques would
    turn NaN as it shifts): the window starts again from the top's, at rest under the top's LQR, whose clipped
    torque at y is returned (0 if y is not finite)."""
    window_from_plan(plan_xs, plan_us, plan_K, K_top, plan_K.shape[0], 1, ref, xw, uw, Kw)
    u = 0.0
    for j in range(4):
        u += K_top[0, j] * (y[j] - ref[j])
    return min(max(u, -u_max), u_max) if np.isfinite(u) else 0.0


@njit(cache=True)
def nmpc_work(N):
    """The work arrays of :func:`nmpc_iteration` for a window of N stages, in its order (xs .. zero)."""
    return (np.empty((N + 1, 4)), np.empty((N, 1)), np.empty((N, 1, 4)), np.empty((N, 4, 4)), np.empty((N, 4, 1)),
            np.empty((N, 4)), np.empty((N, 1)), np.empty((N, 1)), np.empty((N + 1, 4, 4)), np.empty((N + 1, 4)),
            np.empty((N + 1, 4)), np.empty((N, 1)), np.empty((N, 1)), np.empty((N, 1)), np.zeros((N, 1)))


@njit(cache=True)
def nmpc_control(y, first, plan_xs, plan_us, plan_K, K_top, m, upright, Q, R, QT, p, dt, method, u_max, steps,
                 first_lower, iterations, xw, uw, Kw, w):
    """The NMPC's whole work at one sample from the measured y, its window's stages m samples of dt each:
    on a run's first call the window is chosen (:func:`first_window`); the window's angles are moved into the turn the arm is in, one
    real-time iteration is taken towards the nearest upright at rest (``iterations`` of them, each from the
    last one's window), and the window is shifted by one sample (or, when every rollout diverged, started again
    from the top's: :func:`hold_top`). Returns the torque. ``w``:
    :func:`nmpc_work`; ``first_lower``: :func:`nmpc_iteration`'s."""
    first_window(y, first, plan_xs, plan_us, plan_K, K_top, upright, xw, uw, Kw)
    turn0, turn1 = whole_turns(y[0] - xw[0, 0]), whole_turns(y[1] - xw[0, 1])
    for s in range(xw.shape[0]):
        xw[s, 0] += turn0
        xw[s, 1] += turn1
    ref = np.array([np.pi + whole_turns(y[0] - np.pi), whole_turns(y[1]), 0.0, 0.0])
    xs, us, K = w[0], w[1], w[2]
    cost = 0.0
    for it in range(iterations):
        if it > 0:  # the next iteration starts from the window the last one made
            xw[:] = xs
            uw[:] = us
            Kw[:] = K
        cost = nmpc_iteration(y, xw, uw, Kw, ref, Q, R, QT, p, dt * m, method, u_max, steps, xs, us, K, w[3], w[4],
                              w[5], w[6], w[7], w[8], w[9], w[10], w[11], w[12], w[13], w[14], first_lower)
    if not np.isfinite(cost):
        return hold_top(y, plan_xs, plan_us, plan_K, K_top, ref, u_max, xw, uw, Kw)
    if m == 1:
        shift_window(xs, us, K, K_top, ref, xw, uw, Kw)
    else:
        shift_fraction(xs, us, K, K_top, ref, 1.0 / m, xw, uw, Kw)
    return us[0, 0]
