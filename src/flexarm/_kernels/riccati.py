"""The LQ sweeps of the Newton step and of the MPC: the difference Riccati recursion backward and the
affine policy's rollout forward, written for this plant's sizes (n = 4 states, one input); and the
Newton direction's own two walks, which fuse the linearization and the cost gradients into the
backward sweep (``newton_backward``) and the slope into the forward one (``newton_forward``).
"""
import numpy as np
from numba import njit

from flexarm._kernels.dynamics import coulomb_free, euler_jac, step_hess, step_jac
from flexarm._kernels.layout import EULER, FAST, NU, NX, NZ, stage, weights_at
from flexarm.physics._generated import accel_jac, accel_jac_smooth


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


@njit(**FAST)
def newton_backward(xs, us, xs_ref, us_ref, Qs, Rs, QT, vmax, rho, mu, u_max, p, dt, method,
                    jac, q, r, qT, K, sig, P, pv, hess=None):
    """The Newton direction's backward pass in one walk down the trajectory: at each stage t, from the
    last, the linearization A_t, B_t at (xs[t], us[t]) (written to jac, as ``jacobian_width`` says), the
    cost gradients q_t = Q_t(x_t − x̄_t), r_t = R_t(u_t − ū_t) (to q, r; q_T to qT), and the Riccati update of
    ``lq_backward`` with S = 0, c = 0 (K, sig, P, pv), all on numbers still in registers.

    The soft velocity bound (vmax, rho; vmax = inf: none) adds its slope to q and its Gauss-Newton
    curvature ρ to Q's velocity diagonal where active; ``mu`` is the Levenberg–Marquardt damping added
    to R; the feed-forward is boxed so that |u_t + σ_t| ≤ u_max (inf: no bound), a clamped stage getting
    K_t = 0; ``hess`` (a (4, 5, 5) scratch, or None) asks for the exact Hessian, the dynamics' ∂²F_i/∂z²
    at stage t contracted with p_{t+1} (DDP). The same arithmetic, in the same order, as linearize_into,
    tracking_gradients and lq_backward one after the other. Returns -1, or the stage at which Q_uu ≤ 0.

    The 4×4 update is written out: P as its 10 distinct entries, PA = P A and Q_ux as scalars, the new
    P's upper triangle computed and mirrored; no array temporaries in the loop. P (N+1, 4, 4) and
    pv (N+1, 4) receive the cost-to-go along the horizon or, given as (1, 4, 4) and (1, 4), P_0 and p_0
    alone (all Newton needs: the memory traffic of the others is saved at every stage).
    """
    if coulomb_free(p):  # the Euler Jacobian compiled without Coulomb friction's arctans
        return _newton_backward(xs, us, xs_ref, us_ref, Qs, Rs, QT, vmax, rho, mu, u_max, p, dt, method,
                                jac, q, r, qT, K, sig, P, pv, hess, None)
    return _newton_backward(xs, us, xs_ref, us_ref, Qs, Rs, QT, vmax, rho, mu, u_max, p, dt, method,
                            jac, q, r, qT, K, sig, P, pv, hess, (0.0, 0.0))


