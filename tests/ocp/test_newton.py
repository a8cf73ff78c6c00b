"""Newton's method: one step on LQ, the report's qualitative results and problems.md's P1 and P2."""
import dataclasses

import numpy as np
import pytest

from golden import P1_COST, P1_SOLVE_COST, P2_COST

from flexarm import ArmParams, TwoLinkArm
from flexarm.ocp.cost import TrackingCost
from flexarm.model.discretize import euler

from doubles import LinearModel
from flexarm.ocp.linesearch import ArmijoOptions
from flexarm.ocp.lq import NotConvexError, solve_lq
from flexarm.ocp.newton import (NewtonOptions, _Damping, _direction, feasible_guess, solve_continuation, solve_newton,
                            trial_cost)
from flexarm.ocp.plans import P1, P2
from flexarm.ocp.plans import build_problem, continuation_horizons, solve_plan
from flexarm.ocp.problem import OCProblem
from flexarm.ocp.reference import Reference
from flexarm.ocp.solution import Solution, Status
from conftest import slope_and_derivative


@pytest.fixture(scope="module")
def p1(p1_plan_with_figures):
    return p1_plan_with_figures  # the tests below read the kept iterates and Armijo curves


@pytest.fixture(scope="module")
def p2(p2_plan):
    return p2_plan


@pytest.fixture(scope="module")
def p2_exact():
    return solve_plan(dataclasses.replace(P2, newton=dataclasses.replace(P2.newton, hessian="exact")))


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
    assert sol.history[1].du_squared < 1e-24
    exact = solve_lq(np.repeat(A[None], T - 1, 0), np.repeat(B[None], T - 1, 0), Q, R, Q, dx0=x0)
    assert np.allclose(sol.us[:-1], exact.dus, atol=1e-10)
    assert sol.cost == pytest.approx(0.5 * x0 @ exact.P[0] @ x0, rel=1e-10)


def test_p1_converges_to_the_pinned_optimum(p1):
    problem, sol = p1
    assert sol.status is Status.CONVERGED and sol.success
    assert sol.nit <= 30
    assert sol.cost == pytest.approx(P1_COST, rel=1e-6) and sol.cost == pytest.approx(P1_SOLVE_COST, rel=1e-9)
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
        assert sol.cost == pytest.approx(P1_COST, rel=1e-9)
        counts[hessian] = len(sol.history)
    assert counts["exact"] < counts["regularized"]


def test_p2_swing_up_ends_upright(p2):
    problem, sol = p2
    assert sol.success, sol.message
    x = sol.xs[-1]
    assert abs(x[0] - np.pi) < 0.01 and abs(x[1]) < 0.01
    assert abs(x[2]) < 0.05 and abs(x[3]) < 0.05
    assert np.allclose(x, [np.pi, 0, 0, 0], atol=1e-8)
    assert sol.cost == pytest.approx(P2_COST, rel=1e-6)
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
    problem.model.closed_loop_into(sol.xs, sol.us[:-1] + bump, sol.K, sol.sigma, 0.0, xs, us)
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
    with pytest.raises(ValueError, match="tol must be a finite number > 0"):
        NewtonOptions(tol=0)
    with pytest.raises(ValueError, match="tol must be a finite number > 0"):
        NewtonOptions(tol=float("inf"))  # "converged" after no iteration, otherwise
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
        assert {"time", "xs", "us", "xs_ref", "us_ref", "cost", "du_squared", "step"} <= set(z.files)
        assert z["xs"].shape == (20000, 4) and z["us"].shape == (20000, 1)


def test_p2_exact_hessian_reaches_the_regularized_optimum(p2, p2_exact):
    _, reg = p2
    problem, sol = p2_exact
    assert sol.success, sol.message
    assert sol.cost == pytest.approx(P2_COST, rel=1e-6)
    assert sol.cost == pytest.approx(reg.cost, rel=1e-9)
    assert np.allclose(sol.xs[-1], [np.pi, 0, 0, 0], atol=1e-8)
    assert np.abs(sol.us - reg.us).max() < 1e-5 * np.abs(reg.us).max()
    assert sol.info["stages"][-1]["mu_max"] == 0.0  # no damping needed near the optimum


