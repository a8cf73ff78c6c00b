"""The planned recovery, compiled (:class:`flexarm.control.recovery.RecoveryNMPC` declares it; its module says
what it does): the Gauss-Newton step of a recovery plan, and the whole per-sample work of the NMPC with it,
the state machine of guess, solve, track and hand-over included."""
import numpy as np
from numba import njit

from flexarm import _kernels as _k
from flexarm._kernels.intrinsics import fma
from flexarm._kernels.nmpc import box_lq_step, first_window, nmpc_control, rollout_cost, whole_turns

E = 3
"""Samples of zero torque after a surprise, over which the 15 guesses are scored (five a call)."""
NONE, GUESS, SOLVE, TRACK = 0, 1, 2, 3
"""The recovery's phases (NONE: the NMPC runs)."""


@njit(cache=True)
def recovery_step(y, xw, uw, cost, ref, Q, R, QT, p, dt, method, u_max, mu, steps, K, A, B, q, r, sig, P, pv,
                  xt, ut, lo, hi):
    """One box-constrained Gauss-Newton step, damped by mu on R, of the plan (xw (N+1, 4), uw (N, 1)) from y,
    whose cost is ``cost``: the first of ``steps`` that lowers it replaces xw, uw (and K, the plan's gains).
    Returns the new cost (``cost`` if no step lowered it, or the LQ step was not convex)."""
    Kt = np.empty_like(K)
    if box_lq_step(xw, uw, ref, Q, R, QT, mu, p, dt, method, u_max, Kt, A, B, q, r, sig, P, pv, lo, hi) >= 0:
        return cost
    K[:] = Kt
    for a in steps:
        c = rollout_cost(y, xw, uw, sig, Kt, a, ref, Q, R, QT, p, dt, method, u_max, xt, ut)
        if c < cost:
            xw[:] = xt
            uw[:, 0] = ut[:, 0]
            return c
    return cost


@njit(cache=True)
def recovery_work(H, D):
    """The recovery's state and work arrays for arrival H and tracking from D (samples after a surprise;
    :class:`~flexarm.control.law.Recovery` checks E < D < H): (ints [phase, k0, the last call's sample],
    floats [mu, cost, best guess's cost], x_e, ref, x_d, turns, the best guess's inputs, a guess's inputs,
    its states, the committed inputs, the plan's states, inputs and gains, its step's work (A .. hi, as
    :func:`recovery_step` takes them), and zeros for open-loop rollouts)."""
    n, g = H - D, H - E
    return (np.zeros(3, np.int64), np.zeros(3), np.empty(4), np.empty(4), np.empty(4), np.empty(2),
            np.empty((g, 1)), np.empty((g, 1)), np.empty((g + 1, 4)), np.zeros(D),
            np.empty((n + 1, 4)), np.empty((n, 1)), np.zeros((n, 1, 4)),
            (np.empty((n, 4, 4)), np.empty((n, 4, 1)), np.empty((n, 4)), np.empty((n, 1)), np.empty((n, 1)),
             np.empty((n + 1, 4, 4)), np.empty((n + 1, 4)), np.empty((n + 1, 4)), np.empty((n, 1)), np.empty((n, 1)),
             np.empty((n, 1))),
            np.zeros((g + 1, 4)), np.zeros((g, 1)), np.zeros((g, 1, 4)), np.empty((g, 1)))


@njit(cache=True)
def _predict(x, u, n, p, dt, method, out):
    """The nominal model n samples on from x under u, into out (4,)."""
    out[:] = x
    for _ in range(n):
        out[0], out[1], out[2], out[3] = _k.step_scalar(out[0], out[1], out[2], out[3], u, p, dt, method)


@njit(cache=True)
def _cost_to(x0, us, ref, Q, R, QT, p, dt, method, u_max, xs, rw):
    """The recovery cost of the inputs us (n, 1) from x0, open loop; its states into xs (n+1, 4)."""
    n = us.shape[0]
    zx, zs, zK, scratch = rw[14], rw[15], rw[16], rw[17]
    return rollout_cost(x0, zx[:n + 1], us, zs[:n], zK[:n], 0.0, ref, Q, R, QT, p, dt, method, u_max, xs,
                        scratch[:n])


@njit(cache=True)
def _improve(x0, s, cost, steps_n, ref, Q, R, QT, p, dt, method, u_max, rsteps, rw):
    """``steps_n`` damped Gauss-Newton steps of the plan from its stage s on, from x0; its cost, the damping
    updated (a third after a step that lowered the cost, else tenfold up to 1e6)."""
    fl, xw, uw, K, work = rw[1], rw[10], rw[11], rw[12], rw[13]
    n = uw.shape[0] - s
    A, B, q, r, sig, P, pv, xt, ut, lo, hi = work
    for _ in range(steps_n):
        before = cost
        cost = recovery_step(x0, xw[s:], uw[s:], cost, ref, Q, R, QT, p, dt, method, u_max, fl[0], rsteps, K[s:],
                             A[:n], B[:n], q[:n], r[:n], sig[:n], P[:n + 1], pv[:n + 1], xt[:n + 1], ut[:n], lo[:n],
                             hi[:n])
        fl[0] = fl[0] / 3 if cost < before else min(fl[0] * 10, 1e6)
    return cost