@njit(**FAST)
def _newton_backward(xs, us, xs_ref, us_ref, Qs, Rs, QT, vmax, rho, mu, u_max, p, dt, method,
                     jac, q, r, qT, K, sig, P, pv, hess, coulomb):
    N = us.shape[0]
    keep = P.shape[0] > 1  # P, pv along the horizon, or (1, ...) for P_0, p_0 alone
    buf = np.zeros((7, NX, NZ))  # step_jac's RK4 scratch
    A, B = np.empty((NX, NX)), np.empty((NX, NU))
    # Constant weights are read once: the stores of the loop might alias them, so the compiler reloads them
    # at every stage otherwise (~5 % of a P1 pass).
    varying = Qs.shape[0] > 1 or Rs.shape[0] > 1
    (g00, g01, g02, g03), (g10, g11, g12, g13), (g20, g21, g22, g23), (g30, g31, g32, g33), rr = weights_at(Qs, Rs, 0)
    if hess is not None:
        H = np.zeros((NZ, NZ))
    # The last stage: P_N = Q_T (+ the velocity bound's curvature), p_N = q_T.
    for i in range(NX):
        acc = 0.0
        for j in range(NX):
            acc += QT[i, j] * (xs[N, j] - xs_ref[N, j])
        qT[i] = acc + _soft_slope(xs[N, i], vmax, rho) * (i >= 2)
    v0, v1, v2, v3 = qT[0], qT[1], qT[2], qT[3]
    p00, p01, p02, p03 = QT[0, 0], QT[0, 1], QT[0, 2], QT[0, 3]
    p11, p12, p13 = QT[1, 1], QT[1, 2], QT[1, 3]
    p22 = QT[2, 2] + _soft_curvature(xs[N, 2], vmax, rho)
    p23 = QT[2, 3]
    p33 = QT[3, 3] + _soft_curvature(xs[N, 3], vmax, rho)
    if keep:
        _store(P, pv, N, p00, p01, p02, p03, p11, p12, p13, p22, p23, p33, v0, v1, v2, v3)
    for t in range(N - 1, -1, -1):
        x1, x2, x3, x4, u = xs[t, 0], xs[t, 1], xs[t, 2], xs[t, 3], us[t, 0]
        # Linearization at stage t.
        if method == EULER:
            if coulomb is None:
                jz = accel_jac_smooth(x1, x2, x3, x4, u, p)
            else:
                jz = accel_jac(x1, x2, x3, x4, u, p)
            a, b = euler_jac(jz, dt)
            (_, _, a02, _), (_, _, _, a13), (a20, a21, a22, a23), (a30, a31, a32, a33) = a
            _, _, b2, b3 = b
            a00 = a01 = a03 = a10 = a11 = a12 = b0 = b1 = 0.0  # unused: rows 0, 1 are folded below
            jac[t, 0], jac[t, 1], jac[t, 2], jac[t, 3], jac[t, 4] = a20, a21, a22, a23, b2
            jac[t, 5], jac[t, 6], jac[t, 7], jac[t, 8], jac[t, 9] = a30, a31, a32, a33, b3
        else:
            step_jac(xs[t], u, p, dt, method, A, B, buf)
            a00, a01, a02, a03 = A[0, 0], A[0, 1], A[0, 2], A[0, 3]
            a10, a11, a12, a13 = A[1, 0], A[1, 1], A[1, 2], A[1, 3]
            a20, a21, a22, a23 = A[2, 0], A[2, 1], A[2, 2], A[2, 3]
            a30, a31, a32, a33 = A[3, 0], A[3, 1], A[3, 2], A[3, 3]
            b0, b1, b2, b3 = B[0, 0], B[1, 0], B[2, 0], B[3, 0]
            for i in range(NX):
                for k in range(NX):
                    jac[t, NX * i + k] = A[i, k]
                jac[t, NX * NX + i] = B[i, 0]
        # Cost gradients at stage t.
        if varying:
            (g00, g01, g02, g03), (g10, g11, g12, g13), (g20, g21, g22, g23), (g30, g31, g32, g33), rr = \
                weights_at(Qs, Rs, t)
        e0, e1, e2, e3 = x1 - xs_ref[t, 0], x2 - xs_ref[t, 1], x3 - xs_ref[t, 2], x4 - xs_ref[t, 3]
        q[t, 0] = g00 * e0 + g01 * e1 + g02 * e2 + g03 * e3
        q[t, 1] = g10 * e0 + g11 * e1 + g12 * e2 + g13 * e3
        q[t, 2] = g20 * e0 + g21 * e1 + g22 * e2 + g23 * e3 + _soft_slope(x3, vmax, rho)
        q[t, 3] = g30 * e0 + g31 * e1 + g32 * e2 + g33 * e3 + _soft_slope(x4, vmax, rho)
        r[t, 0] = rr * (u - us_ref[t, 0])
        # Q_xx, Q_ux, Q_uu before the value function: the cost's (+ the curvature's, DDP).
        h00, h01, h02, h03 = g00, g01, g02, g03
        h11, h12, h13 = g11, g12, g13
        h22 = g22 + _soft_curvature(x3, vmax, rho)
        h23 = g23
        h33 = g33 + _soft_curvature(x4, vmax, rho)
        quu = rr + mu
        qux0 = qux1 = qux2 = qux3 = 0.0
        if hess is not None:
            step_hess(xs[t], u, p, dt, method, hess)
            for j in range(NZ):
                for l in range(j, NZ):
                    H[j, l] = v0 * hess[0, j, l] + v1 * hess[1, j, l] + v2 * hess[2, j, l] + v3 * hess[3, j, l]
            h00, h01, h02, h03 = h00 + H[0, 0], h01 + H[0, 1], h02 + H[0, 2], h03 + H[0, 3]
            h11, h12, h13 = h11 + H[1, 1], h12 + H[1, 2], h13 + H[1, 3]
            h22, h23, h33 = h22 + H[2, 2], h23 + H[2, 3], h33 + H[3, 3]
            quu += H[4, 4]
            qux0, qux1, qux2, qux3 = H[0, 4], H[1, 4], H[2, 4], H[3, 4]
        if method == EULER:  # A's rows 0, 1 are (1, 0, dt, 0), (0, 1, 0, dt), B's are 0: folded, the same sums
            pa00 = p00 + p02 * a20 + p03 * a30
            pa01 = p01 + p02 * a21 + p03 * a31
            pa02 = p00 * a02 + p02 * a22 + p03 * a32
            pa03 = p01 * a13 + p02 * a23 + p03 * a33
            pa11 = p11 + p12 * a21 + p13 * a31
            pa12 = p01 * a02 + p12 * a22 + p13 * a32
            pa13 = p11 * a13 + p12 * a23 + p13 * a33
            pa20 = p02 + p22 * a20 + p23 * a30
            pa21 = p12 + p22 * a21 + p23 * a31
            pa22 = p02 * a02 + p22 * a22 + p23 * a32
            pa23 = p12 * a13 + p22 * a23 + p23 * a33
            pa30 = p03 + p23 * a20 + p33 * a30
            pa31 = p13 + p23 * a21 + p33 * a31
            pa32 = p03 * a02 + p23 * a22 + p33 * a32
            pa33 = p13 * a13 + p23 * a23 + p33 * a33
            quu = quu + b2 * (p22 * b2 + p23 * b3) + b3 * (p23 * b2 + p33 * b3)
            qu = r[t, 0] + b2 * v2 + b3 * v3
        else:
            # PB = P B, PA = P A.
            pb0 = p00 * b0 + p01 * b1 + p02 * b2 + p03 * b3
            pb1 = p01 * b0 + p11 * b1 + p12 * b2 + p13 * b3
            pb2 = p02 * b0 + p12 * b1 + p22 * b2 + p23 * b3
            pb3 = p03 * b0 + p13 * b1 + p23 * b2 + p33 * b3
            pa00 = p00 * a00 + p01 * a10 + p02 * a20 + p03 * a30
            pa01 = p00 * a01 + p01 * a11 + p02 * a21 + p03 * a31
            pa02 = p00 * a02 + p01 * a12 + p02 * a22 + p03 * a32
            pa03 = p00 * a03 + p01 * a13 + p02 * a23 + p03 * a33
            pa10 = p01 * a00 + p11 * a10 + p12 * a20 + p13 * a30
            pa11 = p01 * a01 + p11 * a11 + p12 * a21 + p13 * a31
            pa12 = p01 * a02 + p11 * a12 + p12 * a22 + p13 * a32
            pa13 = p01 * a03 + p11 * a13 + p12 * a23 + p13 * a33
            pa20 = p02 * a00 + p12 * a10 + p22 * a20 + p23 * a30
            pa21 = p02 * a01 + p12 * a11 + p22 * a21 + p23 * a31
            pa22 = p02 * a02 + p12 * a12 + p22 * a22 + p23 * a32
            pa23 = p02 * a03 + p12 * a13 + p22 * a23 + p23 * a33
            pa30 = p03 * a00 + p13 * a10 + p23 * a20 + p33 * a30
            pa31 = p03 * a01 + p13 * a11 + p23 * a21 + p33 * a31
            pa32 = p03 * a02 + p13 * a12 + p23 * a22 + p33 * a32
            pa33 = p03 * a03 + p13 * a13 + p23 * a23 + p33 * a33
            quu = quu + b0 * pb0 + b1 * pb1 + b2 * pb2 + b3 * pb3
            qu = r[t, 0] + b0 * v0 + b1 * v1 + b2 * v2 + b3 * v3
        if not quu > 0.0:
            return t
        inv = 1.0 / quu
        if method == EULER:
            qux0, qux1 = qux0 + b2 * pa20 + b3 * pa30, qux1 + b2 * pa21 + b3 * pa31
            qux2, qux3 = qux2 + b2 * pa22 + b3 * pa32, qux3 + b2 * pa23 + b3 * pa33
        else:
            qux0 = qux0 + b0 * pa00 + b1 * pa10 + b2 * pa20 + b3 * pa30
            qux1 = qux1 + b0 * pa01 + b1 * pa11 + b2 * pa21 + b3 * pa31
            qux2 = qux2 + b0 * pa02 + b1 * pa12 + b2 * pa22 + b3 * pa32
            qux3 = qux3 + b0 * pa03 + b1 * pa13 + b2 * pa23 + b3 * pa33
        s_free = -inv * qu
        s = min(max(s_free, -u_max - u), u_max - u)
        if s == s_free:
            k0, k1, k2, k3 = -inv * qux0, -inv * qux1, -inv * qux2, -inv * qux3
        else:  # clamped: the input sits on its bound whatever Δx
            k0 = k1 = k2 = k3 = 0.0
        K[t, 0, 0], K[t, 0, 1], K[t, 0, 2], K[t, 0, 3] = k0, k1, k2, k3
        sig[t, 0] = s
        # P = Q_xx + AᵀPA + Q_uxᵀK (upper triangle), p = q + Aᵀp + Q_uxᵀσ.
        if method == EULER:
            n00 = h00 + qux0 * k0 + pa00 + a20 * pa20 + a30 * pa30
            n01 = h01 + qux0 * k1 + pa01 + a20 * pa21 + a30 * pa31
            n02 = h02 + qux0 * k2 + pa02 + a20 * pa22 + a30 * pa32
            n03 = h03 + qux0 * k3 + pa03 + a20 * pa23 + a30 * pa33
            n11 = h11 + qux1 * k1 + pa11 + a21 * pa21 + a31 * pa31
            n12 = h12 + qux1 * k2 + pa12 + a21 * pa22 + a31 * pa32
            n13 = h13 + qux1 * k3 + pa13 + a21 * pa23 + a31 * pa33
            n22 = h22 + qux2 * k2 + a02 * pa02 + a22 * pa22 + a32 * pa32
            n23 = h23 + qux2 * k3 + a02 * pa03 + a22 * pa23 + a32 * pa33
            n33 = h33 + qux3 * k3 + a13 * pa13 + a23 * pa23 + a33 * pa33
            w0 = q[t, 0] + qux0 * s + v0 + a20 * v2 + a30 * v3
            w1 = q[t, 1] + qux1 * s + v1 + a21 * v2 + a31 * v3
            w2 = q[t, 2] + qux2 * s + a02 * v0 + a22 * v2 + a32 * v3
            w3 = q[t, 3] + qux3 * s + a13 * v1 + a23 * v2 + a33 * v3
        else:
            n00 = h00 + qux0 * k0 + a00 * pa00 + a10 * pa10 + a20 * pa20 + a30 * pa30
            n01 = h01 + qux0 * k1 + a00 * pa01 + a10 * pa11 + a20 * pa21 + a30 * pa31
            n02 = h02 + qux0 * k2 + a00 * pa02 + a10 * pa12 + a20 * pa22 + a30 * pa32
            n03 = h03 + qux0 * k3 + a00 * pa03 + a10 * pa13 + a20 * pa23 + a30 * pa33
            n11 = h11 + qux1 * k1 + a01 * pa01 + a11 * pa11 + a21 * pa21 + a31 * pa31
            n12 = h12 + qux1 * k2 + a01 * pa02 + a11 * pa12 + a21 * pa22 + a31 * pa32
            n13 = h13 + qux1 * k3 + a01 * pa03 + a11 * pa13 + a21 * pa23 + a31 * pa33
            n22 = h22 + qux2 * k2 + a02 * pa02 + a12 * pa12 + a22 * pa22 + a32 * pa32
            n23 = h23 + qux2 * k3 + a02 * pa03 + a12 * pa13 + a22 * pa23 + a32 * pa33
            n33 = h33 + qux3 * k3 + a03 * pa03 + a13 * pa13 + a23 * pa23 + a33 * pa33
            w0 = q[t, 0] + qux0 * s + a00 * v0 + a10 * v1 + a20 * v2 + a30 * v3
            w1 = q[t, 1] + qux1 * s + a01 * v0 + a11 * v1 + a21 * v2 + a31 * v3
            w2 = q[t, 2] + qux2 * s + a02 * v0 + a12 * v1 + a22 * v2 + a32 * v3
            w3 = q[t, 3] + qux3 * s + a03 * v0 + a13 * v1 + a23 * v2 + a33 * v3
        p00, p01, p02, p03, p11, p12, p13, p22, p23, p33 = n00, n01, n02, n03, n11, n12, n13, n22, n23, n33
        v0, v1, v2, v3 = w0, w1, w2, w3
        if keep or t == 0:
            _store(P, pv, t, p00, p01, p02, p03, p11, p12, p13, p22, p23, p33, v0, v1, v2, v3)
    return -1


