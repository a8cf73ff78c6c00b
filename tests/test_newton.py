"""Newton's method: one step on LQ, the report's qualitative results and problems.md's P1 and P2."""
import dataclasses

import numpy as np
import pytest

from flexarm.cost import TrackingCost
from flexarm.discretize import LinearModel
from flexarm.linesearch import ArmijoOptions
from flexarm.lq import solve_lq
from flexarm.newton import NewtonOptions, solve_newton
from flexarm.presets import P1, P2, build_problem, solve_plan
from flexarm.problem import OCProblem
from flexarm.reference import Reference
from flexarm.solution import Solution, Status
from conftest import slope_and_derivative


@pytest.fixture(scope="module")
def p1():
    return solve_plan(P1)


@pytest.fixture(scope="module")
def p2():
    return solve_plan(P2)


def test_newton_solves_a_linear_quadratic_problem_in_one_step():
    rng = np.random.default_rng(0)
    A = np.eye(4) + 0.05 * rng.standard_normal((4, 4))
    B = rng.standard_normal((4, 1))
    T = 60
    ref = Reference(xs=np.zeros((T, 4)), us=np.zeros((T, 1)))
    x0 = np.array([1.0, -0.5, 0.3, 0.2])
    Q, R = np.diag([3.0, 2.0, 1.0, 0.5]), np.array([[0.7]])
    problem = OCProblem(LinearModel(A, B), ref, TrackingCost(Q, R, Q), x0=x0)
    # c < ½: on an exact quadratic φ(1) = φ(0) + ½ φ'(0), so c = ½ would leave γ = 1 to rounding.
    sol = solve_newton(problem, NewtonOptions(tol=1e-20, armijo=ArmijoOptions(c=0.4)))
    assert sol.success and sol.nit == 1
    assert sol.history[0].step == 1.0
    assert sol.history[1].descent_norm < 1e-24
    exact = solve_lq(np.repeat(A[None], T - 1, 0), np.repeat(B[None], T - 1, 0), Q, R, Q, dx0=x0)
    assert np.allclose(sol.us[:-1], exact.dus, atol=1e-10)
    assert sol.cost == pytest.approx(0.5 * x0 @ exact.P[0] @ x0, rel=1e-10)


def test_p1_converges_to_the_pinned_optimum(p1):
    problem, sol = p1
    assert sol.status is Status.CONVERGED and sol.success
    assert sol.nit <= 30
    assert sol.cost == pytest.approx(2245.5772, rel=1e-6)
    # Ends near the target equilibrium (30°, −30°, 0, 0).
    assert np.allclose(sol.xs[-1], [np.deg2rad(30), -np.deg2rad(30), 0, 0], atol=5e-3)


def test_p1_costs_decrease_monotonically(p1):
    costs = p1[1].costs
    assert np.all(np.diff(costs) < 0)
    assert costs[0] / costs[-1] > 1e3


def test_p1_optimum_is_dynamically_feasible(p1):
    problem, sol = p1
    xs = problem.model.rollout(problem.x0, sol.us[:-1])
    assert np.max(np.abs(xs - sol.xs)) < 1e-9


def test_armijo_slope_matches_the_derivative_along_the_closed_loop_update(p1):
    problem, sol = p1
    it = sol.history[1]
    slope, derivative = slope_and_derivative(problem, it.xs, it.us, 1e-6)
    assert derivative == pytest.approx(slope, rel=1e-5)
    assert slope < 0


def test_exact_hessian_converges_faster_near_the_optimum(p1):
    """Started from the same near-optimal iterate, the exact Hessian reaches Σ‖Δu‖² < 1e-12 in fewer
    directions (quadratic convergence) than the cost-only Hessian (linear convergence). c is the usual
    1e-4 here so that both take full steps and only the Hessian differs."""
    problem, _ = p1
    warm = solve_newton(problem, NewtonOptions(tol=1e-2, keep_iterates=False))
    guess = (None, warm.us)
    counts = {}
    for hessian in ("regularized", "exact"):
        opts = NewtonOptions(tol=1e-12, hessian=hessian, armijo=ArmijoOptions(c=1e-4), keep_iterates=False)
        sol = solve_newton(problem, opts, guess=guess)
        assert sol.success
        assert sol.cost == pytest.approx(2245.5771658, rel=1e-9)
        counts[hessian] = len(sol.history)
    assert counts["exact"] < counts["regularized"]


