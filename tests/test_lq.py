"""The Riccati LQ solver against a dense KKT solve, and against scipy's discrete ARE."""
import numpy as np
import pytest
import scipy.linalg

from flexarm.lq import solve_lq


def random_problem(rng, N=50, n=4, m=1, cross=True, affine=True):
    A = np.eye(n) + 0.1 * rng.standard_normal((N, n, n))
    B = rng.standard_normal((N, n, m))
    def spd(k, size):
        X = rng.standard_normal((N, size, size))
        return X @ X.transpose(0, 2, 1) + k * np.eye(size)
    Q, R = spd(0.1, n), spd(1.0, m)
    S = 0.1 * rng.standard_normal((N, m, n)) if cross else np.zeros((N, m, n))
    X = rng.standard_normal((n, n))
    QT = X @ X.T + np.eye(n)
    q, r, qT = rng.standard_normal((N, n)), rng.standard_normal((N, m)), rng.standard_normal(n)
    c = rng.standard_normal((N, n)) if affine else np.zeros((N, n))
    dx0 = rng.standard_normal(n)
    return A, B, Q, R, S, q, r, c, QT, qT, dx0


def dense_kkt(A, B, Q, R, S, q, r, c, QT, qT, dx0):
    """All x_1..x_N, u_0..u_{N-1} as unknowns with the dynamics as equalities: one dense solve."""
    N, n, m = B.shape
    nz = N * m + N * n  # [u_0..u_{N-1}, x_1..x_N]
    H, g = np.zeros((nz, nz)), np.zeros(nz)
    ui = lambda t: slice(t * m, (t + 1) * m)
    xi = lambda t: slice(N * m + (t - 1) * n, N * m + t * n)  # t = 1..N
    for t in range(N):
        H[ui(t), ui(t)] += R[t]
        g[ui(t)] += r[t]
        if t == 0:
            g[ui(0)] += S[0] @ dx0
        else:
            H[xi(t), xi(t)] += Q[t]
            H[ui(t), xi(t)] += S[t]
            H[xi(t), ui(t)] += S[t].T
            g[xi(t)] += q[t]
    H[xi(N), xi(N)] += QT
    g[xi(N)] += qT
    Aeq, beq = np.zeros((N * n, nz)), np.zeros(N * n)
    for t in range(N):
        rows = slice(t * n, (t + 1) * n)
        Aeq[rows, xi(t + 1)] = np.eye(n)
        Aeq[rows, ui(t)] = -B[t]
        if t == 0:
            beq[rows] = A[0] @ dx0 + c[0]
        else:
            Aeq[rows, xi(t)] = -A[t]
            beq[rows] = c[t]
    kkt = np.block([[H, Aeq.T], [Aeq, np.zeros((N * n, N * n))]])
    sol = np.linalg.solve(kkt, np.r_[-g, beq])
    us = sol[: N * m].reshape(N, m)
    xs = np.vstack([dx0, sol[N * m: nz].reshape(N, n)])
    return xs, us


@pytest.mark.parametrize("seed,cross,affine", [(1, False, False), (2, True, True), (3, True, False)])
def test_riccati_matches_dense_kkt(seed, cross, affine):
    rng = np.random.default_rng(seed)
    A, B, Q, R, S, q, r, c, QT, qT, dx0 = random_problem(rng, cross=cross, affine=affine)
    sol = solve_lq(A, B, Q, R, QT, q=q, r=r, q_T=qT, S=S, c=c, dx0=dx0)
    xs, us = dense_kkt(A, B, Q, R, S, q, r, c, QT, qT, dx0)
    assert np.allclose(sol.dus, us, rtol=1e-9, atol=1e-9 * np.abs(us).max())
    assert np.allclose(sol.dxs, xs, rtol=1e-9, atol=1e-9 * np.abs(xs).max())


def test_cost_to_go_is_the_optimal_cost():
    rng = np.random.default_rng(5)
    A, B, Q, R, S, q, r, c, QT, qT, dx0 = random_problem(rng, affine=False)
    q, r, qT = np.zeros_like(q), np.zeros_like(r), np.zeros_like(qT)
    sol = solve_lq(A, B, Q, R, QT, S=S, dx0=dx0)
    cost = sum(0.5 * x @ Q[t] @ x + 0.5 * u @ R[t] @ u + u @ S[t] @ x
               for t, (x, u) in enumerate(zip(sol.dxs[:-1], sol.dus))) + 0.5 * sol.dxs[-1] @ QT @ sol.dxs[-1]
    assert cost == pytest.approx(0.5 * dx0 @ sol.P[0] @ dx0, rel=1e-10)


def test_long_horizon_gain_tends_to_the_dare_solution():
    # A chain of four integrators driven at its end: the arm's sizes, controllable.
    A = np.eye(4) + 0.1 * np.eye(4, k=1)
    B = np.array([[0.0], [0.0], [0.005], [0.1]])
    Q, R = np.diag([1.0, 0.1, 2.0, 0.3]), np.array([[0.5]])
    N = 3000
    sol = solve_lq(np.broadcast_to(A, (N, 4, 4)), np.broadcast_to(B, (N, 4, 1)), Q, R, Q)
    P = scipy.linalg.solve_discrete_are(A, B, Q, R)
    K = -np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    assert np.allclose(sol.P[0], P, rtol=1e-10)
    assert np.allclose(sol.K[0], K, rtol=1e-10)


def test_nonconvex_stage_is_reported():
    A = np.broadcast_to(np.eye(4), (3, 4, 4))
    B = np.broadcast_to(np.ones((4, 1)), (3, 4, 1))
    with pytest.raises(ValueError, match="not positive definite at stage 2"):
        solve_lq(A, B, np.eye(4), -np.ones((1, 1)) * 10, np.zeros((4, 4)))
    with pytest.raises(ValueError, match="Q must have shape"):
        solve_lq(A, B, np.eye(3), np.eye(1), np.eye(4))
    with pytest.raises(ValueError, match="4 states, 1 input"):
        solve_lq(np.zeros((3, 2, 2)), np.zeros((3, 2, 1)), np.eye(2), np.eye(1), np.eye(2))
