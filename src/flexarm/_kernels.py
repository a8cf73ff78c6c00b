"""Compiled kernels: continuous dynamics, Euler/RK4 steps and their derivatives, rollouts, costs.

Everything here takes plain arrays and floats (never dataclasses) so numba can compile and cache it.
Conventions: ``p = [a, b, c, d, e, f1, f2]`` (see ``ArmParams.vector``), ``method`` is 0 for forward
Euler and 1 for RK4, states are (4,), inputs (1,), trajectories carry time on the first axis.
The public wrappers in ``model.py`` and ``discretize.py`` validate inputs and pack results.
"""
import numpy as np
from numba import njit

from flexarm.model._generated import accel, accel_hess, accel_jac

EULER = 0
RK4 = 1
NX = 4
NU = 1
NZ = NX + NU  # derivatives are taken with respect to z = (x, u)
# For the hot kernels: FMA contraction (no reassociation, so no accuracy lost) and numpy's error model
# (no zero-division branches); the Riccati sweep runs ~13 % faster.
FAST = {"cache": True, "fastmath": {"contract"}, "error_model": "numpy"}


@njit(**FAST)
def f_scalar(x1, x2, x3, x4, u, p):
    """ẋ = f(x, u) as a 4-tuple."""
    a1, a2 = accel(x1, x2, x3, x4, u, p)
    return x3, x4, a1, a2


@njit(**FAST)
def step_scalar(x1, x2, x3, x4, u, p, dt, method):
    """x⁺ = F(x, u) as a 4-tuple, by forward Euler or RK4."""
    k1 = f_scalar(x1, x2, x3, x4, u, p)
    if method == EULER:
        return x1 + dt * k1[0], x2 + dt * k1[1], x3 + dt * k1[2], x4 + dt * k1[3]
    h = 0.5 * dt
    k2 = f_scalar(x1 + h * k1[0], x2 + h * k1[1], x3 + h * k1[2], x4 + h * k1[3], u, p)
    k3 = f_scalar(x1 + h * k2[0], x2 + h * k2[1], x3 + h * k2[2], x4 + h * k2[3], u, p)
    k4 = f_scalar(x1 + dt * k3[0], x2 + dt * k3[1], x3 + dt * k3[2], x4 + dt * k3[3], u, p)
    s = dt / 6.0
    return (x1 + s * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]), x2 + s * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]),
            x3 + s * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2]), x4 + s * (k1[3] + 2 * k2[3] + 2 * k3[3] + k4[3]))


@njit(cache=True)
def cont_f(x, u, p, out):
    """ẋ = f(x, u) into out (4,)."""
    out[0], out[1], out[2], out[3] = f_scalar(x[0], x[1], x[2], x[3], u, p)


@njit(cache=True)
def cont_jac(x, u, p, J):
    """∂f/∂(x, u) into J (4, 5)."""
    j = accel_jac(x[0], x[1], x[2], x[3], u, p)
    for k in range(NZ):
        J[0, k] = 0.0
        J[1, k] = 0.0
        J[2, k] = j[k]
        J[3, k] = j[NZ + k]
    J[0, 2] = 1.0
    J[1, 3] = 1.0


@njit(cache=True)
def cont_hess(x, u, p, H, work):
    """∂²f/∂(x, u)² into H (4, 5, 5); work is a (50,) scratch buffer. Rows 0, 1 are zero."""
    accel_hess(x[0], x[1], x[2], x[3], u, p, work)
    for i in range(2):
        for j in range(NZ):
            for k in range(NZ):
                H[i, j, k] = 0.0
                H[2 + i, j, k] = work[i * NZ * NZ + j * NZ + k]


@njit(cache=True)
def step(x, u, p, dt, method, out):
    """x⁺ = F(x, u) into out (4,)."""
    out[0], out[1], out[2], out[3] = step_scalar(x[0], x[1], x[2], x[3], u, p, dt, method)


