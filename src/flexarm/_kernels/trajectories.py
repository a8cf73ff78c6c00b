"""Kernels over a horizon: rollouts (open and closed loop), linearizations and the dynamics' curvature
along a trajectory. Each is a compiled loop over time of the one-state kernels in ``dynamics``.
"""
import numpy as np
from numba import njit

from flexarm._kernels.dynamics import coulomb_free, euler_jac, step_by, step_hess, step_jac, step_scalar
from flexarm._kernels.layout import EULER, FAST, NU, NX, NZ, weights_at
from flexarm.physics._generated import accel_and_jac_smooth, accel_jac, accel_jac_smooth


@njit(cache=True)
def rollout(x0, us, p, dt, method):
    """Open-loop rollout: us (N, 1) from x0 (4,) gives xs (N+1, 4)."""
    # the loop compiled for the arm's terms and its integrator: no branch inside it
    if method == EULER:
        return _rollout(x0, us, p, dt, None, None) if coulomb_free(p) else _rollout(x0, us, p, dt, None, (0.0, 0.0))
    return _rollout(x0, us, p, dt, True, None) if coulomb_free(p) else _rollout(x0, us, p, dt, True, (0.0, 0.0))


@njit(cache=True)
def _rollout(x0, us, p, dt, rk4, w):
    N = us.shape[0]
    xs = np.empty((N + 1, NX))
    x1, x2, x3, x4 = x0[0], x0[1], x0[2], x0[3]
    xs[0] = x0
    for t in range(N):
        x1, x2, x3, x4 = step_by(x1, x2, x3, x4, us[t, 0], p, dt, rk4, w)
        xs[t + 1, 0], xs[t + 1, 1], xs[t + 1, 2], xs[t + 1, 3] = x1, x2, x3, x4
    return xs


@njit(cache=True)
def linearize(xs, us, p, dt, method):
    """A_t, B_t at (xs[t], us[t]) for t < N = len(us): As (N, 4, 4), Bs (N, 4, 1)."""
    N = us.shape[0]
    As = np.empty((N, NX, NX))
    Bs = np.empty((N, NX, NU))
    linearize_into(xs, us, p, dt, method, As, Bs)
    return As, Bs


@njit(**FAST)
def linearize_into(xs, us, p, dt, method, As, Bs):
    """``linearize`` writing into preallocated As, Bs (reused across Newton iterations: fresh large
    arrays cost page faults on every call). Serial on purpose: two threads halved it on a quiet
    machine (0.4 against 0.8 ms at T = 20000) but stalled to 3 ms when this 2-core VM was busy."""
    N = us.shape[0]
    if method == EULER:  # Euler needs no scratch; the loop is compiled for the arm's terms
        if coulomb_free(p):
            _euler_linearize(xs, us, p, dt, As, Bs, None)
        else:
            _euler_linearize(xs, us, p, dt, As, Bs, (0.0, 0.0))
        return
    buf = np.zeros((7, NX, NZ))
    for t in range(N):
        step_jac(xs[t], us[t, 0], p, dt, method, As[t], Bs[t], buf)


@njit(cache=True)
def _euler_linearize(xs, us, p, dt, As, Bs, coulomb):
    """The Euler loop of ``linearize_into``; coulomb None (pruned at compile time) takes the Jacobian
    without Coulomb friction's arctans, a tuple the full one."""
    for t in range(us.shape[0]):
        if coulomb is None:
            j = accel_jac_smooth(xs[t, 0], xs[t, 1], xs[t, 2], xs[t, 3], us[t, 0], p)
        else:
            j = accel_jac(xs[t, 0], xs[t, 1], xs[t, 2], xs[t, 3], us[t, 0], p)
        a, b = euler_jac(j, dt)
        for i in range(NX):
            As[t, i, 0], As[t, i, 1], As[t, i, 2], As[t, i, 3] = a[i]
            Bs[t, i, 0] = b[i]


@njit(cache=True)
def step_hessians_into(xs, us, p, dt, method, out):
    """∂²F/∂z² at (xs[t], us[t]) for t < N = len(us) into out (N, 4, 5, 5): the exact Newton's
    dynamics curvature, which its Riccati sweep weights stage by stage."""
    for t in range(us.shape[0]):
        step_hess(xs[t], us[t, 0], p, dt, method, out[t])


@njit(cache=True)
def weighted_hessians(xs, us, lams, p, dt, method):
    """H_t = Σ_i λ_{t+1,i} ∂²F_i/∂z² (z = (x, u)) for t < N = len(us): (N, 5, 5)."""
    N = us.shape[0]
    out = np.zeros((N, NZ, NZ))
    Ht = np.empty((NX, NZ, NZ))
    for t in range(N):
        step_hess(xs[t], us[t, 0], p, dt, method, Ht)
        for i in range(NX):
            li = lams[t + 1, i]
            for j in range(NZ):
                for l in range(NZ):
                    out[t, j, l] += li * Ht[i, j, l]
    return out


