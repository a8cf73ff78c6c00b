"""A plain per-timestep NumPy implementation of the arm and of the regularized Newton method.

This is the baseline the benchmarks compare flexarm's compiled kernels against: the same model (the
report's expanded equations), the same Euler discretization, the same Riccati sweep and closed-loop
Armijo update, written the way a course project writes them (one Python iteration per time step).
"""
import numpy as np


class NumpyArm:
    def __init__(self, params, dt=1e-3):
        self.a, self.b, self.c, self.d, self.e = params.a, params.b, params.c, params.d, params.e
        self.f1, self.f2 = params.f1, params.f2
        self.dt = dt

    def f(self, x, u):
        a, b, c, d, e = self.a, self.b, self.c, self.d, self.e
        M = np.array([[a + 2 * b * np.cos(x[1]), c + b * np.cos(x[1])], [c + b * np.cos(x[1]), c]])
        C = np.array([-b * np.sin(x[1]) * x[3] * (x[3] + 2 * x[2]), b * np.sin(x[1]) * x[2] ** 2])
        G = np.array([d * np.sin(x[0]) + e * np.sin(x[0] + x[1]), e * np.sin(x[0] + x[1])])
        F = np.array([self.f1 * x[2], self.f2 * x[3]])
        qdd = np.linalg.solve(M, np.array([u, 0.0]) - C - F - G)
        return np.array([x[2], x[3], qdd[0], qdd[1]])

    def step(self, x, u):
        return x + self.dt * self.f(x, u)

    def jacobians(self, x, u):
        """By the chain rule on q̈ = M⁻¹ r, r = τ − C − Fq̇ − G."""
        a, b, c, d, e = self.a, self.b, self.c, self.d, self.e
        x1, x2, x3, x4 = x
        M = np.array([[a + 2 * b * np.cos(x2), c + b * np.cos(x2)], [c + b * np.cos(x2), c]])
        Minv = np.linalg.inv(M)
        r = np.array([u, 0.0]) - np.array([-b * np.sin(x2) * x4 * (x4 + 2 * x3), b * np.sin(x2) * x3**2]) \
            - np.array([self.f1 * x3, self.f2 * x4]) \
            - np.array([d * np.sin(x1) + e * np.sin(x1 + x2), e * np.sin(x1 + x2)])
        qdd = Minv @ r
        dM2 = np.array([[-2 * b * np.sin(x2), -b * np.sin(x2)], [-b * np.sin(x2), 0.0]])
        dr = np.zeros((2, 5))
        dr[:, 0] = -np.array([d * np.cos(x1) + e * np.cos(x1 + x2), e * np.cos(x1 + x2)])
        dr[:, 1] = -np.array([-b * np.cos(x2) * x4 * (x4 + 2 * x3), b * np.cos(x2) * x3**2]) \
            - np.array([e * np.cos(x1 + x2), e * np.cos(x1 + x2)])
        dr[:, 2] = -np.array([-2 * b * np.sin(x2) * x4 + self.f1, 2 * b * np.sin(x2) * x3])
        dr[:, 3] = -np.array([-b * np.sin(x2) * (2 * x4 + 2 * x3), self.f2])
        dr[:, 4] = np.array([1.0, 0.0])
        dq = Minv @ dr
        dq[:, 1] -= Minv @ dM2 @ qdd
        J = np.zeros((4, 5))
        J[0, 2] = J[1, 3] = 1.0
        J[2:] = dq
        A = np.eye(4) + self.dt * J[:, :4]
        B = self.dt * J[:, 4:]
        return A, B

    def rollout(self, x0, us):
        xs = [np.asarray(x0, float)]
        for t in range(len(us)):
            xs.append(self.step(xs[-1], us[t, 0]))
        return np.array(xs)

    def linearize(self, xs, us):
        As, Bs = [], []
        for t in range(len(us)):
            A, B = self.jacobians(xs[t], us[t, 0])
            As.append(A)
            Bs.append(B)
        return np.array(As), np.array(Bs)


def cost(xs, us, xr, ur, Q, R, QT):
    J = 0.0
    for t in range(len(xs) - 1):
        dx, du = xs[t] - xr[t], us[t] - ur[t]
        J += 0.5 * dx @ Q @ dx + 0.5 * du @ R @ du
    dx = xs[-1] - xr[-1]
    return J + 0.5 * dx @ QT @ dx


def riccati(As, Bs, Q, R, QT, q, r, qT):
    N = len(As)
    P, p = QT, qT
    K, sig = [None] * N, [None] * N
    for t in range(N - 1, -1, -1):
        A, B = As[t], Bs[t]
        Quu = R + B.T @ P @ B
        Qux = B.T @ P @ A
        qu = r[t] + B.T @ p
        Kt = -np.linalg.solve(Quu, Qux)
        st = -np.linalg.solve(Quu, qu)
        p = q[t] + A.T @ p + Qux.T @ st
        P = Q + A.T @ P @ A + Qux.T @ Kt
        K[t], sig[t] = Kt, st
    return np.array(K), np.array(sig)


def newton(arm, xr, ur, Q, R, QT, x0, tol=1e-5, max_iter=100, gamma0=1.0, beta=0.7, c=0.5, log=None):
    """The report's regularized Newton with closed-loop Armijo update; returns (xs, us, costs)."""
    T = len(xr)
    us = np.repeat(ur[:1], T - 1, axis=0)
    xs = arm.rollout(x0, us)
    J = cost(xs, us, xr, ur, Q, R, QT)
    costs = []
    for _ in range(max_iter):
        costs.append(J)
        As, Bs = arm.linearize(xs, us)
        q = np.array([Q @ (xs[t] - xr[t]) for t in range(T - 1)])
        r = np.array([R @ (us[t] - ur[t]) for t in range(T - 1)])
        qT = QT @ (xs[-1] - xr[-1])
        K, sig = riccati(As, Bs, Q, R, QT, q, r, qT)
        dx, du = np.zeros((T, 4)), np.zeros((T - 1, 1))
        for t in range(T - 1):
            du[t] = K[t] @ dx[t] + sig[t]
            dx[t + 1] = As[t] @ dx[t] + Bs[t] @ du[t]
        descent = float(np.sum(du**2))
        if descent < tol:
            break
        slope = float(np.sum(q * dx[:-1]) + np.sum(r * du) + qT @ dx[-1])
        gamma = gamma0
        while True:
            xn, un = np.zeros_like(xs), np.zeros_like(us)
            xn[0] = x0
            for t in range(T - 1):
                un[t] = us[t] + gamma * sig[t] + K[t] @ (xn[t] - xs[t])
                xn[t + 1] = arm.step(xn[t], un[t, 0])
            Jn = cost(xn, un, xr, ur, Q, R, QT)
            if Jn <= J + c * gamma * slope or gamma < 1e-8:
                break
            gamma *= beta
        xs, us, J = xn, un, Jn
        if log:
            log(len(costs), J, descent, gamma)
    return xs, us, costs