@njit(cache=True)
def recovery_control(y, k, first, plan_xs, plan_us, plan_K, K_top, m, upright, Q, R, QT, p, dt, method, u_max, steps,
                     first_lower, iterations, xw, uw, Kw, w, recovery, rw):
    """The torque at sample k from the measured y: the NMPC's (:func:`nmpc_control`'s arguments up to ``w``)
    with the planned recovery ``recovery`` = (threshold, H, D, handover, Qr, Rr, QTr, mu0, rsteps, solve_steps,
    track_steps); rw: :func:`recovery_work`. A threshold of inf is the NMPC alone."""
    threshold, H, D, handover, Qr, Rr, QTr, mu0, rsteps, solve_steps, track_steps = recovery
    st, fl, x_e, ref, x_d, turns, best_us, g_us, g_xs, committed, pxw, puw, pK = rw[:13]
    first_window(y, first, plan_xs, plan_us, plan_K, K_top, upright, xw, uw, Kw)
    if st[0] != NONE and k != st[2] + 1:  # samples skipped (a harness's pause): the phases count every one
        st[0] = NONE
    st[2] = k
    if st[0] == NONE:
        off = 0.0
        for i in range(2):  # the angles: the velocities carry the board's measurement noise, the angles do not
            off = max(off, abs(y[i] - xw[0, i]))
        if off > threshold:  # a surprise: the guesses are scored from where the arm will be at E
            st[0], st[1] = GUESS, k
            _predict(y, 0.0, E, p, dt, method, x_e)
            turns[0], turns[1] = np.round((y[0] - np.pi) / (2 * np.pi)), np.round(y[1] / (2 * np.pi))
            fl[2] = np.nan  # no guess yet: the first is kept whatever its cost
    j = k - st[1]
    if st[0] == GUESS:
        n = H - E
        turn = (0, -1, 1)[j]
        g_ref = np.array([np.pi + 2 * np.pi * (turns[0] + turn), 2 * np.pi * turns[1], 0.0, 0.0])
        for a, b in ((0, 0), (1, 1), (-1, -1), (1, -1), (-1, 1)):
            g_us[:n // 2], g_us[n // 2:] = a * u_max, b * u_max
            c = _cost_to(x_e, g_us, g_ref, Qr, Rr, QTr, p, dt, method, u_max, g_xs, rw)
            if not c >= fl[2]:  # the first of the lowest, as min() over the guesses in order
                fl[2] = c
                best_us[:] = g_us
                ref[:] = g_ref
                x_d[:] = g_xs[D - E]
        if j == E - 1:  # commit: the best guess's inputs up to D are applied, its rest from x_d is the plan
            committed[:E] = 0.0
            committed[E:D] = best_us[:D - E, 0]
            puw[:] = best_us[D - E:]
            pK[:] = 0.0
            fl[0] = mu0
            fl[1] = _cost_to(x_d, puw, ref, Qr, Rr, QTr, p, dt, method, u_max, pxw, rw)
            st[0] = SOLVE
        return 0.0
    if st[0] == SOLVE:
        fl[1] = _improve(x_d, 0, fl[1], solve_steps, ref, Qr, Rr, QTr, p, dt, method, u_max, rsteps, rw)
        if j == D - 1:
            st[0] = TRACK
        return committed[j]
    if st[0] == TRACK:
        s, n = j - D, puw.shape[0]
        if s < n - handover:
            dx = np.empty(4)
            for i in range(4):
                dx[i] = y[i] - pxw[s, i]
            for i in range(2):
                dx[i] -= whole_turns(dx[i])
            # K dx fused as numpy's dot of four computed it when this ran in Python (the rows pinned then hold)
            dot = pK[s, 0, 0] * dx[0]
            for i in range(1, 4):
                dot = fma(pK[s, 0, i], dx[i], dot)
            u = min(max(puw[s, 0] + dot, -u_max), u_max)
            x1 = np.empty(4)  # the rest re-solved from where the arm will be at the next sample
            _predict(y, u, 1, p, dt, method, x1)
            for i in range(2):
                x1[i] -= whole_turns(y[i] - pxw[s, i])
            c = _cost_to(x1, puw[s + 1:], ref, Qr, Rr, QTr, p, dt, method, u_max, pxw[s + 1:], rw)
            _improve(x1, s + 1, c, track_steps, ref, Qr, Rr, QTr, p, dt, method, u_max, rsteps, rw)
            return u
        # hand over: the NMPC's window is the plan's rest, a stage every m samples of it, then the top at rest
        st[0] = NONE
        N = uw.shape[0]
        for i in range(N + 1):
            on_plan = s + i * m < n and i < N
            xw[i] = pxw[s + i * m] if on_plan else ref
            if i < N:
                uw[i, 0] = puw[s + i * m, 0] if on_plan else 0.0
                Kw[i] = pK[s + i * m] if on_plan else K_top
    return nmpc_control(y, first, plan_xs, plan_us, plan_K, K_top, m, upright, Q, R, QT, p, dt, method, u_max, steps,
                        first_lower, iterations, xw, uw, Kw, w)