@njit(cache=True)
def closed_loop_rollout(xs, us, K, sigma, gamma, p, dt, method, xs_new, us_new, u_max):
    """The Newton update u⁺_t = clip(u_t + γσ_t + K_t(x⁺_t − x_t), ±u_max), x⁺_{t+1} = F(x⁺_t, u⁺_t),
    from x⁺_0 = x_0 (u_max = inf: no bound). Also TV-LQR tracking with γ = 0 (xs, us the reference).
    Writes xs_new (T, 4) and us_new (T-1, 1); returns the first sample whose state is not finite, or -1.
    """
    if coulomb_free(p):
        return _closed_loop(xs, us, K, sigma, gamma, p, dt, method, xs_new, us_new, u_max, None)
    return _closed_loop(xs, us, K, sigma, gamma, p, dt, method, xs_new, us_new, u_max, (0.0, 0.0))


@njit(cache=True)
def _closed_loop(xs, us, K, sigma, gamma, p, dt, method, xs_new, us_new, u_max, w):
    N = us.shape[0]
    x1, x2, x3, x4 = xs[0, 0], xs[0, 1], xs[0, 2], xs[0, 3]
    xs_new[0] = xs[0]
    for t in range(N):
        v = (us[t, 0] + gamma * sigma[t, 0] + K[t, 0, 0] * (x1 - xs[t, 0]) + K[t, 0, 1] * (x2 - xs[t, 1])
             + K[t, 0, 2] * (x3 - xs[t, 2]) + K[t, 0, 3] * (x4 - xs[t, 3]))
        v = min(max(v, -u_max), u_max)
        us_new[t, 0] = v
        x1, x2, x3, x4 = step_scalar(x1, x2, x3, x4, v, p, dt, method, w)
        xs_new[t + 1, 0], xs_new[t + 1, 1], xs_new[t + 1, 2], xs_new[t + 1, 3] = x1, x2, x3, x4
        if not np.isfinite(x1 + x2 + x3 + x4):
            xs_new[t + 2:] = np.nan
            us_new[t + 1:] = np.nan
            return t + 1
    return -1


@njit(cache=True)
def linear_closed_loop_rollout(A, B, xs, us, K, sigma, gamma, xs_new, us_new, u_max):
    """``closed_loop_rollout`` for a linear model x⁺ = A x + B u (A (n, n), B (n, 1))."""
    N, n = us.shape[0], xs.shape[1]
    xs_new[0] = xs[0]
    for t in range(N):
        v = us[t, 0] + gamma * sigma[t, 0]
        for j in range(n):
            v += K[t, 0, j] * (xs_new[t, j] - xs[t, j])
        v = min(max(v, -u_max), u_max)
        us_new[t, 0] = v
        for i in range(n):
            acc = B[i, 0] * v
            for j in range(n):
                acc += A[i, j] * xs_new[t, j]
            xs_new[t + 1, i] = acc
    return -1


@njit(**FAST)
def closed_loop_cost(xs, us, K, sigma, gamma, p, dt, method, xs_new, us_new, u_max, xs_ref, us_ref, Qs, Rs, QT,
                     vmax, rho):
    """``closed_loop_rollout`` and the ``tracking_cost`` of the new trajectory in one walk: each stage's
    cost is added as its state and input are made. Returns (the first sample whose state is not finite
    or -1, J: inf after a blow-up)."""
    args = (xs, us, K, sigma, gamma, p, dt, xs_new, us_new, u_max, xs_ref, us_ref, Qs, Rs, QT, vmax, rho)
    if method == EULER:  # compiled for the integrator and the arm's terms, as _rollout
        return _closed_loop_cost(*args, None, None) if coulomb_free(p) else _closed_loop_cost(*args, None, (0.0, 0.0))
    return _closed_loop_cost(*args, True, None) if coulomb_free(p) else _closed_loop_cost(*args, True, (0.0, 0.0))