def test_p2_swing_up_ends_upright(p2):
    problem, sol = p2
    assert sol.success, sol.message
    x = sol.xs[-1]
    assert abs(x[0] - np.pi) < 0.01 and abs(x[1]) < 0.01
    assert abs(x[2]) < 0.05 and abs(x[3]) < 0.05
    assert np.allclose(x, [np.pi, 0, 0, 0], atol=1e-8)
    assert sol.cost == pytest.approx(1.4945162558e7, rel=1e-6)
    assert problem.reference.transition == (7500, 8480)  # n = 981 samples


def test_p2_is_feasible_by_its_one_step_defect(p2):
    problem, sol = p2
    xs, us = sol.xs, sol.us
    nxt = np.array([problem.model.step(xs[t], us[t]) for t in range(0, len(xs) - 1, 7)])
    assert np.max(np.abs(nxt - xs[1::7][: len(nxt)])) < 1e-9


def test_p2_costs_decrease_within_each_stage(p2):
    _, sol = p2
    start = 0
    for stage in (s for s in sol.info["stages"] if s["in_history"]):
        c = np.array([h.cost for h in sol.history[start:start + stage["directions"]]])
        assert np.all(np.diff(c) <= 1e-9 * c[0])
        start += stage["directions"]


def test_p2_slope_is_stable_on_the_long_unstable_tail(p2):
    """At a non-optimal full-horizon iterate (the optimum's inputs perturbed, tracked in closed loop so
    that it stays feasible on the unstable tail), the slope computed from the LQ solution matches a
    finite difference of the true cost along the closed-loop update."""
    problem, sol = p2
    T = problem.T
    bump = 0.3 * np.sin(2 * np.pi * np.arange(T - 1) / 3000.0)[:, None]
    xs, us = np.empty((T, 4)), np.empty((T - 1, 1))
    problem.model._closed_loop(sol.xs, sol.us[:-1] + bump, sol.K, sol.sigma, 0.0, xs, us)
    assert np.all(np.isfinite(xs))
    slope, derivative = slope_and_derivative(problem, xs, us, 1e-3)
    assert derivative == pytest.approx(slope, rel=1e-4)
    assert slope < -1.0


def test_statuses_are_never_a_silent_success():
    problem = build_problem(P1)
    sol = solve_newton(problem, NewtonOptions(max_iter=1))
    assert sol.status is Status.MAX_ITERATIONS and not sol.success
    sol = solve_newton(problem, NewtonOptions(armijo=ArmijoOptions(step0=50.0, max_trials=1)))
    assert sol.status is Status.LINE_SEARCH_FAILED and "no sufficient decrease" in sol.message
    blow = np.full((problem.T, 1), 1e6)
    sol = solve_newton(problem, NewtonOptions(), guess=(None, blow))
    assert sol.status is Status.DIVERGED and "blows up" in sol.message


def test_bad_options_are_named():
    with pytest.raises(ValueError, match="tol must be > 0"):
        NewtonOptions(tol=0)
    with pytest.raises(ValueError, match="hessian must be"):
        NewtonOptions(hessian="bfgs")
    with pytest.raises(ValueError, match="beta must be in"):
        ArmijoOptions(beta=1.5)
    with pytest.raises(ValueError, match="unknown problem"):
        dataclasses.replace(P1, problem="p9")


def test_solution_round_trips_through_npz(p1, tmp_path):
    _, sol = p1
    sol.save(tmp_path / "solution.npz")
    back = Solution.load(tmp_path / "solution.npz")
    assert np.array_equal(back.xs, sol.xs) and np.array_equal(back.us, sol.us)
    assert back.status is sol.status and back.cost == sol.cost and back.nit == sol.nit
    assert np.array_equal(back.costs, sol.costs)
    assert back.history[0].armijo.slope == sol.history[0].armijo.slope
    assert np.array_equal(back.history[0].armijo.curve_costs, sol.history[0].armijo.curve_costs)
    assert back.history[0].xs is not None and np.array_equal(back.history[0].xs, sol.history[0].xs)
    with np.load(tmp_path / "solution.npz") as z:
        assert {"time", "xs", "us", "xs_ref", "us_ref", "cost", "descent", "step"} <= set(z.files)
        assert z["xs"].shape == (20000, 4) and z["us"].shape == (20000, 1)