@njit(cache=True)
def step_jac(x, u, p, dt, method, A, B, buf):
    """A = ∂F/∂x (4, 4) and B = ∂F/∂u (4, 1); buf is a (7, 4, 5) scratch (used by RK4)."""
    if method == EULER:
        j = accel_jac(x[0], x[1], x[2], x[3], u, p)
        for i in range(NX):
            for k in range(NX):
                A[i, k] = 0.0
        A[0, 0] = A[1, 1] = 1.0
        A[0, 2] = A[1, 3] = dt
        for k in range(NX):
            A[2, k] = dt * j[k]
            A[3, k] = dt * j[NZ + k]
        A[2, 2] += 1.0
        A[3, 3] += 1.0
        B[0, 0] = B[1, 0] = 0.0
        B[2, 0] = dt * j[NX]
        B[3, 0] = dt * j[NZ + NX]
        return
    # RK4: propagate stage Jacobians dk_s/dz by the chain rule through y_s = x + c_s dt k_{s-1}.
    J = buf[0]
    dk = buf[2:6]          # (4 stages, 4, 5)
    W = buf[6]             # dy_s/dz (4, 5)
    k = np.empty((4, NX))
    y = np.empty(NX)
    coef = (0.0, 0.5, 0.5, 1.0)
    for s in range(4):
        for i in range(NX):
            y[i] = x[i] + (coef[s] * dt * k[s - 1, i] if s > 0 else 0.0)
            for j in range(NZ):
                W[i, j] = (1.0 if i == j else 0.0) + (coef[s] * dt * dk[s - 1, i, j] if s > 0 else 0.0)
        cont_f(y, u, p, k[s])
        cont_jac(y, u, p, J)
        for i in range(NX):
            for j in range(NZ):
                acc = J[i, NX] if j == NX else 0.0  # u enters each stage directly
                for l in range(NX):
                    acc += J[i, l] * W[l, j]
                dk[s, i, j] = acc
    for i in range(NX):
        for j in range(NZ):
            v = (1.0 if i == j else 0.0) + dt / 6.0 * (
                dk[0, i, j] + 2.0 * dk[1, i, j] + 2.0 * dk[2, i, j] + dk[3, i, j])
            if j < NX:
                A[i, j] = v
            else:
                B[i, 0] = v


@njit(cache=True)
def step_hess(x, u, p, dt, method, Hout):
    """∂²F/∂(x, u)² into Hout (4, 5, 5)."""
    J = np.empty((NX, NZ))
    Hc = np.empty((NX, NZ, NZ))
    wh = np.empty(2 * NZ * NZ)
    if method == EULER:
        cont_hess(x, u, p, Hc, wh)
        for i in range(NX):
            for j in range(NZ):
                for l in range(NZ):
                    Hout[i, j, l] = dt * Hc[i, j, l]
        return
    # RK4: second-order chain rule through the stages, w_s = (y_s, u):
    # d²k_s = Wᵀ Hc(w_s) W + Jc_y(w_s) · d²y_s,   d²y_s = c_s dt d²k_{s-1}.
    k = np.empty((4, NX))
    dk = np.zeros((4, NX, NZ))
    ddk = np.zeros((4, NX, NZ, NZ))
    y = np.empty(NX)
    W = np.empty((NZ, NZ))
    coef = (0.0, 0.5, 0.5, 1.0)
    for s in range(4):
        for i in range(NX):
            y[i] = x[i] + (coef[s] * dt * k[s - 1, i] if s > 0 else 0.0)
        for i in range(NZ):
            for j in range(NZ):
                W[i, j] = 1.0 if i == j else 0.0
                if s > 0 and i < NX:
                    W[i, j] += coef[s] * dt * dk[s - 1, i, j]
        cont_f(y, u, p, k[s])
        cont_jac(y, u, p, J)
        cont_hess(y, u, p, Hc, wh)
        for i in range(NX):
            for j in range(NZ):
                acc = 0.0
                for l in range(NZ):
                    acc += J[i, l] * W[l, j]
                dk[s, i, j] = acc
        for i in range(NX):
            for j in range(NZ):
                for m in range(NZ):
                    acc = 0.0
                    for a in range(NZ):
                        wa = W[a, j]
                        if wa != 0.0:
                            for b in range(NZ):
                                acc += Hc[i, a, b] * wa * W[b, m]
                    if s > 0:
                        for a in range(NX):
                            acc += J[i, a] * coef[s] * dt * ddk[s - 1, a, j, m]
                    ddk[s, i, j, m] = acc
    for i in range(NX):
        for j in range(NZ):
            for m in range(NZ):
                Hout[i, j, m] = dt / 6.0 * (ddk[0, i, j, m] + 2.0 * ddk[1, i, j, m]
                                            + 2.0 * ddk[2, i, j, m] + ddk[3, i, j, m])