@njit(cache=True)
def _store(P, pv, t, p00, p01, p02, p03, p11, p12, p13, p22, p23, p33, v0, v1, v2, v3):
    """P_t (mirrored from its upper triangle) and p_t into P[t], pv[t]."""
    P[t, 0, 0], P[t, 0, 1], P[t, 0, 2], P[t, 0, 3] = p00, p01, p02, p03
    P[t, 1, 0], P[t, 1, 1], P[t, 1, 2], P[t, 1, 3] = p01, p11, p12, p13
    P[t, 2, 0], P[t, 2, 1], P[t, 2, 2], P[t, 2, 3] = p02, p12, p22, p23
    P[t, 3, 0], P[t, 3, 1], P[t, 3, 2], P[t, 3, 3] = p03, p13, p23, p33
    pv[t, 0], pv[t, 1], pv[t, 2], pv[t, 3] = v0, v1, v2, v3


def jacobian_width(method: int) -> int:
    """Numbers a stage's Jacobians take in ``newton_backward``'s ``jac`` (N, width): on Euler the 10 that
    vary, (a20, a21, a22, a23, b2, a30, a31, a32, a33, b3), rows 0 and 1 of A being (1, 0, dt, 0) and
    (0, 1, 0, dt) and B's zero (half the memory traffic of A and B whole); on RK4 A (row-major) then B."""
    return 10 if method == EULER else NX * NX + NX


