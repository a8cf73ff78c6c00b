"""The Riccati LQ solver against a dense KKT solve, and against scipy's discrete ARE."""
import numpy as np
import pytest
import scipy.linalg

from flexarm.ocp.lq import NotConvexError, solve_lq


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
    with pytest.raises(NotConvexError, match="not positive definite at stage 2") as exc:
        solve_lq(A, B, np.eye(4), -np.ones((1, 1)) * 10, np.zeros((4, 4)))
    assert exc.value.stage == 2 and isinstance(exc.value, ValueError)
    with pytest.raises(ValueError, match="Q must have shape"):
        solve_lq(A, B, np.eye(3), np.eye(1), np.eye(4))
    with pytest.raises(ValueError, match="4 states, 1 input"):
        solve_lq(np.zeros((3, 2, 2)), np.zeros((3, 2, 1)), np.eye(2), np.eye(1), np.eye(2))


def reduced_problem(A, B, Q, R, S, q, r, QT, qT):
    """The LQ problem from Δx_0 = 0 (c = 0) in the inputs alone: (H (N, N), g (N,)) with the cost
    ½ΔuᵀHΔu + gᵀΔu, Δx eliminated through the dynamics (m = 1)."""
    N, n, _ = B.shape
    G = np.zeros((N + 1, n, N))  # Δx_t = G_t Δu
    for t in range(N):
        G[t + 1] = A[t] @ G[t]
        G[t + 1][:, t] += B[t][:, 0]
    H, g = np.zeros((N, N)), np.zeros(N)
    for t in range(N):
        e = np.eye(N)[t]
        H += G[t].T @ Q[t] @ G[t] + R[t, 0, 0] * np.outer(e, e) + np.outer(e, S[t, 0] @ G[t]) \
            + np.outer(G[t].T @ S[t, 0], e)
        g += G[t].T @ q[t] + r[t, 0] * e
    H += G[N].T @ QT @ G[N]
    g += G[N].T @ qT
    return H, g


def test_levenberg_marquardt_damping_of_a_nonconvex_problem():
    """Hand-made: one stage with R_t < 0 makes the problem indefinite in the inputs. The sweep names a
    stage rather than returning a saddle point, and μ added to every R_t is μI added to the reduced
    Hessian: once that is positive definite the sweep succeeds and gives −(H + μI)⁻¹g, a descent step."""
    rng = np.random.default_rng(7)
    A, B, Q, R, S, q, r, c, QT, qT, dx0 = random_problem(rng, N=12)
    R = R.copy()
    R[6] = -30.0
    H, g = reduced_problem(A, B, Q, R, S, q, r, QT, qT)
    lam_min = np.linalg.eigvalsh(H).min()
    assert lam_min < 0
    with pytest.raises(NotConvexError) as exc:
        solve_lq(A, B, Q, R, QT, q=q, r=r, q_T=qT, S=S)
    assert 0 <= exc.value.stage <= 6  # met at or before (earlier in time than) the negative stage
    mu = -lam_min + 1.0
    sol = solve_lq(A, B, Q, R + mu, QT, q=q, r=r, q_T=qT, S=S)
    du = np.linalg.solve(H + mu * np.eye(len(g)), -g)
    assert np.allclose(sol.dus[:, 0], du, rtol=1e-9, atol=1e-9 * np.abs(du).max())
    assert g @ sol.dus[:, 0] < 0


def test_curvature_is_weighted_by_the_value_gradient_of_the_next_stage():
    """With F_zz the sweep solves the LQ problem whose stage Hessians are [[Q, Sᵀ], [S, R]] +
    Σ_i p_{t+1,i} F_zz[t, i], p the returned cost-to-go gradients: checked by a dense KKT solve with those
    Hessians. They are made indefinite (the problem stays convex in the inputs), which the sweep accepts."""
    rng = np.random.default_rng(11)
    A, B, Q, R, S, q, r, c, QT, qT, dx0 = random_problem(rng, N=30, affine=False)
    X = rng.standard_normal((30, 4, 5, 5))
    F = 0.05 * (X + X.transpose(0, 1, 3, 2))
    sol = solve_lq(A, B, Q, R, QT, q=q, r=r, q_T=qT, S=S, dx0=dx0, F_zz=F)
    Hc = np.einsum("ti,tijk->tjk", sol.p[1:], F)
    Qs, Ss, Rs = Q + Hc[:, :4, :4], S + Hc[:, 4:, :4], R + Hc[:, 4:, 4:]
    stage = np.block([[Qs, Ss.transpose(0, 2, 1)], [Ss, Rs]])
    assert (np.linalg.eigvalsh(stage)[:, 0] < 0).sum() > 10
    xs, us = dense_kkt(A, B, Qs, Rs, Ss, q, r, np.zeros_like(q), QT, qT, dx0)
    assert np.allclose(sol.dus, us, rtol=1e-9, atol=1e-9 * np.abs(us).max())
    assert np.allclose(sol.dxs, xs, rtol=1e-9, atol=1e-9 * np.abs(xs).max())
    assert np.linalg.eigvalsh(reduced_problem(A, B, Qs, Rs, Ss, q, r, QT, qT)[0]).min() > 0
    # Without F_zz: the plain sweep, to the bit.
    plain = solve_lq(A, B, Q, R, QT, q=q, r=r, q_T=qT, S=S, dx0=dx0)
    zero = solve_lq(A, B, Q, R, QT, q=q, r=r, q_T=qT, S=S, dx0=dx0, F_zz=np.zeros_like(F))
    assert np.array_equal(plain.P, zero.P) and np.array_equal(plain.dus, zero.dus)
    with pytest.raises(ValueError, match="F_zz must have shape"):
        solve_lq(A, B, Q, R, QT, F_zz=F[:, :2])


