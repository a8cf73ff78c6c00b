"""The torque-rate refinement of a plan (flexarm.ocp.rate): its Riccati step against a dense solve of the
same quadratic model, a stationary point of the penalized cost at its end, and no change without a rate."""
import numpy as np
import pytest

from flexarm.control import designs
from flexarm.ocp import rate

RATE = designs.DESIGNS["tvlqr-rate"]


@pytest.fixture(scope="module")
def plan():
    """tvlqr-rate's problem and its plan without the rate penalty (the refinement's start)."""
    return designs.plan(designs.MarginDesign(**{**RATE.describe(), "rate": 0.0}), "dp-c1.1")


def weights(problem):
    c = problem.cost
    return np.diag(c.Q).copy(), float(c.R[0, 0]), np.diag(c.Q_T).copy()


def dense_step(xs, us, xref, As, Bs, Q, R, QT, W):
    """The Gauss–Newton step Δu of the penalized cost's quadratic model along (xs, us), by one dense solve:
    Δx = G Δu through the linearized dynamics (Δx_0 = 0), the rate on D Δu (rows u_t − u_{t−1}, t ≥ 1)."""
    T1 = len(us)
    G = np.zeros((T1 + 1, 4, T1))
    for t in range(T1):
        G[t + 1] = As[t] @ G[t]
        G[t + 1][:, t] += Bs[t, :, 0]
    H, g = np.diag(np.full(T1, R)), R * us.copy()
    for t in range(T1 + 1):
        w = QT if t == T1 else Q
        H += G[t].T @ (w[:, None] * G[t])
        g += G[t].T @ (w * (xs[t] - xref[t]))
    D = np.diff(np.eye(T1), axis=0)
    H += W * D.T @ D
    g += W * D.T @ (D @ us)
    return np.linalg.solve(H, -g)


def test_the_riccati_step_is_the_dense_solution(plan):
    problem, sol = plan
    n = 12  # a short window of the plan, so that the dense model is small
    xs, us, xref = sol.xs[:n + 1].copy(), sol.us[:n, 0].copy(), problem.reference.xs[:n + 1]
    us += 0.3 * np.sin(np.arange(n))  # off the optimum: a step worth taking
    As, Bs = problem.model.linearize(xs, us[:, None])
    Q, R, QT = weights(problem)
    Kx, Ku, sig = np.zeros((n, 4)), np.zeros(n), np.zeros(n)
    rate._backward(xs, us, xref, As, Bs, Q, R, QT, RATE.rate, 1e9, 0.0, Kx, Ku, sig)
    dx, du_prev, du = np.zeros(4), 0.0, np.zeros(n)  # the step's affine law through the same linear model
    for t in range(n):
        du[t] = du_prev + sig[t] + Kx[t] @ dx + Ku[t] * du_prev
        dx, du_prev = As[t] @ dx + Bs[t, :, 0] * du[t], du[t]
    expected = dense_step(xs, us, xref, As, Bs, Q, R, QT, RATE.rate)
    assert np.allclose(du, expected, rtol=1e-8, atol=1e-10 * np.abs(expected).max())


def gradient(problem, xs, u, W):
    """∇J(u) of the penalized cost through the dynamics (adjoint along the linearization); the box is inactive."""
    Q, R, QT = weights(problem)
    xref, T1 = problem.reference.xs, len(u)
    As, Bs = problem.model.linearize(xs, u[:, None])
    lam, g = QT * (xs[T1] - xref[T1]), np.zeros(T1)
    for t in range(T1 - 1, -1, -1):
        g[t] = R * u[t] + Bs[t, :, 0] @ lam
        lam = Q * (xs[t] - xref[t]) + As[t].T @ lam
    D = np.diff(np.eye(T1), axis=0)
    return g + W * D.T @ (D @ u)


def test_the_refined_plan_is_a_stationary_point_of_the_penalized_cost(plan):
    problem, sol = plan
    Q, R, QT = weights(problem)
    xs, us, J, _, status = rate.refine_rate(problem, sol.xs, sol.us, RATE.rate)
    u = us[:-1, 0]
    assert status == "converged" and np.allclose(problem.model.rollout(xs[0], u[:, None]), xs, atol=1e-9)

    def cost(v):  # the penalized cost of an input sequence through the nonlinear model
        return rate._cost(problem.model.rollout(xs[0], v[:, None]), v, problem.reference.xs, Q, R, QT, RATE.rate,
                          problem.bound, 1e6)

    u0 = sol.us[:-1, 0]
    start = gradient(problem, sol.xs, u0, RATE.rate)  # the rate's pull on Newton's plan
    # the adjoint against central differences where the swing's instability leaves them accurate: late inputs
    for t in (len(u) - 1, len(u) - 5, len(u) - 20):
        e = np.zeros(len(u))
        e[t] = 1e-4
        assert (cost(u0 + e) - cost(u0 - e)) / 2e-4 == pytest.approx(start[t], rel=1e-4, abs=1e-6)
    assert np.linalg.norm(gradient(problem, xs, u, RATE.rate)) < 1e-4 * np.linalg.norm(start)
    assert cost(u) == pytest.approx(J, rel=1e-12) and J < cost(sol.us[:-1, 0])


def test_without_a_rate_the_plan_stays_as_newton_left_it(plan):
    problem, sol = plan
    xs, us, J, _, status = rate.refine_rate(problem, sol.xs, sol.us, 0.0)
    assert status == "converged" and J == pytest.approx(sol.cost, rel=1e-9)
    assert np.abs(us - sol.us).max() < 1e-3