@njit(**FAST)
def newton_forward(jac, dt, method, K, sig, q, r, qT, dxs, dus):
    """The LQ policy forward from Δx_0 = 0 (``lq_forward`` with c = 0) on the Jacobians ``jac`` that
    ``newton_backward`` stored and, in the same walk, the Armijo slope Σ q_tᵀΔx_t + r_tΔu_t + q_Tᵀ Δx_N
    (``linear_cost``) and Newton's stopping measure Σ Δu_t². Returns (slope, Σ Δu_t²). dxs (N+1, 4)
    receives Δx_t, or is (1, 4) for Δx_0 = 0 alone (Newton needs only Δu and the slope)."""
    N = dus.shape[0]
    keep = dxs.shape[0] > 1
    d0 = d1 = d2 = d3 = 0.0
    dxs[0, 0], dxs[0, 1], dxs[0, 2], dxs[0, 3] = d0, d1, d2, d3
    slope = descent = 0.0
    for t in range(N):
        du = sig[t, 0] + K[t, 0, 0] * d0 + K[t, 0, 1] * d1 + K[t, 0, 2] * d2 + K[t, 0, 3] * d3
        dus[t, 0] = du
        descent += du * du
        slope = slope + q[t, 0] * d0 + q[t, 1] * d1 + q[t, 2] * d2 + q[t, 3] * d3 + r[t, 0] * du
        J = jac[t]
        if method == EULER:  # rows 0, 1 folded: 1·d0 + 0·d1 + dt·d2 + 0·d3 + 0·du is d0 + dt·d2 (finite numbers)
            n0 = d0 + dt * d2
            n1 = d1 + dt * d3
            n2 = J[0] * d0 + J[1] * d1 + J[2] * d2 + J[3] * d3 + J[4] * du
            n3 = J[5] * d0 + J[6] * d1 + J[7] * d2 + J[8] * d3 + J[9] * du
        else:
            n0 = J[0] * d0 + J[1] * d1 + J[2] * d2 + J[3] * d3 + J[16] * du
            n1 = J[4] * d0 + J[5] * d1 + J[6] * d2 + J[7] * d3 + J[17] * du
            n2 = J[8] * d0 + J[9] * d1 + J[10] * d2 + J[11] * d3 + J[18] * du
            n3 = J[12] * d0 + J[13] * d1 + J[14] * d2 + J[15] * d3 + J[19] * du
        d0, d1, d2, d3 = n0, n1, n2, n3
        if keep:
            dxs[t + 1, 0], dxs[t + 1, 1], dxs[t + 1, 2], dxs[t + 1, 3] = d0, d1, d2, d3
    return slope + qT[0] * d0 + qT[1] * d1 + qT[2] * d2 + qT[3] * d3, descent


@njit(cache=True)
def _soft_slope(v, vmax, rho):
    """d/dv of ½ρ max(0, |v| − vmax)²."""
    over = abs(v) - vmax
    return rho * over * np.sign(v) if over > 0.0 else 0.0


@njit(cache=True)
def _soft_curvature(v, vmax, rho):
    """The Gauss-Newton curvature of ½ρ max(0, |v| − vmax)²: ρ where active, else 0."""
    return rho if abs(v) > vmax else 0.0