def test_p2_exact_hessian_needs_fewer_directions_near_the_optimum(p2):
    """From the regularized optimum with its inputs perturbed (tracked in closed loop, so feasible along
    the unstable tail), the exact Hessian converges quadratically, the cost-only one linearly. c = 1e-4
    so that Armijo takes full steps: with c = ½ an exact Newton step on a near-quadratic cost is
    accepted only by the cubic terms' grace."""
    problem, reg = p2
    T = problem.T
    bump = 0.1 * np.sin(2 * np.pi * np.arange(T) / 3000.0)[:, None]
    guess = (reg.xs, reg.us + bump)
    sols = {}
    for hessian in ("regularized", "exact"):
        opts = NewtonOptions(tol=1e-8, hessian=hessian, armijo=ArmijoOptions(c=1e-4),
                             initial_rollout="closed_loop", keep_iterates=False)
        sols[hessian] = solve_newton(problem, opts, guess=guess)
        assert sols[hessian].success, sols[hessian].message
    assert sols["exact"].cost == pytest.approx(sols["regularized"].cost, rel=1e-11)
    assert sols["exact"].cost < reg.cost  # tighter than the fixture's tol = 1e-5
    assert len(sols["exact"].history) < len(sols["regularized"].history)
    assert max(sols["exact"].info["mu"]) == 0.0


def test_continuation_retries_a_failed_stage_and_damps_nonconvex_steps(p2):
    """P2 with too long a jump (400 → 3200 samples after the transition): the 11681-sample stage fails
    from the extended 8881-sample solution and is retried after shorter stages, whose exact LQ steps meet
    stages with Q_uu ≤ 0 (the Levenberg–Marquardt μ is raised instead of a ValueError escaping)."""
    problem, reg = p2
    ref = problem.reference
    horizons = continuation_horizons(problem, (400, 3200))
    assert horizons == [8881, 11681, 20000]
    opts = dataclasses.replace(P2, newton=dataclasses.replace(P2.newton, hessian="exact")).newton
    sol = solve_continuation(problem, horizons, opts, guess=(ref.xs_model, ref.us_model))
    assert sol.success, sol.message
    stages = sol.info["stages"]
    retried = [st for st in stages if not st["in_history"]]
    assert retried and all("retried after a shorter stage" in st["status"] for st in retried)
    assert [st["T"] for st in stages if st["in_history"]][-2:] == [11681, 20000]
    assert len(sol.history) == sum(st["directions"] for st in stages if st["in_history"])
    assert any(st["mu_max"] > 0 for st in stages if st["status"] == "converged")
    assert sol.cost == pytest.approx(reg.cost, rel=1e-9)
    assert np.allclose(sol.xs[-1], [np.pi, 0, 0, 0], atol=1e-8)


def short_swing_up():
    """A 1 s swing-up on a 50 ms grid, from rest under a sine torque: far from any optimum, where the
    exact Hessian of the cost in the inputs is indefinite. Returns (problem, guess inputs (T, 1))."""
    T, dt = 20, 0.05
    ref = Reference(xs=np.tile([np.pi, 0.0, 0.0, 0.0], (T, 1)), us=np.zeros((T, 1)))
    W = np.diag([1e3, 1e3, 1.0, 1.0])
    problem = OCProblem(euler(TwoLinkArm(ArmParams()), dt), ref, TrackingCost(W, np.array([[1e-3]]), W),
                        x0=np.zeros(4))
    return problem, np.sin(2 * np.pi * dt * np.arange(T))[:, None]