def box_lq_qp(A, B, q, r, qT, lo=None, hi=None, fixed=None):
    """The LQ problem of ``box_problem`` (Q = R = Q_T = I, Δx_0 = 0) as a QP for cvxpy: inputs boxed in
    [lo, hi], or set to ``fixed`` where it is not NaN. Returns the optimal inputs (N, 1)."""
    cp = pytest.importorskip("cvxpy")
    N = A.shape[0]
    x, u = cp.Variable((N + 1, 4)), cp.Variable((N, 1))
    cost = 0.5 * cp.sum_squares(x) + 0.5 * cp.sum_squares(u) + cp.sum(cp.multiply(q, x[:N])) \
        + cp.sum(cp.multiply(r, u)) + qT @ x[N]
    cons = [x[0] == 0] + [x[t + 1] == A[t] @ x[t] + B[t] @ u[t] for t in range(N)]
    if lo is not None:
        cons += [u >= lo, u <= hi]
    if fixed is not None:
        k = np.flatnonzero(~np.isnan(fixed[:, 0]))
        cons += [u[k, 0] == fixed[k, 0]]
    cp.Problem(cp.Minimize(cost), cons).solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12,
                                               tol_feas=1e-12)
    return u.value


def test_box_lq_step_against_a_qp_solver():
    """What the boxed sweep (control-limited DDP) solves, checked against cvxpy on 15 stages.

    It is exactly the LQ problem with the clamped stages' inputs fixed at their bounds (K_t = 0 there) and
    the other inputs free. It is *not* the box-constrained QP: the clamping is decided on σ_t, the input
    at Δx_t = 0, so a free stage's Δu_t = K_tΔx_t + σ_t may leave the box, and the clamped stages need
    not be the QP's active set. Newton's iterates, clipped to the bound, still reach the box QP's optimum
    (``test_newton``). With no bound active the step is the QP's."""
    rng = np.random.default_rng(2)
    N = 15
    A = np.eye(4) + 0.05 * rng.standard_normal((N, 4, 4))
    B = rng.standard_normal((N, 4, 1))
    q, r, qT = 10 * rng.standard_normal((N, 4)), 10 * rng.standard_normal((N, 1)), rng.standard_normal(4)
    lo, hi = np.full((N, 1), -0.5), np.full((N, 1), 0.5)
    I4, I1 = np.eye(4), np.eye(1)
    box = solve_lq(A, B, I4, I1, I4, q=q, r=r, q_T=qT, du_bounds=(lo, hi))
    clamped = (box.K == 0).all(axis=(1, 2))
    assert 0 < clamped.sum() < N
    assert np.array_equal(box.dus[clamped], box.sigma[clamped])  # on the bound whatever Δx
    assert np.all(np.isin(box.sigma[clamped], (-0.5, 0.5)))
    fixed = np.where(clamped[:, None], box.sigma, np.nan)
    assert np.allclose(box.dus, box_lq_qp(A, B, q, r, qT, fixed=fixed), atol=1e-6)
    qp = box_lq_qp(A, B, q, r, qT, lo, hi)
    active = (np.abs(qp) > 0.5 - 1e-6)[:, 0]
    assert np.any(clamped != active) and np.abs(box.dus - qp).max() > 0.1  # another active set
    assert np.abs(box.dus[~clamped]).max() > 0.5 + 0.1  # a free stage outside the box
    wide = solve_lq(A, B, I4, I1, I4, q=q, r=r, q_T=qT, du_bounds=(100 * lo, 100 * hi))
    assert np.allclose(wide.dus, box_lq_qp(A, B, q, r, qT, 100 * lo, 100 * hi), atol=1e-6)