@njit(**FAST)
def _closed_loop_cost(xs, us, K, sigma, gamma, p, dt, xs_new, us_new, u_max, xs_ref, us_ref, Qs, Rs, QT,
                      vmax, rho, rk4, w):
    N = us.shape[0]
    x1, x2, x3, x4 = xs[0, 0], xs[0, 1], xs[0, 2], xs[0, 3]
    xs_new[0] = xs[0]
    J = 0.0
    varying = Qs.shape[0] > 1 or Rs.shape[0] > 1
    (g00, g01, g02, g03), (g10, g11, g12, g13), (g20, g21, g22, g23), (g30, g31, g32, g33), rr = weights_at(Qs, Rs, 0)
    for t in range(N):
        v = (us[t, 0] + gamma * sigma[t, 0] + K[t, 0, 0] * (x1 - xs[t, 0]) + K[t, 0, 1] * (x2 - xs[t, 1])
             + K[t, 0, 2] * (x3 - xs[t, 2]) + K[t, 0, 3] * (x4 - xs[t, 3]))
        v = min(max(v, -u_max), u_max)
        us_new[t, 0] = v
        if varying:
            (g00, g01, g02, g03), (g10, g11, g12, g13), (g20, g21, g22, g23), (g30, g31, g32, g33), rr = \
                weights_at(Qs, Rs, t)
        du = v - us_ref[t, 0]
        e0, e1, e2, e3 = x1 - xs_ref[t, 0], x2 - xs_ref[t, 1], x3 - xs_ref[t, 2], x4 - xs_ref[t, 3]
        acc = rr * du * du
        acc += e0 * g00 * e0 + e0 * g01 * e1 + e0 * g02 * e2 + e0 * g03 * e3
        acc += e1 * g10 * e0 + e1 * g11 * e1 + e1 * g12 * e2 + e1 * g13 * e3
        acc += e2 * g20 * e0 + e2 * g21 * e1 + e2 * g22 * e2 + e2 * g23 * e3
        acc += e3 * g30 * e0 + e3 * g31 * e1 + e3 * g32 * e2 + e3 * g33 * e3
        acc += _soft_penalty(x3, vmax, rho) + _soft_penalty(x4, vmax, rho)
        J += 0.5 * acc
        x1, x2, x3, x4 = step_by(x1, x2, x3, x4, v, p, dt, rk4, w)
        xs_new[t + 1, 0], xs_new[t + 1, 1], xs_new[t + 1, 2], xs_new[t + 1, 3] = x1, x2, x3, x4
        if not np.isfinite(x1 + x2 + x3 + x4):
            xs_new[t + 2:] = np.nan
            us_new[t + 1:] = np.nan
            return t + 1, np.inf
    for i in range(NX):
        for j in range(NX):
            J += 0.5 * (xs_new[N, i] - xs_ref[N, i]) * QT[i, j] * (xs_new[N, j] - xs_ref[N, j])
    return -1, J + 0.5 * (_soft_penalty(x3, vmax, rho) + _soft_penalty(x4, vmax, rho))


@njit(cache=True)
def _soft_penalty(v, vmax, rho):
    """ρ max(0, |v| − vmax)² (twice the soft velocity bound's cost)."""
    over = abs(v) - vmax
    return rho * over * over if over > 0.0 else 0.0


@njit(**FAST)
def rk4_linearize_smooth(xs, us, p, dt, As, Bs):
    """``linearize_into`` for RK4 on an arm without Coulomb friction, fused: each RK4 stage's accelerations
    and their Jacobian from one generated call (the sines and cosines once), the stage Jacobians carried
    in scalars by the chain rule through y_s = x + c_s dt k_{s-1} (the position rows are the velocity
    rows of the stage before: no products there), one scratch array a call. The same A, B as ``step_jac`` to
    round-off (tests/model/test_discretize.py holds them together)."""
    z = np.empty((4, NX, NZ))  # dk_s/dz of the four stages, reused for every t
    for t in range(us.shape[0]):
        u = us[t, 0]
        x1, x2, x3, x4 = xs[t, 0], xs[t, 1], xs[t, 2], xs[t, 3]
        y1, y2, y3, y4 = x1, x2, x3, x4
        k1 = k2 = k3 = k4 = 0.0
        for s in range(4):
            c = 0.0 if s == 0 else (1.0 if s == 3 else 0.5) * dt
            if s > 0:
                y1, y2, y3, y4 = x1 + c * k1, x2 + c * k2, x3 + c * k3, x4 + c * k4
            r = accel_and_jac_smooth(y1, y2, y3, y4, u, p)
            k1, k2, k3, k4 = y3, y4, r[0], r[1]
            for j in range(NZ):
                # W = dy_s/dz = I + c dk_{s-1}: its rows, column j
                w1 = (1.0 if j == 0 else 0.0) + (c * z[s - 1, 0, j] if s > 0 else 0.0)
                w2 = (1.0 if j == 1 else 0.0) + (c * z[s - 1, 1, j] if s > 0 else 0.0)
                w3 = (1.0 if j == 2 else 0.0) + (c * z[s - 1, 2, j] if s > 0 else 0.0)
                w4 = (1.0 if j == 3 else 0.0) + (c * z[s - 1, 3, j] if s > 0 else 0.0)
                z[s, 0, j] = w3
                z[s, 1, j] = w4
                du = 1.0 if j == NX else 0.0
                z[s, 2, j] = r[2] * w1 + r[3] * w2 + r[4] * w3 + r[5] * w4 + r[6] * du
                z[s, 3, j] = r[7] * w1 + r[8] * w2 + r[9] * w3 + r[10] * w4 + r[11] * du
        h = dt / 6.0
        for i in range(NX):
            for j in range(NZ):
                v = (1.0 if i == j else 0.0) + h * (z[0, i, j] + 2.0 * z[1, i, j] + 2.0 * z[2, i, j] + z[3, i, j])
                if j < NX:
                    As[t, i, j] = v
                else:
                    Bs[t, i, 0] = v