def test_levenberg_marquardt_gives_a_descent_direction_where_the_exact_step_is_not_convex():
    problem, us_guess = short_swing_up()
    xs, us, bad = feasible_guess(problem, None, us_guess, "open_loop")
    assert bad < 0
    with pytest.raises(NotConvexError):
        _direction(problem, xs, us, exact=True)
    damping = _Damping(1e-3)
    lq, slope, _ = _direction(problem, xs, us, exact=True, damping=damping)
    assert damping.mu > 0
    T = problem.T
    xs_try, us_try = np.empty((T, 4)), np.empty((T - 1, 1))
    phi = lambda g: trial_cost(problem, xs, us, lq, g, xs_try, us_try)
    eps = 1e-6
    assert slope < 0
    assert (phi(eps) - phi(-eps)) / (2 * eps) == pytest.approx(slope, rel=1e-5)
    # The whole solve: damped where it must be, undamped at the end, the cost decreasing throughout.
    sol = solve_newton(problem, NewtonOptions(hessian="exact"), guess=(None, us_guess))
    assert sol.success, sol.message
    mus = sol.info["mu"]
    assert mus[0] > 0 and mus[-1] == 0.0
    assert np.all(np.diff(sol.costs) < 0)
    assert sol.cost == pytest.approx(30348.5812, rel=1e-6)
    assert np.allclose(sol.xs[-1], [3.1331, -0.0041, -0.3134, -0.1520], atol=1e-3)


def test_newton_with_a_torque_bound_reaches_the_box_qp_optimum():
    """On a linear model the bounded problem is a convex QP: Newton with the boxed LQ step (a heuristic
    step, see test_lq) and the clipped update converges to cvxpy's solution of it, bounds active."""
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(1)
    T, u_max = 30, 0.4
    A = np.eye(4) + 0.05 * rng.standard_normal((4, 4))
    B = rng.standard_normal((4, 1))
    xs_ref = np.cumsum(0.3 * rng.standard_normal((T, 4)), axis=0)
    Q, R = np.diag([3.0, 2.0, 1.0, 0.5]), np.array([[0.1]])
    x0 = np.array([1.0, -0.5, 0.3, 0.2])
    problem = OCProblem(LinearModel(A, B), Reference(xs=xs_ref, us=np.zeros((T, 1))), TrackingCost(Q, R, Q),
                        x0=x0, u_max=u_max)
    sol = solve_newton(problem, NewtonOptions(tol=1e-20))
    assert sol.success, sol.message
    x, u = cp.Variable((T, 4)), cp.Variable(T - 1)
    cost = 0.5 * sum(cp.quad_form(x[t] - xs_ref[t], Q) for t in range(T)) + 0.5 * R[0, 0] * cp.sum_squares(u)
    cons = [x[0] == x0, cp.abs(u) <= u_max] + [x[t + 1] == A @ x[t] + B[:, 0] * u[t] for t in range(T - 1)]
    qp = cp.Problem(cp.Minimize(cost), cons)
    qp.solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
    assert np.sum(np.abs(u.value) > u_max - 1e-6) >= 5
    assert np.allclose(sol.us[:-1, 0], u.value, atol=1e-6)
    assert sol.cost == pytest.approx(qp.value, rel=1e-9)


def test_the_open_loop_guess_is_the_closed_loop_update_with_no_gains():
    """The open-loop guess (inputs clipped, rolled out) is to the bit the closed-loop update with zero gains,
    a blow-up included (NaN from the first state not finite on)."""
    import dataclasses

    problem, us_guess = short_swing_up()
    T = problem.T
    for bound, scale in ((np.inf, 1.0), (0.5, 1.0), (np.inf, 1e6)):
        prob = dataclasses.replace(problem, u_max=None if bound == np.inf else bound)
        xs, us, bad = feasible_guess(prob, None, scale * us_guess, "open_loop")
        start = np.zeros((T, 4))
        start[0] = prob.x0
        xs_c, us_c = np.empty((T, 4)), np.empty((T - 1, 1))
        bad_c = prob.model.closed_loop_into(start, np.ascontiguousarray(scale * us_guess[:T - 1]), np.zeros((T - 1, 1, 4)),
                                            np.zeros((T - 1, 1)), 0.0, xs_c, us_c, prob.bound)
        assert bad == bad_c
        np.testing.assert_array_equal(xs, xs_c)
        np.testing.assert_array_equal(us, us_c)
        if bound < np.inf:
            assert np.nanmax(np.abs(us)) == bound < np.abs(us_guess).max()  # the bound clipped
    assert bad > 0  # the last case blew up
