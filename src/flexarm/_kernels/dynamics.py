"""Kernels at one state: ẋ = f(x, u, w), the one Euler and the one RK4 step, and their derivatives.

The accelerations come from the generated model (flexarm.physics._generated); everything here is the
chain rule around them. u [N m] is the input on the actuated joint (p[10], p[11] say which); w =
(w1, w2) [N m], where a kernel takes it, are external torques on the joints (pushes), none in the
model the optimizer uses.
"""
import numpy as np
from numba import njit

from flexarm._kernels.layout import EULER, FAST, NX, NZ
from flexarm.physics._generated import accel, accel_hess, accel_jac, accel_torques


@njit(**FAST, inline="always")
def f_scalar(x1, x2, x3, x4, u, p, w=None):
    """ẋ = f(x, u) as a 4-tuple, with the input u [N m] on the actuated joint and, if given, the external
    torques w = (w1, w2) [N m] on joints 1 and 2 (pushes).

    The choice is made at compile time: w None gives the generated ``accel``, which has no Coulomb
    friction (no arctans: the fast step of most arms); a tuple gives ``accel_torques``, which has every
    term. A kernel that loops over steps passes ``coulomb_free(p)`` down, as ``free_or_pushed`` does.
    """
    if w is None:
        a1, a2 = accel(x1, x2, x3, x4, u, p)
    else:
        a1, a2 = accel_torques(x1, x2, x3, x4, p[10] * u + w[0], p[11] * u + w[1], p)
    return x3, x4, a1, a2


@njit(**FAST, inline="always")
def step_scalar(x1, x2, x3, x4, u, p, dt, method, w=None):
    """x⁺ = F(x, u) as a 4-tuple: one forward Euler or RK4 step of dt [s], the only one, with the input u
    on the actuated joint and the external torques w = (w1, w2) [N m] (None: none, as in ``f_scalar``)."""
    if method == EULER:
        return step_by(x1, x2, x3, x4, u, p, dt, None, w)
    return step_by(x1, x2, x3, x4, u, p, dt, True, w)


@njit(**FAST, inline="always")
def step_by(x1, x2, x3, x4, u, p, dt, rk4, w=None):
    """``step_scalar`` with the integrator chosen at compile time: ``rk4`` None is forward Euler, True RK4.

    A loop over steps that takes its ``rk4`` from its caller (as ``trajectories.rollout`` passes None or True
    down for the model's method) is compiled for one integrator, with no call of the other in it: the P1 rollout took 14 % less time than with the integrator's
    code chosen per step. Numba-inlined with the Euler step written here, so that an Euler loop holds the step in
    registers (1.4x its C before, 1.2-1.3x after); RK4's four accels stay one call.
    """
    if rk4 is None:
        k1 = f_scalar(x1, x2, x3, x4, u, p, w)
        return x1 + dt * k1[0], x2 + dt * k1[1], x3 + dt * k1[2], x4 + dt * k1[3]
    return rk4_scalar(x1, x2, x3, x4, u, p, dt, w)


@njit(**FAST)
def rk4_scalar(x1, x2, x3, x4, u, p, dt, w=None):
    """One RK4 step of ``step_scalar``."""
    k1 = f_scalar(x1, x2, x3, x4, u, p, w)
    h = 0.5 * dt
    k2 = f_scalar(x1 + h * k1[0], x2 + h * k1[1], x3 + h * k1[2], x4 + h * k1[3], u, p, w)
    k3 = f_scalar(x1 + h * k2[0], x2 + h * k2[1], x3 + h * k2[2], x4 + h * k2[3], u, p, w)
    k4 = f_scalar(x1 + dt * k3[0], x2 + dt * k3[1], x3 + dt * k3[2], x4 + dt * k3[3], u, p, w)
    s = dt / 6.0
    return (x1 + s * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]), x2 + s * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]),
            x3 + s * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2]), x4 + s * (k1[3] + 2 * k2[3] + 2 * k3[3] + k4[3]))


@njit(cache=True)
def coulomb_free(p) -> bool:
    """Whether the arm of p has no Coulomb friction (cf1 = cf2 = 0), so that ``accel`` is its dynamics."""
    return p[8] == 0.0 and p[9] == 0.0


@njit(cache=True)
def cont_f(x, u, p, out):
    """ẋ = f(x, u) into out (4,)."""
    if coulomb_free(p):
        out[0], out[1], out[2], out[3] = f_scalar(x[0], x[1], x[2], x[3], u, p)
    else:
        out[0], out[1], out[2], out[3] = f_scalar(x[0], x[1], x[2], x[3], u, p, (0.0, 0.0))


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
    if coulomb_free(p):
        out[0], out[1], out[2], out[3] = step_scalar(x[0], x[1], x[2], x[3], u, p, dt, method)
    else:
        out[0], out[1], out[2], out[3] = step_scalar(x[0], x[1], x[2], x[3], u, p, dt, method, (0.0, 0.0))


@njit(**FAST)
def euler_jac(j, dt):
    """The Euler step's Jacobians from j = accel_jac(x, u) (10,): A = I + dt ∂f/∂x as 4 rows of 4 and
    B = dt ∂f/∂u as a 4-tuple.

    Small and of tuples so that it inlines into a loop over samples: passing arrays, or calling
    accel_jac from here, made ``linearize_into`` 1.3-3× slower.
    """
    A = ((1.0, 0.0, dt, 0.0), (0.0, 1.0, 0.0, dt), (dt * j[0], dt * j[1], 1.0 + dt * j[2], dt * j[3]),
         (dt * j[5], dt * j[6], dt * j[7], 1.0 + dt * j[8]))
    return A, (0.0, 0.0, dt * j[4], dt * j[9])


@njit(cache=True)
def step_jac(x, u, p, dt, method, A, B, buf):
    """A = ∂F/∂x (4, 4) and B = ∂F/∂u (4, 1); buf is a (7, 4, 5) scratch (used by RK4)."""
    if method == EULER:
        a, b = euler_jac(accel_jac(x[0], x[1], x[2], x[3], u, p), dt)
        for i in range(NX):
            A[i, 0], A[i, 1], A[i, 2], A[i, 3] = a[i]
            B[i, 0] = b[i]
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