@njit(cache=True)
def rollout(x0, us, p, dt, method):
    """Open-loop rollout: us (N, 1) from x0 (4,) gives xs (N+1, 4)."""
    N = us.shape[0]
    xs = np.empty((N + 1, NX))
    x1, x2, x3, x4 = x0[0], x0[1], x0[2], x0[3]
    xs[0] = x0
    for t in range(N):
        x1, x2, x3, x4 = step_scalar(x1, x2, x3, x4, us[t, 0], p, dt, method)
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
    if method != EULER:
        buf = np.zeros((7, NX, NZ))
        for t in range(N):
            step_jac(xs[t], us[t, 0], p, dt, method, As[t], Bs[t], buf)
        return
    for t in range(N):  # Euler, written out: A = I + dt ∂f/∂x, B = dt ∂f/∂u
        j = accel_jac(xs[t, 0], xs[t, 1], xs[t, 2], xs[t, 3], us[t, 0], p)
        As[t, 0, 0], As[t, 0, 1], As[t, 0, 2], As[t, 0, 3] = 1.0, 0.0, dt, 0.0
        As[t, 1, 0], As[t, 1, 1], As[t, 1, 2], As[t, 1, 3] = 0.0, 1.0, 0.0, dt
        As[t, 2, 0], As[t, 2, 1], As[t, 2, 2], As[t, 2, 3] = dt * j[0], dt * j[1], 1.0 + dt * j[2], dt * j[3]
        As[t, 3, 0], As[t, 3, 1], As[t, 3, 2], As[t, 3, 3] = dt * j[5], dt * j[6], dt * j[7], 1.0 + dt * j[8]
        Bs[t, 0, 0], Bs[t, 1, 0], Bs[t, 2, 0], Bs[t, 3, 0] = 0.0, 0.0, dt * j[4], dt * j[9]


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
    N = us.shape[0]
    x1, x2, x3, x4 = xs[0, 0], xs[0, 1], xs[0, 2], xs[0, 3]
    xs_new[0] = xs[0]
    for t in range(N):
        v = (us[t, 0] + gamma * sigma[t, 0] + K[t, 0, 0] * (x1 - xs[t, 0]) + K[t, 0, 1] * (x2 - xs[t, 1])
             + K[t, 0, 2] * (x3 - xs[t, 2]) + K[t, 0, 3] * (x4 - xs[t, 3]))
        v = min(max(v, -u_max), u_max)
        us_new[t, 0] = v
        x1, x2, x3, x4 = step_scalar(x1, x2, x3, x4, v, p, dt, method)
        xs_new[t + 1, 0], xs_new[t + 1, 1], xs_new[t + 1, 2], xs_new[t + 1, 3] = x1, x2, x3, x4
        if not np.isfinite(x1 + x2 + x3 + x4):
            xs_new[t + 2:] = np.nan
            us_new[t + 1:] = np.nan
            return t + 1
    return -1


@njit(**FAST)
def tracking_cost(xs, us, xs_ref, us_ref, Qs, Rs, QT, vmax, rho):
    """J = Σ_{t<T-1} ½‖x_t − x̄_t‖²_Q + ½‖u_t − ū_t‖²_R + ½‖x_{T-1} − x̄_{T-1}‖²_{Q_T} (docs/problems.md),
    plus the soft velocity bound Σ_t Σ_{i=3,4} ½ρ max(0, |x_t,i| − vmax)² (vmax = inf: none).
    Qs (T-1 or 1, n, n) and Rs (T-1 or 1, 1, 1): a leading dimension of 1 means constant."""
    T, n = xs.shape[0], NX
    J = 0.0
    for t in range(T - 1):  # serial: threads saved ~0.1 ms but stalled for ms on a busy 2-core machine
        tq, tr = _stage(Qs, t), _stage(Rs, t)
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


@njit(cache=True)
def _stage(W, t):
    """Index of stage t in a per-stage array whose leading dimension 1 means constant."""
    return np.int64(t) if W.shape[0] > 1 else np.int64(0)  # one type, whatever t's integer type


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
        tq, tr, ts, tc = _stage(Q, t), _stage(R, t), _stage(S, t), _stage(c, t)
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
        tb = _stage(lo, t)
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
        tc = _stage(c, t)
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


@njit(**FAST)
def tracking_gradients(xs, us, xs_ref, us_ref, Qs, Rs, QT, vmax, rho):
    """q_t = Q_t (x_t − x̄_t), r_t = R_t (u_t − ū_t) for t < T-1, q_T = Q_T (x_{T-1} − x̄_{T-1}), each q
    with the soft velocity bound's ρ (|x_i| − vmax) sign(x_i) where it is active."""
    T, n, m = xs.shape[0], NX, NU
    q, r, qT = np.empty((T - 1, n)), np.empty((T - 1, m)), np.empty(n)
    for t in range(T - 1):
        tq, tr = _stage(Qs, t), _stage(Rs, t)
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
